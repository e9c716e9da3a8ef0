# Copyright 2026 ParaSync developers
# SPDX-License-Identifier: Apache-2.0
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""The full time series of one run, as arrays (the in-process runner's output, the analysis' input)."""
from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class TimeSeries:
    """Per-tick records, tick k at t_k = k Ts, k = 0 … N−1 (SI units).

    q_meas     encoder readings at t_k                      (N, n)  m or rad
    q_ref…     joint reference at t_k and its derivatives   (N, n)  m, m/s, m/s² (or rad …)
    x_ref…     task reference at t_k and its derivatives    (N, m)  the task axes' units (and rates)
    command    controller output answering sample k         (N, n)  command units
    applied    motor effort applied over [t_k, t_(k+1))     (N, n)  N or N·m
    x_true     true task pose at t_k (simulation only)      (N, m)  m, rad
    q_true     true joint positions IK(x_true) at t_k       (N, n)  m or rad (simulation only)

    The true state: None (q_true) where the source has none (bags recorded without the plant's
    /parasync/truth), NaN rows at ticks a bag lacks it for.
    """

    t: np.ndarray
    q_meas: np.ndarray
    q_ref: np.ndarray
    qd_ref: np.ndarray
    qdd_ref: np.ndarray
    x_ref: np.ndarray
    xd_ref: np.ndarray
    xdd_ref: np.ndarray
    command: np.ndarray
    applied: np.ndarray
    x_true: np.ndarray
    q_true: np.ndarray | None = None
    meta: dict = field(default_factory=dict)

    def save(self, path: str | Path) -> None:
        arrays = {f.name: getattr(self, f.name) for f in fields(self) if f.name != 'meta'}
        np.savez_compressed(path, meta=json.dumps(self.meta),
                            **{name: a for name, a in arrays.items() if a is not None})

    @classmethod
    def load(cls, path: str | Path) -> 'TimeSeries':
        with np.load(path) as z:
            kw = {f.name: z[f.name] for f in fields(cls) if f.name != 'meta' and f.name in z.files}
            return cls(meta=json.loads(str(z['meta'])), **kw)

    def asdict(self) -> dict:
        return asdict(self)
