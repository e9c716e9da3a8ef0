"""The stand-in for the STM32 cabinet and the Par4-like robot it drives (001 Section 4.1, Figure 6).

Same functional form as :mod:`parasync_core.plant` (frozen parameters, immutable state, pure functions). The state
is the platform pose P and its rate Ṗ (task space, so the joints come from the closed-form IK and no forward
kinematics is ever iterated in the loop). One servo tick k (Ts = 5 ms, 200 Hz):

1. ``measure``: the master board reads the encoders, counts = round(n · cpr · qᵢ / 2π) at the motors (before the
   gear), and converts them to arm angles q = counts · 2π / (cpr · n) [rad];
2. the controller answers with the amplifier input u_k [V];
3. ``transition``: each amplifier applies τᵢ = n · clip(k_V u_(k−dᵢ), ±τ_max) at the arm (dᵢ = ``command_delay``
   ticks: 0 on the master board's joints, 1 where the command crosses the CAN link to the slave board, if
   enabled), held over [t_k, t_(k+1)] (zero-order hold) while RK4 integrates eq. 9,
   M(q) q̈ + C q̇ + G + τ_f = α τ, in task space (:func:`dynamics.accel`), ``substeps`` steps per tick.

Drive-train friction at the arm (gear + motor, reflected): τ_f = c_v q̇ + F_c tanh(q̇ / v_s). The viscous part is
what keeps SPD–TDE as printed stable at 200 Hz (README, "Hazard"). The efficiency α of eq. 9 (case study 3), load
steps and disabled amplifiers come from the cabinet (:mod:`parasync_core.cabinet`) as a
:class:`parasync_core.plant.Drive`, exactly as for the TAPMP: faults scheduled in sim time, the same in-process
and in the graph.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..integrators import rk4
from ..plant import Drive
from . import dynamics as dyn
from . import kinematics as kin

ZEROS = (0.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Par4PlantParams:
    """The rig: geometry (Table 1), assumed masses, drive train, friction, delays, faults. SI units."""

    geometry: kin.Par4Geometry = field(default_factory=kin.Par4Geometry)
    body: dyn.Par4Body = field(default_factory=dyn.Par4Body)
    drive: dyn.Drive = field(default_factory=dyn.Drive)
    servo_period: float = 0.005                   # Ts [s] (001 Section 4.2: 0.005 s)
    substeps: int = 2                             # RK4 steps per servo period
    viscous: tuple[float, ...] = ZEROS            # c_v per joint at the arm [N·m·s/rad]
    coulomb: tuple[float, ...] = ZEROS            # F_c per joint at the arm [N·m]
    coulomb_velocity: float = 0.05                # v_s of tanh(q̇ / v_s) [rad/s]
    command_delay: tuple[int, ...] = (0, 0, 0, 0)  # dᵢ, ticks between a command and its application

    platform = 'par4'
    n_joints = kin.N_ARMS

    @property
    def L1(self) -> float:
        """Active-arm length [m] (reported in run_info)."""
        return self.geometry.L1

    @property
    def encoder_lsb(self) -> float:
        """One encoder count at the arm [rad] (the cabinet re-quantizes injected noise with it)."""
        return self.drive.rad_per_count

    @property
    def effort_limit(self) -> np.ndarray:
        """Largest arm torque the amplifiers can apply, n τ_max [N·m]."""
        return np.full(self.n_joints, self.drive.gear_ratio * self.drive.torque_limit)


@dataclass(frozen=True)
class Par4State:
    """Tick index, platform pose and rate, the last max(dᵢ) commands (oldest first), last applied torques."""

    k: int
    x: np.ndarray
    xd: np.ndarray
    pending: tuple[np.ndarray, ...]
    applied: np.ndarray


def initial_state(params: Par4PlantParams, x0: np.ndarray, xd0: np.ndarray | None = None) -> Par4State:
    """At pose ``x0`` = (X, Y, Z, θ), at rest or moving at ``xd0``; nothing pending, zero torque applied."""
    xd0 = np.zeros(4) if xd0 is None else np.asarray(xd0, dtype=float)
    pending = tuple(np.zeros(params.n_joints) for _ in range(max(params.command_delay)))
    return Par4State(0, np.asarray(x0, dtype=float), xd0, pending, np.zeros(params.n_joints))


def measure(state: Par4State, rng: np.random.Generator, params: Par4PlantParams) -> np.ndarray:
    """Encoder reading at the arms [rad]: motor-side counts (quantized) converted through the gear.

    Incremental encoders have no read noise, so ``rng`` is not drawn from (kept for the common signature).
    """
    lsb = params.drive.rad_per_count
    return lsb * np.round(kin.inverse(state.x, params.geometry) / lsb)


def friction(qd: np.ndarray, params: Par4PlantParams) -> np.ndarray:
    """τ_f = c_v q̇ + F_c tanh(q̇ / v_s) [N·m], opposing the motion (it enters eq. 9 on the left)."""
    return np.asarray(params.viscous) * qd + np.asarray(params.coulomb) * np.tanh(qd / params.coulomb_velocity)


def derivative(y: np.ndarray, tau: np.ndarray, params: Par4PlantParams,
               damping: np.ndarray | None = None) -> np.ndarray:
    """ẏ for y = (P, Ṗ) under constant arm torques ``tau`` [N·m], the drive-train friction and, when the
    amplifiers brake, −``damping`` q̇."""
    def resisting(qd: np.ndarray) -> np.ndarray:
        f = friction(qd, params)
        return f if damping is None else f + damping * qd
    acc = dyn.accel(y[:4], y[4:], tau, params.body, params.drive, params.geometry, resisting)
    return np.concatenate([y[4:], acc])


def applied_volts(queue: tuple[np.ndarray, ...], params: Par4PlantParams) -> np.ndarray:
    """Per joint the command of dᵢ ticks ago; ``queue`` ends with this tick's command."""
    return np.array([queue[-1 - d][i] for i, d in enumerate(params.command_delay)])


def transition(state: Par4State, command: np.ndarray, params: Par4PlantParams, drive: Drive | None = None
               ) -> Par4State:
    """Advance one servo period with this tick's command [V] (joint i applied after dᵢ ticks).

    ``drive`` (from the cabinet): efficiency α (eq. 9), external load torques [N·m], disabled amplifiers; None is
    the healthy rig. ``applied`` is the amplifier output at the arm (α τ; zero when disabled), as for the TAPMP.
    A state that has left the workspace (NaN pose: the run diverged) stays NaN; the analysis flags it.
    """
    queue = state.pending + (np.asarray(command, dtype=float),)
    tau = params.drive.arm_torque(applied_volts(queue, params))
    total, damping = tau, None
    if drive is not None:
        tau = drive.amplifier(tau)
        total = tau if drive.load is None else tau + drive.load
        damping = None if drive.enabled else drive.brake_damping
    y = np.concatenate([state.x, state.xd])
    if np.all(np.isfinite(y)):
        h = params.servo_period / params.substeps
        with np.errstate(invalid='ignore'):
            y = rk4(lambda s: derivative(s, total, params, damping), y, h, params.substeps)
    pending = queue[len(queue) - len(state.pending):] if state.pending else ()
    return replace(state, k=state.k + 1, x=y[:4], xd=y[4:], pending=pending, applied=tau)
