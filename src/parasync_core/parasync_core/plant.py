"""The stand-in for the PMAC rig: TAPMP rigid-body dynamics plus the cabinet's non-idealities.

Functional form after Gymnasium's ``transition(state, action, rng, params)``: frozen parameters, an immutable
state, pure functions. Randomness (encoder noise) only through a ``numpy.random.Generator`` passed in.

One servo tick k (period Ts):
1. ``measure``: the encoders report q_k = LSB · round((IK(x(t_k)) + noise) / LSB).
2. the controller answers with command u_k (command units);
3. ``transition``: the amplifier applies f = clip(κ u_(k−d), ±f_max) newtons (κ = force_per_command_unit,
   d = command_delay ticks of computation/transport delay, zero before the first command arrives), held
   constant (zero-order hold) while RK4 integrates M(x) ẍ + C ẋ + G = Jᵀ (f + f_friction) over [t_k, t_(k+1)]
   in ``substeps`` equal steps; motor friction f_friction = −c_v q̇ − F_c tanh(q̇ / v_s) (smooth sign).

``initial_state``, ``measure`` and ``transition`` are the entry points of every platform: parameters of the
Par4-like robot (:class:`parasync_core.par4.plant.Par4PlantParams`, ``platform == 'par4'``) are handed on to
:mod:`parasync_core.par4.plant`, so runner and plant node stay platform-generic.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from .integrators import rk4
from .tapmp import dynamics as dyn
from .tapmp import kinematics as kin


@dataclass(frozen=True)
class PlantParams:
    """Plant ("true") parameters; every non-ideality can be switched off with a zero."""

    body: dyn.TapmpParams = field(default_factory=dyn.TapmpParams)
    model: str = 'exact'                       # mass matrix of the physics, see tapmp.dynamics
    servo_period: float = 1e-4                 # Ts [s] (PMAC servo at 10 kHz)
    substeps: int = 1                          # RK4 steps per servo period
    viscous: tuple[float, ...] = (0.0, 0.0, 0.0)    # c_v per motor [N·s/m]
    coulomb: tuple[float, ...] = (0.0, 0.0, 0.0)    # F_c per motor [N]
    coulomb_velocity: float = 1e-4             # v_s of tanh(q̇ / v_s) [m/s]
    force_limit: tuple[float, ...] = (np.inf, np.inf, np.inf)  # amplifier saturation per motor [N]
    force_per_command_unit: float = 1.0        # κ [N per command unit]; 1 with SI force commands
    encoder_lsb: float = 0.0                   # grating resolution [m] (100 nm on the TAPMP); 0 = ideal
    noise_std: float = 0.0                     # Gaussian position noise before quantization [m]
    command_delay: int = 0                     # d, ticks between a command and its application

    platform = 'tapmp'

    @property
    def n_joints(self) -> int:
        return 3

    @property
    def L1(self) -> float:
        """Platform width [m] (reported in run_info)."""
        return self.body.L1

    @property
    def effort_limit(self) -> np.ndarray:
        """Amplifier saturation per motor [N]."""
        return np.asarray(self.force_limit, dtype=float)


@dataclass(frozen=True)
class PlantState:
    """Tick index, task-space pose and velocity, commands not yet applied, last applied motor forces."""

    k: int
    x: np.ndarray
    xd: np.ndarray
    pending: tuple[np.ndarray, ...]
    applied: np.ndarray


@dataclass(frozen=True)
class Drive:
    """What the cabinet's amplifiers do with the commanded force over one period (``parasync_core.cabinet``).

    enabled        False: no amplifier force; with ``brake_damping`` the windings are shorted (dynamic braking,
                   −c q̇ per motor), without it the motors coast
    efficiency     α per motor: the force actually produced is α f (actuator loss of efficiency, 001 eq. 9)
    load           external force per motor [N] (a load step), not part of the amplifier output
    """

    enabled: bool = True
    efficiency: np.ndarray | None = None
    load: np.ndarray | None = None
    brake_damping: np.ndarray | None = None

    def amplifier(self, force: np.ndarray) -> np.ndarray:
        if not self.enabled:
            return np.zeros_like(force)
        return force if self.efficiency is None else self.efficiency * force


def _par4():
    """The Par4 plant module (imported on use: it builds on :class:`Drive` of this module)."""
    from .par4 import plant
    return plant


def initial_state(params: PlantParams, x0: np.ndarray, xd0: np.ndarray | None = None) -> PlantState:
    """At rest (``xd0`` None) or moving at ``xd0``; no pending command, zero force applied."""
    if params.platform == 'par4':
        return _par4().initial_state(params, x0, xd0)
    n = params.n_joints
    xd0 = np.zeros(3) if xd0 is None else np.asarray(xd0, dtype=float)
    pending = tuple(np.zeros(n) for _ in range(params.command_delay))
    return PlantState(0, np.asarray(x0, dtype=float), xd0, pending, np.zeros(n))


def measure(state: PlantState, rng: np.random.Generator, params: PlantParams) -> np.ndarray:
    """Encoder reading of the three motors [m]: noise, then quantization to the grating LSB."""
    if params.platform == 'par4':
        return _par4().measure(state, rng, params)
    q = kin.inverse_pose(state.x, params.body.L1)
    if params.noise_std > 0.0:
        q = q + rng.normal(0.0, params.noise_std, q.shape)
    if params.encoder_lsb > 0.0:
        q = params.encoder_lsb * np.rint(q / params.encoder_lsb)   # = np.round of a float array, less overhead
    return q


def friction(qd: np.ndarray, params: PlantParams) -> np.ndarray:
    """Motor friction force f = −c_v q̇ − F_c tanh(q̇ / v_s) [N]."""
    f = -np.asarray(params.viscous) * qd
    if any(params.coulomb):
        f = f - np.asarray(params.coulomb) * np.tanh(qd / params.coulomb_velocity)
    return f


def motor_force(command: np.ndarray, params: PlantParams) -> np.ndarray:
    """Amplifier output f = clip(κ u, ±f_max) [N]."""
    limit = np.asarray(params.force_limit)
    return np.clip(params.force_per_command_unit * np.asarray(command, dtype=float), -limit, limit)


def derivative(y: np.ndarray, force: np.ndarray, params: PlantParams,
               damping: np.ndarray | None = None) -> np.ndarray:
    """ẏ for y = (x, ẋ) under constant motor forces ``force`` (plus −``damping`` q̇ when braking)."""
    x, xd = y[:3], y[3:]
    J = kin.jacobian(x, params.body.L1)
    qd = J @ xd
    f = force + friction(qd, params)
    if damping is not None:
        f = f - damping * qd
    u = J.T @ f
    return np.concatenate([xd, dyn.accel(x, xd, u, params.body, params.model)])


def transition(state: PlantState, command: np.ndarray, params: PlantParams, drive: Drive | None = None
               ) -> PlantState:
    """Advance one servo period with the command of this tick (applied after ``command_delay`` ticks).

    ``drive`` (from the cabinet) changes what the amplifiers produce; None is the plain, healthy rig.
    ``applied`` is the amplifier output; a load is external and not part of it.
    """
    if params.platform == 'par4':
        return _par4().transition(state, command, params, drive)
    queue = state.pending + (np.asarray(command, dtype=float),)
    force = motor_force(queue[0], params)
    damping = None
    if drive is not None:
        force = drive.amplifier(force)
        damping = None if drive.enabled else drive.brake_damping
    total = force if drive is None or drive.load is None else force + drive.load
    h = params.servo_period / params.substeps
    y = rk4(lambda y: derivative(y, total, params, damping), np.concatenate([state.x, state.xd]), h,
            params.substeps)
    return replace(state, k=state.k + 1, x=y[:3], xd=y[3:], pending=queue[1:], applied=force)
