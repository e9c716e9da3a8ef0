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

"""The stand-in for the rig: any platform's equations of motion behind the cabinet's amplifiers and encoders.

One servo tick k (period Ts), for every platform:

0. :func:`truth`: the true joint positions IK(x(t_k)) and pose x(t_k) (simulation only: what the recorder keeps
   beside the encoders);
1. :func:`measure`: the encoders report q_k = LSB · rint((IK(x(t_k)) + σ z_k) / LSB) (z_k standard normal; σ = 0:
   no noise; LSB = 0: ideal encoder);
2. the controller answers with command u_k (command units);
3. :func:`transition`: joint i's amplifier gets the command of d_i ticks ago (computation / transport delay;
   before the first command zero from rest, the first command itself on a flying start),
   :func:`~parasync_core.sim.actuation.amplifier` turns it into an effort, the cabinet's :class:`Drive` scales
   it (efficiency α, 001 eq. 9), zeroes it (disabled amplifiers, coasting or braking) or adds an external load,
   and RK4 integrates the platform's equations of motion (the ``derivative`` slot) over [t_k, t_(k+1)] in
   ``substeps`` equal steps with the efforts held (zero-order hold). A state that is no longer finite (a diverged
   run) stays as it is; the analysis flags it.

Parameters (:func:`plant_params`) and state (:func:`new_state`) are structs (:mod:`parasync_core.structs`) that
the kernels read and update in place (both engines, :mod:`parasync_core.kernels`); randomness only through the
normals handed to :func:`measure` (:class:`NoiseStream`).
"""
from __future__ import annotations

import numpy as np

from ..kernels import all_finite, kernel, rint
from ..structs import MAX_DELAY, Struct
from .actuation import amplifier
from .integrators import rk4
from .slots import joint_positions


def plant_params(body: Struct, servo_period: float, substeps: int, delay, gain, limit, ratio, viscous, coulomb,
                 coulomb_velocity: float, lsb: float, noise_std: float, flying: bool = False) -> Struct:
    """What the kernels read of a plant (SI; vectors one value per joint):

    body              the platform's rigid body and geometry (its own struct)
    servo_period      Ts [s];  substeps: RK4 steps per servo period
    delay             d_i, ticks between a command and its application (0 … MAX_DELAY)
    gain, limit       amplifier gain k [effort at the motor per command unit] and saturation τ_max
    ratio             gear ratio r (effort at the joint per effort at the motor; 1: direct drive)
    viscous, coulomb  c_v [N·s/m or N·m·s/rad], F_c [N or N·m];  coulomb_velocity: v_s [m/s or rad/s]
    lsb, noise_std    encoder resolution at the joint (0: ideal) and σ of the noise before quantization
    flying            a flying start (``start: on_trajectory``): the delay line holds the first command for the
                      ticks before t_0 (the rig was being driven along the trajectory; the first command is the best
                      stand-in for the ones nobody computed), instead of zeros (a rig switched on at rest)
    """
    delay = np.asarray(delay, dtype=np.int64)
    if np.any(delay < 0) or np.any(delay > MAX_DELAY):
        raise ValueError(f'command delays must be 0 … {MAX_DELAY} ticks, got {delay.tolist()}')
    f8 = lambda v: np.asarray(v, dtype=float)  # noqa: E731
    return Struct('PlantParams', body=body, servo_period=float(servo_period), substeps=int(substeps),
                  delay=delay, gain=f8(gain), limit=f8(limit), ratio=f8(ratio),
                  viscous=f8(viscous), coulomb=f8(coulomb), coulomb_velocity=float(coulomb_velocity),
                  lsb=float(lsb), noise_std=float(noise_std), flying=bool(flying))


def new_drive(n: int) -> Struct:
    """What the cabinet's amplifiers do over one period: ``flags`` = (enabled, braking) as 0/1 — disabled
    amplifiers produce no effort, and with braking the windings are shorted (−``damping`` q̇ per joint);
    ``efficiency`` α scales the effort produced; ``load`` is an external effort (not part of the output)."""
    return Struct('Drive', flags=np.array([1.0, 0.0]), efficiency=np.ones(n), load=np.zeros(n),
                  damping=np.zeros(n))


