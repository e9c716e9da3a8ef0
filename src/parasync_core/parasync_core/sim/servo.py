"""The servo cycle of the cabinet, tick by tick, as one compiled loop: the in-process runner.

Tick k: record the true pose, measure (encoders), the cabinet's ``read`` checkpoint, the controller's step, the
cabinet's ``drive`` checkpoint, the plant's transition — the very kernels the plant and controller nodes call one
tick at a time, so the graph and the in-process runner give the same numbers bit for bit.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..control.controller import control_step
from ..kernels import kernel
from .cabinet import C_EVENTS, cabinet_drive, cabinet_read
from .plant import measure, transition


class Record(NamedTuple):
    """What a run leaves per tick: (N, n) readings, commands, applied efforts; (N, m) true poses."""

    q_meas: np.ndarray
    command: np.ndarray
    applied: np.ndarray
    x_true: np.ndarray


@kernel
def load_row(ref, k: int, row) -> None:
    """The controller's reference row ← tick k of the reference arrays."""
    for i in range(row.q.shape[0]):
        row.q[i] = ref.q[k, i]
        row.qd[i] = ref.qd[k, i]
        row.qdd[i] = ref.qdd[k, i]
    for i in range(row.x.shape[0]):
        row.x[i] = ref.x[k, i]
        row.xd[i] = ref.xd[k, i]
        row.xdd[i] = ref.xdd[k, i]


@kernel
def simulate(ps, p, cs, cp, ctl, g, model, row, ref, noise, burst, q, u, rec, k0: int, room: int) -> int:
    """Ticks k0 … N−1 of one run (module doc); returns the next tick, early when fewer than ``room`` rows are
    left in the cabinet's event buffer (the caller formats them and goes on). ``noise``, ``burst``: (N, n)
    standard normals of the encoder noise and of the noise bursts; ``q``, ``u``: (n,) scratch."""
    n = q.shape[0]
    m = rec.x_true.shape[1]
    N = rec.q_meas.shape[0]
    for k in range(k0, N):
        if cs.events.shape[0] - cs.counters[C_EVENTS] < room:
            return k
        for i in range(m):
            rec.x_true[k, i] = ps.y[i]
        measure(ps, p, noise[k], q)
        load_row(ref, k, row)
        cabinet_read(cs, cp, k, q, row.q, True, burst[k])
        for i in range(n):
            rec.q_meas[k, i] = q[i]
        control_step(ctl, g, model, row, q, p.servo_period, u)
        for i in range(n):
            rec.command[k, i] = u[i]
        cabinet_drive(cs, cp, k, u, True)
        transition(ps, p, cs.u_out, cs.drive)
        for i in range(n):
            rec.applied[k, i] = ps.applied[i]
    return N
