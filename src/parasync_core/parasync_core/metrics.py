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

"""Error statistics in the layout of 000 Tables 1–3 and 001 Tables 3–8, from time-series arrays only.

Inputs are primary data: the joint reference q_d(t_k) that was commanded to be tracked and the encoder
readings q(t_k); task-space errors x_d(t_k) − FK(q(t_k)) come from the run's platform
(``Platform.task_errors``). STD uses N − 1 in the denominator (MATLAB's ``std``, as the papers' tables were most
likely made).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .control.errors import synchronization_error


def std(a: np.ndarray) -> np.ndarray:
    """Sample standard deviation over time (axis 0), ddof = 1."""
    return np.std(a, axis=0, ddof=1)


def mae(a: np.ndarray) -> np.ndarray:
    """Mean absolute error over time (axis 0)."""
    return np.mean(np.abs(a), axis=0)


def rmse(a: np.ndarray) -> np.ndarray:
    """Root-mean-square error over time (axis 0), 001 eq. 39."""
    return np.sqrt(np.mean(np.square(a), axis=0))


def reduction_percent(baseline: np.ndarray, proposed: np.ndarray) -> np.ndarray:
    """100 (1 − proposed / baseline): the "Reduction (%)" rows of 000 Tables 1–6."""
    return 100.0 * (1.0 - np.asarray(proposed) / np.asarray(baseline))


@dataclass(frozen=True)
class ErrorSeries:
    """Per-tick errors [m, m, (m, m, rad)] rebuilt from references and encoder readings."""

    t: np.ndarray
    tracking: np.ndarray         # e = q_d − q, (N, n)
    synchronization: np.ndarray  # e_s, ring order, (N, n)
    task: np.ndarray | None      # x_d − FK(q), (N, m), where the platform reports task errors


def error_series(t: np.ndarray, q_ref: np.ndarray, q_meas: np.ndarray, task: np.ndarray | None = None
                 ) -> ErrorSeries:
    """Tracking (000 eq. 15), synchronization (eq. 18) and, where the platform reports them, task-space errors."""
    e = np.asarray(q_ref) - np.asarray(q_meas)
    return ErrorSeries(np.asarray(t), e, synchronization_error(e), None if task is None else np.asarray(task))


GROUPS = ('tracking', 'synchronization', 'task')      # the error groups of :func:`summary` (task: where reported)
STATISTICS = {'std': std, 'mae': mae, 'rmse': rmse}    # its statistics of each group


def summary(err: ErrorSeries) -> dict[str, dict[str, list[float]]]:
    """STD, MAE and RMSE of each error group, SI units, one value per motor/axis."""
    groups = {'tracking': err.tracking, 'synchronization': err.synchronization}
    if err.task is not None:
        groups['task'] = err.task
    return {g: {name: f(a).tolist() for name, f in STATISTICS.items()} for g, a in groups.items()}


def health(tracking: np.ndarray, command: np.ndarray, command_limit: list | None, divergence: float) -> dict:
    """Whether a run stayed sane, never silently: ``diverged`` (a non-finite error, or |e| above the platform's
    ``divergence`` level [SI] anywhere), ``max_abs_error`` per joint [SI], ``saturation`` per joint = fraction of
    ticks whose command sits at the controller's limit (None limits: unknown, NaN fractions),
    ``saturation_total``."""
    e, u = np.asarray(tracking, dtype=float), np.asarray(command, dtype=float)
    with np.errstate(invalid='ignore'):
        worst = np.max(np.where(np.isfinite(e), np.abs(e), np.inf), axis=0) if e.size else np.zeros(e.shape[1:])
    diverged = bool(np.any(worst > divergence))
    if command_limit is None:
        sat = np.full(u.shape[1:], np.nan)
    else:
        lim = np.array([np.inf if v is None else v for v in command_limit], dtype=float)
        with np.errstate(invalid='ignore'):
            sat = np.mean(np.abs(u) >= lim * (1.0 - 1e-12), axis=0)
    return {'diverged': diverged, 'max_abs_error': worst.tolist(), 'saturation': sat.tolist(),
            'saturation_total': float(np.mean(sat))}