def new_state(p: Struct, x0, xd0, workspace: int) -> Struct:
    """A plant at pose ``x0`` moving at ``xd0``; nothing applied, no command yet:

    y         (2m,) pose and rate            hist      (MAX_DELAY + 1, n) the last commands, written at head
    counters  (head of hist, tick k)         applied   (n,) the amplifier output over the last period
    effort    (n,) what is integrated        damping   (n,) braking damping this period
    stages    (5, 2m) RK4 scratch            ws        the platform's scratch
    """
    x0, xd0 = np.asarray(x0, dtype=float), np.asarray(xd0, dtype=float)
    n, m = len(p.gain), len(x0)
    return Struct('PlantState', y=np.concatenate([x0, xd0]), hist=np.zeros((MAX_DELAY + 1, n)),
                  counters=np.zeros(2, dtype=np.int64), applied=np.zeros(n), effort=np.zeros(n),
                  damping=np.zeros(n), stages=np.zeros((5, 2 * m)), ws=np.zeros(max(workspace, 1)))


@kernel
def measure(ps, p, z, q) -> None:
    """q ← the encoder reading of the joints [m or rad]: IK of the true pose, plus σ z, quantized to the LSB."""
    joint_positions(ps.y, p.body, q)
    n = len(q)
    if p.noise_std > 0.0:
        for i in range(n):
            q[i] = q[i] + (0.0 + p.noise_std * z[i])
    if p.lsb > 0.0:
        for i in range(n):
            q[i] = p.lsb * rint(q[i] / p.lsb)


@kernel
def truth(ps, p, q, x) -> None:
    """q, x ← the true joint positions IK(x(t_k)) [m or rad] (the rig's true geometry, what ideal encoders would
    read) and the first ``len(x)`` entries of the true state, the pose [m, rad]: simulation only, no rig has it."""
    joint_positions(ps.y, p.body, q)
    for i in range(x.shape[0]):
        x[i] = ps.y[i]


@kernel
def transition(ps, p, u, drive) -> None:
    """Advance one servo period with this tick's command ``u`` (joint i applies the one of d_i ticks ago)."""
    n = len(u)
    depth = ps.hist.shape[0]
    head = ps.counters[0]
    rows = depth if p.flying and ps.counters[1] == 0 else 1
    for r in range(rows):
        for i in range(n):
            ps.hist[(head + r) % depth, i] = u[i]
    enabled = drive.flags[0] != 0.0
    braking = drive.flags[1] != 0.0
    for i in range(n):
        effort = 0.0
        if enabled:
            effort = drive.efficiency[i] * amplifier(ps.hist[(head + depth - p.delay[i]) % depth, i], i, p)
        ps.applied[i] = effort
        ps.effort[i] = effort + drive.load[i]
        ps.damping[i] = drive.damping[i] if braking else 0.0
    ps.counters[0] = (head + 1) % depth
    ps.counters[1] = ps.counters[1] + 1
    if all_finite(ps.y):
        rk4(ps, p, p.substeps, p.servo_period / p.substeps)


@kernel
def measure_entry(ps, p, z, q) -> None:
    """:func:`measure` for Python (struct handles, :meth:`~parasync_core.structs.Struct.handle`)."""
    measure(ps[0], p[0], z, q)


@kernel
def transition_entry(ps, p, u, drive) -> None:
    """:func:`transition` for Python (struct handles)."""
    transition(ps[0], p[0], u, drive[0])


class NoiseStream:
    """The plant's standard normals, tick by tick: ``width`` per tick (the encoder noise, then the cabinet's noise
    bursts), drawn from ``numpy.random.default_rng(seed)``. Drawing N ticks at once (:meth:`block`) gives exactly
    the values of N successive :meth:`tick` calls, so the in-process runner and the plant node see the same
    noise."""

    def __init__(self, seed: int, width: int) -> None:
        self.rng = np.random.default_rng(seed)
        self.width = width

    def tick(self) -> np.ndarray:
        return self.rng.standard_normal(self.width) if self.width else np.zeros(0)

    def block(self, ticks: int) -> np.ndarray:
        return self.rng.standard_normal((ticks, self.width)) if self.width else np.zeros((ticks, 0))


def start_state(setup) -> Struct:
    """The plant of a :class:`~parasync_core.setups.PlantSetup` at t = 0: on the trajectory with its initial
    velocity (``start: on_trajectory``) or at rest at the trajectory's first pose (``at_rest``), and then, if the
    setup says so, off it by its start offsets (:func:`offset_start`)."""
    x, xd = start_pose(setup)
    if np.any(setup.start_offset) or np.any(setup.start_velocity_offset):
        x, xd = offset_start(setup, x, xd)
    return new_state(setup.params, x, xd, setup.platform.workspace)


