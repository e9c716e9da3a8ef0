"""In-process runner: plant + controller + reference in one loop, the fast path and the graph's ground truth.

The loop is the cabinet's lock-step servo cycle: measure at t_k, controller answers, plant advances to
t_(k+1). The rclpy graph runs the same three steps in three processes with the same objects.
"""
from __future__ import annotations

import numpy as np

from . import plant as pl
from .cabinet import Cabinet
from .config import ReferenceSetup, RunConfig, build_controller, load_run
from .control.controller import Reference
from .par4 import kinematics as par4_kin
from .tapmp import kinematics as kin
from .timeseries import TimeSeries


def reference_arrays(ref: ReferenceSetup) -> dict[str, np.ndarray]:
    """Task and joint references at every tick t_k = k Ts, k = 0 … N − 1, computed in one call — the trajectory
    node streams exactly these arrays, so graph and in-process runs track identical numbers."""
    t = np.arange(ref.ticks) * ref.servo_period
    x, xd, xdd = ref.trajectory.sample(t)
    if ref.platform == 'par4':
        q, qd, qdd = par4_kin.joint_motion(x, xd, xdd, ref.geometry)
    else:
        q, qd, qdd = kin.joint_reference(x, xd, xdd, ref.L1)
    return {'t': t, 'x': x, 'xd': xd, 'xdd': xdd, 'q': q, 'qd': qd, 'qdd': qdd}


def start_state(setup) -> pl.PlantState:
    """On the trajectory with its initial velocity (default) or at rest at the trajectory's first pose."""
    x0, xd0, _ = setup.trajectory.sample(0.0)
    return pl.initial_state(setup.params, x0, xd0 if setup.start == 'on_trajectory' else None)


ENGINES = ('numpy', 'numba')


def run(cfg: RunConfig, engine: str = 'numpy', reference: dict[str, np.ndarray] | None = None) -> TimeSeries:
    """Simulate the whole configured duration and return every tick's data.

    ``engine='numba'``: the same loop compiled (:mod:`parasync_core.fast`; TAPMP, no injected faults), equal to
    this one bit for bit, events included (tests/test_fast_engine.py). ``reference``: the arrays of
    :func:`reference_arrays` for ``cfg.reference``, when already computed (a sweep shares them).
    """
    if engine not in ENGINES:
        raise ValueError(f'engine must be one of {ENGINES}, got {engine!r}')
    p = cfg.plant.params
    ref = reference_arrays(cfg.reference) if reference is None else reference
    ctrl = build_controller(cfg.controller)
    rng = np.random.default_rng(cfg.plant.seed)
    state = start_state(cfg.plant)
    n, N = p.n_joints, cfg.plant.ticks
    q_meas, command, applied, x_true = (np.empty((N, n)) for _ in range(4))
    cab = Cabinet(cfg.plant.safety, n, p.servo_period, p.encoder_lsb)
    if engine == 'numba':
        from .fast import tapmp_engine
        tapmp_engine.fill(cfg, ref, cab, q_meas, command, applied, x_true)
    else:
        for k in range(N):
            x_true[k] = state.x
            q_meas[k] = cab.read(k, pl.measure(state, rng, p), ref['q'][k], rng)
            r = Reference(ref['q'][k], ref['qd'][k], ref['qdd'][k], ref['x'][k], ref['xd'][k], ref['xdd'][k])
            command[k] = ctrl.step(q_meas[k], r, p.servo_period)
            u, drive = cab.drive(k, command[k])
            state = pl.transition(state, u, p, drive)
            applied[k] = state.applied
    return TimeSeries(ref['t'], q_meas, ref['q'], ref['qd'], ref['qdd'], ref['x'], ref['xd'], ref['xdd'],
                      command, applied, x_true,
                      meta={'law': cfg.controller.law, 'sources': list(cfg.sources), 'L1': p.L1,
                            'platform': p.platform, 'scenario': cfg.plant.scenario,
                            'effort_limit': p.effort_limit.tolist(), 'command_limit': cfg.controller.command_limit,
                            'servo_period': p.servo_period, 'source': 'in-process',
                            'events': cab.events, 'cabinet': cab.status()})


def run_files(paths: list[str]) -> TimeSeries:
    return run(load_run(paths))
