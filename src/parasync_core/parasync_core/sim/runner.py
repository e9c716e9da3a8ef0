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

"""In-process runner: plant + cabinet + controller + reference in one loop — the fast path and the graph's ground
truth. ``engine='numpy'`` runs the kernels in CPython, ``engine='numba'`` compiled; the numbers are the same bit
for bit (:mod:`parasync_core.kernels`)."""
from __future__ import annotations

import numpy as np

from .. import kernels
from ..control.controller import Controller
from ..setups import PlantSetup, RunConfig, load_run
from . import plant as pl
from .cabinet import Cabinet, events_per_tick
from .reference import Reference, reference_arrays
from .servo import Record, replay as replay_kernel, simulate
from ..timeseries import TimeSeries

ENGINES = kernels.ENGINES


def noise_width(setup: PlantSetup) -> tuple[int, int]:
    """Standard normals per tick for the encoder noise and for the cabinet's noise bursts."""
    n = setup.n_joints
    bursts = any(f.kind == 'noise_burst' for f in setup.safety.faults)
    return (n if setup.params.noise_std > 0.0 else 0), (n if bursts else 0)


def split_noise(z: np.ndarray, widths: tuple[int, int], n: int) -> tuple[np.ndarray, np.ndarray]:
    """The (N, n) encoder and burst normals of a block of the noise stream (zeros where there are none)."""
    a, b = widths
    N = z.shape[0]
    meas = np.ascontiguousarray(z[:, :a]) if a else np.zeros((N, n))
    burst = np.ascontiguousarray(z[:, a:a + b]) if b else np.zeros((N, n))
    return meas, burst


def run(cfg: RunConfig, engine: str = 'numpy', reference: Reference | None = None) -> TimeSeries:
    """Simulate the whole configured duration and return every tick's data (``reference``: the arrays of
    :func:`~parasync_core.sim.reference.reference_arrays` for ``cfg.reference``, when already computed)."""
    if engine not in ENGINES:
        raise ValueError(f'engine must be one of {ENGINES}, got {engine!r}')
    ps_setup, platform, law = cfg.plant, cfg.plant.platform, cfg.controller.law
    ref = reference_arrays(cfg.reference, engine) if reference is None else reference
    N, n, m = ps_setup.ticks, platform.n_joints, platform.task_dims
    cab = Cabinet(ps_setup.safety, n, ps_setup.servo_period, ps_setup.params.lsb, engine)
    ctl = Controller(cfg.controller, engine)
    widths = noise_width(ps_setup)
    noise, burst = split_noise(pl.NoiseStream(ps_setup.seed, sum(widths)).block(N), widths, n)
    rec = Record(np.zeros((N, n)), np.zeros((N, n)), np.zeros((N, n)), np.zeros((N, m)), np.zeros((N, n)))
    sim = kernels.build(engine, {'simulate': simulate}, law.slots(platform), f'{platform.name}_{law.name}')
    state = pl.start_state(ps_setup)
    args = (state.handle(engine), ps_setup.params.handle(engine), cab.cs, cab.cp, *ctl.args)
    k = 0
    while k < N:
        k = sim['simulate'](*args, ref, noise, burst, np.zeros(n), np.zeros(n), rec, k, events_per_tick(n))
        cab.collect()
    meta = {'law': law.name, 'sources': list(cfg.sources), 'platform': platform.name,
            'scenario': ps_setup.scenario, 'effort_limit': ps_setup.effort_limit,
            'command_limit': cfg.controller.command_limit, 'servo_period': ps_setup.servo_period,
            'source': 'in-process', 'engine': engine, 'events': cab.events, 'cabinet': cab.status(),
            'rig': ps_setup.run_info()}
    return TimeSeries(ref.t, rec.q_meas, ref.q, ref.qd, ref.qdd, ref.x, ref.xd, ref.xdd, rec.command, rec.applied,
                      rec.x_true, rec.q_true, meta=meta)


def replay(setup: PlantSetup, commands: np.ndarray, engine: str = 'numba') -> tuple[np.ndarray, np.ndarray, list]:
    """The plant of ``setup`` driven open loop by ``commands`` (N, n) [command units; a row with NaN: no command that
    tick] from its configured start, through its cabinet's drive checkpoint (delay, DAC, faults): the true joint
    positions (N, n) and poses (N, m) at t_0 … t_(N−1), and the cabinet's events. What a twin's calibration
    compares with a bag's encoder readings (:mod:`parasync_tune.calibrate`)."""
    u = np.ascontiguousarray(commands, dtype=float)
    N, n = u.shape
    if n != setup.n_joints:
        raise ValueError(f'commands for {n} joints, the plant has {setup.n_joints}')
    cab = Cabinet(setup.safety, n, setup.servo_period, setup.params.lsb, engine)
    kern = kernels.build(engine, {'replay': replay_kernel}, setup.platform.kernels, f'{setup.platform.name}_replay')
    q, x = np.zeros((N, n)), np.zeros((N, setup.platform.task_dims))
    args = (pl.start_state(setup).handle(engine), setup.params.handle(engine), cab.cs, cab.cp, u, q, x)
    k = 0
    while k < N:
        k = kern['replay'](*args, k, events_per_tick(n))
        cab.collect()
    return q, x, cab.events


def run_files(paths: list[str], engine: str = 'numpy') -> TimeSeries:
    return run(load_run(paths), engine)