def start_pose(setup) -> tuple[np.ndarray, np.ndarray]:
    """The start's pose and rate, before any offset: the trajectory's at t = 0, its rate only on a flying start."""
    m = setup.platform.task_dims
    x, xd, xdd = np.zeros(m), np.zeros(m), np.zeros(m)
    setup.platform.kernels['path'](0.0, setup.trajectory, x, xd, xdd)
    return x, (xd if setup.start == 'on_trajectory' else np.zeros(m))


def start_joints(setup) -> tuple[np.ndarray, np.ndarray]:
    """The joints' positions and velocities of the start before any offset."""
    return joint_state(setup, *start_pose(setup))


def joint_state(setup, x: np.ndarray, xd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The joints' positions and velocities at pose ``x`` moving at ``xd``: IK(x), J(x) ẋ."""
    return _ik(setup, x), _jacobian(setup, x) @ xd


#: Newton steps and the relative step of the difference quotient of :func:`offset_start`
START_ITERATIONS, START_STEP = 8, 1e-6


def offset_start(setup, x: np.ndarray, xd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The pose and rate whose joints are the start's moved by the setup's offsets: q(0) = IK(x) + Δq,
    q̇(0) = J(x) ẋ + Δq̇ with J = ∂IK/∂x; x(0) by Newton on IK(x(0)) = q(0), ẋ(0) = J(x(0))⁻¹ q̇(0) (J by central
    differences of the platform's ``joint_positions``; square: as many joints as task coordinates)."""
    q, qd = joint_state(setup, x, xd)
    q0 = q + np.asarray(setup.start_offset, dtype=float)
    qd0 = qd + np.asarray(setup.start_velocity_offset, dtype=float)
    x0 = np.array(x, dtype=float)
    for _ in range(START_ITERATIONS):
        x0 = x0 + np.linalg.solve(_jacobian(setup, x0), q0 - _ik(setup, x0))
    return x0, np.linalg.solve(_jacobian(setup, x0), qd0)


def _ik(setup, pose: np.ndarray) -> np.ndarray:
    """IK(pose): the platform's ``joint_positions`` slot, in Python."""
    q = np.zeros(setup.n_joints)
    setup.platform.kernels['joint_positions'](np.concatenate([pose, np.zeros_like(pose)]), setup.params.view.body, q)
    return q


def _jacobian(setup, pose: np.ndarray) -> np.ndarray:
    """∂IK/∂x at ``pose`` by central differences (relative step START_STEP)."""
    h = START_STEP * (1.0 + np.abs(pose))
    return np.stack([(_ik(setup, pose + e) - _ik(setup, pose - e)) / (2.0 * e[i]) for i, e in enumerate(np.diag(h))],
                    axis=1)


class Plant:
    """The plant of a :class:`~parasync_core.setups.PlantSetup`, tick by tick on ``engine`` (the plant node)."""

    def __init__(self, setup, engine: str | None = None) -> None:
        from .. import kernels
        self.setup = setup
        self.engine = engine or setup.engine
        self.run = kernels.build(self.engine, {'measure': measure_entry, 'transition': transition_entry},
                                 setup.platform.kernels,
                                 f'{setup.platform.name}_plant')
        self.struct = start_state(setup)
        self.ps, self.p = self.struct.handle(self.engine), setup.params.handle(self.engine)
        self.n = setup.n_joints
        self._zeros = np.zeros(self.n)

    @property
    def state(self):
        return self.struct.view

    @property
    def x(self) -> np.ndarray:
        return self.state.y[:len(self.state.y) // 2].copy()

    @property
    def xd(self) -> np.ndarray:
        return self.state.y[len(self.state.y) // 2:].copy()

    @property
    def applied(self) -> np.ndarray:
        return self.state.applied.copy()

    @property
    def tick(self) -> int:
        return int(self.state.counters[1])

    def measure(self, z=None) -> np.ndarray:
        """The encoder reading now (``z``: this tick's standard normals of the encoder noise)."""
        q = np.empty(self.n)
        self.run['measure'](self.ps, self.p, self._zeros if z is None else np.asarray(z, dtype=float), q)
        return q

    def step(self, u, drive: Struct) -> None:
        """One servo period with this tick's command ``u`` and the cabinet's ``drive``."""
        self.run['transition'](self.ps, self.p, np.asarray(u, dtype=float), drive.handle(self.engine))
