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

"""A run's numbers for a results table: error statistics, effort, ripple and how the cabinet ended, flat columns.

Columns (SI units, joints and task axes numbered from 1 as in the reports):

- ``<group>.<stat>.<i>``: ``group`` ∈ tracking, synchronization, task (where the platform reports task errors;
  from the encoder readings, :mod:`parasync_core.metrics`), ``stat`` ∈ mae, rmse, std; ``true.<group>.<stat>.<i>``
  the same of the plant's true state (q_d − q_true, x_d − x_true: what the encoders' quantization and noise hide);
- ``effort.rms.<i>``, ``effort.peak.<i>``: RMS and largest |effort| the amplifiers applied (N or N·m);
- ``ripple.rms.<i>``: RMS of the tick-to-tick change of the applied effort, √mean((f_k − f_(k−1))²): what the
  encoder quantization and noise become in the amplifier (the cost of stiff gains);
- ``stopped`` (the cabinet disabled the amplifiers), ``first_stop`` (its one-line reason, '' if none),
  ``diverged`` (:func:`parasync_core.metrics.health`), ``events`` (cabinet events);
- with ``linear``: ``loop.spectral_radius`` and ``loop.gain_db.<i>``, ``loop.phase_deg.<i>``, the linearized
  sampled loop's stability and loop-at-a-time margins at each actuator (:mod:`parasync_core.loop`).
"""
from __future__ import annotations

from typing import Any

import numpy as np

from parasync_core import loop, metrics
from parasync_core.setups import RunConfig
from parasync_core.sim.cabinet import first_stop
from parasync_core.timeseries import TimeSeries

STATS = tuple(sorted(metrics.STATISTICS))      # the error columns' order: mae, rmse, std
OUTCOME = ('stopped', 'first_stop', 'diverged', 'events')   # how the run ended: kept in every table


def row_of(cfg: RunConfig, ts: TimeSeries, linear: bool = False) -> dict[str, Any]:
    """The flat metric columns of one run (module doc)."""
    platform = cfg.plant.platform
    task = platform.task_errors(ts.x_ref, ts.q_meas, ts.meta['rig']) if platform.task_errors else None
    err = metrics.error_series(ts.t, ts.q_ref, ts.q_meas, task)
    true = metrics.error_series(ts.t, ts.q_ref, ts.q_true, ts.x_ref - ts.x_true if platform.task_errors else None)
    row: dict[str, Any] = {}
    for prefix, series in (('', err), ('true.', true)):
        for group, stats in metrics.summary(series).items():
            for stat in STATS:
                row.update(_columns(f'{prefix}{group}.{stat}', stats[stat]))
    f = np.asarray(ts.applied, dtype=float)
    row.update(_columns('effort.rms', metrics.rmse(f)))
    row.update(_columns('effort.peak', np.max(np.abs(f), axis=0)))
    row.update(_columns('ripple.rms', metrics.rmse(np.diff(f, axis=0))))
    stop = first_stop(ts.meta.get('events', []))
    health = metrics.health(err.tracking, ts.command, cfg.controller.command_limit, platform.divergence)
    row.update(stopped=stop is not None, first_stop=stop or '', diverged=health['diverged'],
               events=len(ts.meta.get('events', [])))
    if linear:
        row.update(loop_columns(cfg))
    return row


def loop_columns(cfg: RunConfig) -> dict[str, float]:
    """Stability and margins of the run's linearized sampled loop."""
    lp = loop.linearize(cfg)
    margins = lp.margins()
    out = {'loop.spectral_radius': lp.spectral_radius}
    out.update(_columns('loop.gain_db', [m.gain_db for m in margins]))
    out.update(_columns('loop.phase_deg', [m.phase_deg for m in margins]))
    return out


def _columns(prefix: str, values) -> dict[str, float]:
    return {f'{prefix}.{i}': float(v) for i, v in enumerate(np.asarray(values).ravel(), start=1)}
