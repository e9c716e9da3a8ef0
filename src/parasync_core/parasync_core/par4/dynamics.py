"""A Delta-style rigid-body model of the Par4-like robot in the form of 001 eq. 9 (the paper gives no masses).

The standard simplified model of Delta/Par4 robots (Codourey 1998; Pierrot et al.): each forearm pair is two
massless rods whose mass is lumped at its ends — a fraction ``elbow_fraction`` at the elbow A_i, the rest at
the platform — the upper arm is a rigid link turning about its motor axis, and the travelling plate is lumped
at P (mass, plus a rotary inertia for θ; the plate's θ–translation coupling, m_bar h² ≈ 5·10⁻⁴ kg·m², is
neglected). Kinetic and potential energy (Z up, q below the horizontal):

    T = ½ q̇ᵀ I q̇ + ½ Ṗᵀ D Ṗ,       I = diag(Iᵢ),  Iᵢ = I_arm + m_e L1² + n² (J_rotor + J_gear)
    V = Σᵢ −(m_a l_a + m_e L1) g sin qᵢ + m_P g Z,   D = diag(m_P, m_P, m_P, I_θ)

with m_e = f·m_f (elbow share), m_P = m_plate + payload + 4 (1 − f) m_f. Virtual work with q̇ = K Ṗ
(K = ∂q/∂P) and q̈ = K P̈ + κ (:func:`kinematics.motion_terms`) gives the task-space equations the plant
integrates,

    (Kᵀ I K + D) P̈ = Kᵀ (τ_net − I κ − G_q(q)) − G_D,   G_q = −(m_a l_a + m_e L1) g cos q,  G_D = (0, 0, m_P g, 0)

with τ_net = α τ − τ_f the arm torques (eq. 9: efficiency α, drive-train friction τ_f). The same model in
joint space is eq. 9 with M(q) = I + Jᵀ D J (J = K⁻¹), which the eq. 25 check uses.

Default numbers (all assumed; 001 states only the motors, 400 W Mitsubishi with MR-JE-40A, the 1:25 gears and
the materials) — see :class:`Par4Body` and :class:`Drive`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from . import kinematics as kin


@dataclass(frozen=True)
class Par4Body:
    """Link masses and inertias [kg, m, kg·m²], assumed (001 gives none).

    arm_mass 0.50 kg, arm_com 0.09 m, arm_inertia 6.5·10⁻³ kg·m²: a 181 mm aluminium arm (≈ 15 × 40 mm
    section, 0.3 kg) with its clamping hub on the gear shaft (0.2 kg near the axis): m L1²/3 for the bar plus
    the hub. forearm_mass 0.12 kg per chain: two 498 mm carbon tubes (≈ 30 g each) with four ball joints and
    springs. elbow_fraction 0.5: the usual half-and-half split of a rod with symmetric ends. plate_mass
    0.40 kg, plate_inertia 1.0·10⁻³ kg·m²: the plastic travelling plate with its parallelogram bars and the
    end effector. payload: case study 2 (2 kg), lumped at P.
    """

    arm_mass: float = 0.50
    arm_com: float = 0.09
    arm_inertia: float = 6.5e-3
    forearm_mass: float = 0.12
    elbow_fraction: float = 0.5
    plate_mass: float = 0.40
    plate_inertia: float = 1.0e-3
    payload: float = 0.0
    g: float = 9.81

    @property
    def elbow_mass(self) -> float:
        """m_e = f m_f [kg]."""
        return self.elbow_fraction * self.forearm_mass

    @property
    def platform_mass(self) -> float:
        """m_P = plate + payload + 4 (1 − f) m_f [kg]."""
        return self.plate_mass + self.payload + 4.0 * (1.0 - self.elbow_fraction) * self.forearm_mass


@dataclass(frozen=True)
class Drive:
    """One joint's drive train: MR-JE-40A amplifier in torque mode, HG-KN43 400 W motor, 1:25 gear.

    Unit conversions, each a named parameter:

    - amplifier: motor torque = ``torque_per_volt`` · volts, clipped at ``torque_limit`` (MR-JE torque mode:
      analog input TC ±8 V = maximum torque with PC13 = 100 %; HG-KN43: 1.3 N·m rated, 3.8 N·m maximum,
      so 0.475 N·m/V);
    - gear: arm torque = ``gear_ratio`` · motor torque (gear losses are part of the friction below), arm
      angle = motor angle / ``gear_ratio``;
    - encoder: ``counts_per_rev`` counts per motor revolution as the STM32 counts them (MR-JE encoder pulse
      output, PA15 = 4000 pulses/rev, ×4 quadrature = 16 000), i.e. 2π / (16 000 · 25) = 1.57·10⁻⁵ rad at the arm.

    Reflected inertia n² (J_rotor + J_gear): HG-KN43 rotor 0.371·10⁻⁴ kg·m² (catalogue), an assumed
    0.06·10⁻⁴ kg·m² for a 1:25 planetary gear at its input: 0.0269 kg·m² at the arm, the largest term of Iᵢ.
    """

    gear_ratio: float = 25.0
    rotor_inertia: float = 0.371e-4
    gear_inertia: float = 0.06e-4
    torque_per_volt: float = 0.475
    torque_limit: float = 3.8
    counts_per_rev: float = 16000.0

    @property
    def reflected_inertia(self) -> float:
        """n² (J_rotor + J_gear) [kg·m²] at the arm."""
        return self.gear_ratio ** 2 * (self.rotor_inertia + self.gear_inertia)

    @property
    def arm_torque_per_volt(self) -> float:
        """n · torque_per_volt [N·m/V] at the arm, below saturation."""
        return self.gear_ratio * self.torque_per_volt

    @property
    def rad_per_count(self) -> float:
        """Arm angle of one encoder count [rad]."""
        return 2.0 * np.pi / (self.counts_per_rev * self.gear_ratio)

    def arm_torque(self, volts: np.ndarray) -> np.ndarray:
        """τ = n · clip(k_V u, ±τ_max) [N·m at the arm] for amplifier inputs ``volts`` [V]."""
        motor = np.clip(self.torque_per_volt * np.asarray(volts, dtype=float), -self.torque_limit, self.torque_limit)
        return self.gear_ratio * motor


@dataclass(frozen=True)
class Par4Model:
    """A model of the whole robot as the controller knows it: geometry, body and the drive's V → N·m."""

    geometry: kin.Par4Geometry = field(default_factory=kin.Par4Geometry)
    body: Par4Body = field(default_factory=Par4Body)
    drive: Drive = field(default_factory=Drive)

    def command_mass_matrix(self, P: np.ndarray) -> np.ndarray:
        """M(q) / (n k_V) at pose P [V·s²/rad]: eq. 9's inertia in the units of the command (for eq. 25)."""
        return joint_mass_matrix(P, self.body, self.drive, self.geometry) / self.drive.arm_torque_per_volt


