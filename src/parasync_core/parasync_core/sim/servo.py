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

"""The servo cycle of the cabinet, tick by tick, as one compiled loop: the in-process runner.

Tick k: record the true state (:func:`~parasync_core.sim.plant.truth`: pose and joint positions, simulation only),
measure (encoders), the cabinet's ``read`` checkpoint, the controller's step, the cabinet's ``drive`` checkpoint,
the plant's transition — the very kernels the plant and controller nodes call one tick at a time, so the graph and
the in-process runner give the same numbers bit for bit. :func:`replay` drives the plant open loop with recorded
commands (a twin's calibration).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..control.controller import control_step
from ..kernels import all_finite, kernel
from .cabinet import C_EVENTS, cabinet_drive, cabinet_read
from .plant import measure, transition, truth


class Record(NamedTuple):
    """What a run leaves per tick: (N, n) readings, commands, applied efforts; (N, m) true poses; (N, n) true joint
    positions."""

    q_meas: np.ndarray
    command: np.ndarray
    applied: np.ndarray
    x_true: np.ndarray
    q_true: np.ndarray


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
def sense(ps, p, cs, cp, k: int, z, zb, q_ref, has_ref: bool, q) -> None:
    """q ← what the encoders report at tick k: the plant's reading (``z``: the encoder noise's normals) through the
    cabinet's ``read`` checkpoint (``zb``: the noise bursts' normals; ``q_ref``: the joint reference, if any)."""
    measure(ps, p, z, q)
    cabinet_read(cs, cp, k, q, q_ref, has_ref, zb)


@kernel
def actuate(ps, p, cs, cp, k: int, u, has_u: bool) -> None:
    """The command of tick k (``has_u`` False: none came) through the cabinet's ``drive`` checkpoint into the plant,
    which advances one period."""
    cabinet_drive(cs, cp, k, u, has_u)
    transition(ps, p, cs.u_out, cs.drive)


@kernel
def truth_entry(ps, p, q, x) -> None:
    truth(ps[0], p[0], q, x)


@kernel
def sense_entry(ps, p, cs, cp, k: int, z, zb, q_ref, has_ref: bool, q) -> None:
    sense(ps[0], p[0], cs[0], cp[0], k, z, zb, q_ref, has_ref, q)


@kernel
def actuate_entry(ps, p, cs, cp, k: int, u, has_u: bool) -> None:
    actuate(ps[0], p[0], cs[0], cp[0], k, u, has_u)


@kernel
def simulate(hps, hp, hcs, hcp, hctl, hg, hmodel, hrow, ref, noise, burst, q, u, rec, k0: int, room: int) -> int:
    """Ticks k0 … N−1 of one run (module doc); returns the next tick, early when fewer than ``room`` rows are
    left in the cabinet's event buffer (the caller formats them and goes on). ``h*``: struct handles
    (:meth:`~parasync_core.structs.Struct.handle`); ``noise``, ``burst``: (N, n) standard normals of the encoder
    noise and of the noise bursts; ``q``, ``u``: (n,) scratch."""
    ps, p, cs, cp, ctl, g, model, row = hps[0], hp[0], hcs[0], hcp[0], hctl[0], hg[0], hmodel[0], hrow[0]
    n = q.shape[0]
    N = rec.q_meas.shape[0]
    for k in range(k0, N):
        if cs.events.shape[0] - cs.counters[C_EVENTS] < room:
            return k
        truth(ps, p, rec.q_true[k], rec.x_true[k])
        load_row(ref, k, row)
        sense(ps, p, cs, cp, k, noise[k], burst[k], row.q, True, q)
        for i in range(n):
            rec.q_meas[k, i] = q[i]
        control_step(ctl, g, model, row, q, p.servo_period, u)
        for i in range(n):
            rec.command[k, i] = u[i]
        actuate(ps, p, cs, cp, k, u, True)
        for i in range(n):
            rec.applied[k, i] = ps.applied[i]
    return N


@kernel
def replay(hps, hp, hcs, hcp, u, rec_q, rec_x, k0: int, room: int) -> int:
    """Ticks k0 … N−1 of a plant driven open loop by recorded commands ``u`` (N, n) through its cabinet's ``drive``
    checkpoint (a row with a non-finite entry: no command came that tick): ``rec_q``, ``rec_x`` ← the true joint
    positions and pose at t_k (:func:`~parasync_core.sim.plant.truth`). Returns the next tick, early when fewer
    than ``room`` rows are left in the cabinet's event buffer (as :func:`simulate`)."""
    ps, p, cs, cp = hps[0], hp[0], hcs[0], hcp[0]
    N = rec_q.shape[0]
    for k in range(k0, N):
        if cs.events.shape[0] - cs.counters[C_EVENTS] < room:
            return k
        truth(ps, p, rec_q[k], rec_x[k])
        actuate(ps, p, cs, cp, k, u[k], all_finite(u[k]))
    return N


class Rig:
    """The plant and its cabinet, tick by tick on ``engine``: what the plant node runs (:func:`sense`, the
    controller's answer, :func:`actuate`), with the cabinet's events and services."""

    def __init__(self, setup, engine: str | None = None) -> None:
        from .. import kernels
        from .cabinet import Cabinet
        from .plant import Plant
        self.engine = engine or setup.engine
        self.plant = Plant(setup, self.engine)
        self.cabinet = Cabinet(setup.safety, setup.n_joints, setup.servo_period, setup.params.lsb, self.engine)
        self.run = kernels.build(self.engine, {'sense': sense_entry, 'actuate': actuate_entry, 'truth': truth_entry},
                                 setup.platform.kernels, f'{setup.platform.name}_rig')
        self.args = (self.plant.ps, self.plant.p, self.cabinet.cs, self.cabinet.cp)
        self._zeros = np.zeros(setup.n_joints)
        self.m = setup.platform.task_dims

    def sense(self, k: int, z=None, zb=None, q_ref=None) -> np.ndarray:
        """The encoder reading of tick k after the cabinet's checks (a new array)."""
        q = np.empty(len(self._zeros))
        zeros = self._zeros
        has_ref = q_ref is not None
        self.run['sense'](*self.args, k, zeros if z is None else z, zeros if zb is None else zb,
                          q_ref if has_ref else zeros, has_ref, q)
        self.cabinet.collect()
        return q

    def truth(self) -> tuple[np.ndarray, np.ndarray]:
        """The true joint positions and pose now (new arrays; :func:`truth`)."""
        q, x = np.empty(len(self._zeros)), np.empty(self.m)
        self.run['truth'](self.args[0], self.args[1], q, x)
        return q, x

    def actuate(self, k: int, u=None) -> None:
        """Apply the command of tick k (None: none came) and advance one period."""
        has_u = u is not None
        self.run['actuate'](*self.args, k, np.asarray(u, dtype=float) if has_u else self._zeros, has_u)
        self.cabinet.collect()