def joint_inertia(body: Par4Body, drive: Drive, geom: kin.Par4Geometry) -> float:
    """Iᵢ = I_arm + m_e L1² + n² (J_rotor + J_gear) [kg·m²] (the same for every arm)."""
    return body.arm_inertia + body.elbow_mass * geom.L1 ** 2 + drive.reflected_inertia


def plate_matrix(body: Par4Body) -> np.ndarray:
    """D = diag(m_P, m_P, m_P, I_θ) [kg, kg·m²]."""
    m = body.platform_mass
    return np.diag([m, m, m, body.plate_inertia])


def gravity_moment(body: Par4Body, geom: kin.Par4Geometry) -> float:
    """(m_a l_a + m_e L1) g [N·m], the arm's gravity torque at q = 0."""
    return (body.arm_mass * body.arm_com + body.elbow_mass * geom.L1) * body.g


def joint_gravity(q: np.ndarray, body: Par4Body, geom: kin.Par4Geometry) -> np.ndarray:
    """G_q = ∂V_arms/∂q = −(m_a l_a + m_e L1) g cos q [N·m]."""
    return -gravity_moment(body, geom) * np.cos(q)


def joint_mass_matrix(P: np.ndarray, body: Par4Body, drive: Drive, geom: kin.Par4Geometry) -> np.ndarray:
    """M(q) = I + Jᵀ D J at the pose P [kg·m²] (eq. 9 in joint space)."""
    J = kin.jacobian(P, geom)
    return joint_inertia(body, drive, geom) * np.eye(kin.N_ARMS) + J.T @ plate_matrix(body) @ J


def accel(P: np.ndarray, Pd: np.ndarray, tau: np.ndarray, body: Par4Body, drive: Drive, geom: kin.Par4Geometry,
          friction: Callable[[np.ndarray], np.ndarray] | None = None) -> np.ndarray:
    """P̈ from (Kᵀ I K + D) P̈ = Kᵀ (τ − τ_f(q̇) − I κ − G_q) − G_D (module doc).

    ``tau``: arm torques α τ [N·m]; ``friction``: τ_f as a function of the joint rates q̇ = K Ṗ (none if None).
    """
    q, K, qd, kappa = kin.motion_terms(P, Pd, geom)
    Ii = joint_inertia(body, drive, geom)
    net = tau if friction is None else tau - friction(qd)
    rhs = K.T @ (net - Ii * kappa - joint_gravity(q, body, geom))
    rhs[2] -= body.platform_mass * body.g
    return np.linalg.solve(Ii * K.T @ K + plate_matrix(body), rhs)


def energy(P: np.ndarray, Pd: np.ndarray, body: Par4Body, drive: Drive, geom: kin.Par4Geometry) -> float:
    """T + V [J] (module doc)."""
    q = kin.inverse(P, geom)
    qd = kin.inverse_jacobian(P, geom) @ Pd
    T = 0.5 * joint_inertia(body, drive, geom) * qd @ qd + 0.5 * Pd @ plate_matrix(body) @ Pd
    V = -gravity_moment(body, geom) * np.sum(np.sin(q)) + body.platform_mass * body.g * P[2]
    return float(T + V)
