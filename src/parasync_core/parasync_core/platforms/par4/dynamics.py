"""A Delta-style rigid-body model of the Par4-like robot in the form of 001 eq. 9 (the paper gives no masses), as
kernels.

The standard simplified model of Delta/Par4 robots (Codourey 1998; Pierrot et al.): each forearm pair is two
massless rods whose mass is lumped at its ends — a fraction ``elbow_fraction`` at the elbow A_i, the rest at
the platform — the upper arm is a rigid link turning about its motor axis, and the travelling plate is lumped
at P (mass, plus a rotary inertia for θ; the plate's θ–translation coupling, m_bar h² ≈ 5·10⁻⁴ kg·m², is
neglected). Kinetic and potential energy (Z up, q below the horizontal):

    T = ½ q̇ᵀ I q̇ + ½ Ṗᵀ D Ṗ,       I = diag(Iᵢ),  Iᵢ = I_arm + m_e L1² + n² (J_rotor + J_gear)
    V = Σᵢ −(m_a l_a + m_e L1) g sin qᵢ + m_P g Z,   D = diag(m_P, m_P, m_P, I_θ)

with m_e = f·m_f (elbow share), m_P = m_plate + payload + 4 (1 − f) m_f. Virtual work with q̇ = K Ṗ
(K = ∂q/∂P) and q̈ = K P̈ + κ (:func:`.kinematics.motion_terms`) gives the task-space equations the plant
integrates,

    (Kᵀ I K + D) P̈ = Kᵀ (τ_net − I κ − G_q(q)) − G_D,   G_q = −(m_a l_a + m_e L1) g cos q,  G_D = (0, 0, m_P g, 0)

with τ_net = α τ − τ_f the arm torques (eq. 9: efficiency α, drive-train friction τ_f). The same model in
joint space is eq. 9 with M(q) = I + Jᵀ D J (J = K⁻¹), which the eq. 25 check uses.

Three structs: :func:`body` (masses), :func:`drive_train` (the drive's conversions and reflected inertia) and
:func:`model` (geometry + body + drive train): the plant's true rig (``p.body`` of the plant parameters) and the
controller's nominal robot have the same layout. Default numbers (all assumed; 001 states only the motors, 400 W
Mitsubishi with MR-JE-40A, the 1:25 gears and the materials) — see :data:`BODY` and :data:`DRIVE_TRAIN`.

Scratch (``ps.ws`` of the plant, ``cs.ws`` of the controller, the reference's ``ws``), :data:`WORKSPACE` floats:
A [0:16], b [16:20], K [20:36], q [36:40], q̇ [40:44], κ [44:48], a 4 × 4 matrix [48:64], a right-hand side [64:68].
"""
from __future__ import annotations

import math

import numpy as np

from ...elementary import cos
from ...kernels import kernel, quotient
from ...sim.actuation import friction
from ...sim.linalg import solve
from ...structs import Struct
from . import kinematics as kin
from .kinematics import FK_MAX_ITER, FK_TOL, N_ARMS, forward, jacobian_transpose_times, motion_terms

WORKSPACE = 68

#: Link masses and inertias [kg, m, kg·m²], assumed (001 gives none): the one source of the robot's numbers, the
#: plant's true rig and the controller's nominal model alike unless a file says otherwise (README "The 4-DOF
#: robot"). arm_mass 0.7 kg, arm_com 0.09 m, arm_inertia 8·10⁻³ kg·m²: a 181 mm aluminium arm (≈ 15 × 40 mm
#: section, 0.3 kg) with its clamping hub on the gear shaft and the elbow fitting. forearm_mass 0.2 kg per chain:
#: two 498 mm carbon tubes with four ball joints and springs. elbow_fraction 0.5: the usual half-and-half split of
#: a rod with symmetric ends. plate_mass 0.8 kg, plate_inertia 1.0·10⁻³ kg·m²: the plastic travelling plate with
#: its parallelogram bars and the end effector. payload: case study 2 (2 kg), lumped at P.
BODY = {'arm_mass': 0.7, 'arm_com': 0.09, 'arm_inertia': 8.0e-3, 'forearm_mass': 0.2, 'elbow_fraction': 0.5,
        'plate_mass': 0.8, 'plate_inertia': 1.0e-3, 'payload': 0.0, 'g': 9.81}

#: One joint's drive train: MR-JE-40A amplifier in torque mode, HG-KN43 400 W motor, 1:25 gear.
#:
#: - amplifier: motor torque = ``torque_per_volt`` · volts, clipped at ``torque_limit`` (MR-JE torque mode:
#:   analog input TC ±8 V = maximum torque with PC13 = 100 %; HG-KN43: 1.3 N·m rated, 3.8 N·m maximum,
#:   so 0.475 N·m/V) — the generic amplifier of :mod:`parasync_core.sim.actuation` with k = k_V, r = n;
#: - gear: arm torque = ``gear_ratio`` · motor torque (gear losses are part of the friction), arm
#:   angle = motor angle / ``gear_ratio``;
#: - encoder: ``counts_per_rev`` counts per motor revolution as the STM32 counts them (MR-JE encoder pulse
#:   output, PA15 = 4000 pulses/rev, ×4 quadrature = 16 000), i.e. 2π / (16 000 · 25) = 1.57·10⁻⁵ rad at the arm.
#:
#: Reflected inertia n² (J_rotor + J_gear): HG-KN43 rotor 0.371·10⁻⁴ kg·m² (catalogue), an assumed
#: 0.06·10⁻⁴ kg·m² for a 1:25 planetary gear at its input: 0.0269 kg·m² at the arm, the largest term of Iᵢ.
DRIVE_TRAIN = {'gear_ratio': 25.0, 'rotor_inertia': 0.371e-4, 'gear_inertia': 0.06e-4, 'torque_per_volt': 0.475,
               'torque_limit': 3.8, 'counts_per_rev': 16000.0}


def body(arm_mass: float = BODY['arm_mass'], arm_com: float = BODY['arm_com'],
         arm_inertia: float = BODY['arm_inertia'], forearm_mass: float = BODY['forearm_mass'],
         elbow_fraction: float = BODY['elbow_fraction'], plate_mass: float = BODY['plate_mass'],
         plate_inertia: float = BODY['plate_inertia'], payload: float = BODY['payload'], g: float = BODY['g']
         ) -> Struct:
    """The masses of :data:`BODY` (SI)."""
    return Struct('Par4Body', arm_mass=float(arm_mass), arm_com=float(arm_com), arm_inertia=float(arm_inertia),
                  forearm_mass=float(forearm_mass), elbow_fraction=float(elbow_fraction),
                  plate_mass=float(plate_mass), plate_inertia=float(plate_inertia), payload=float(payload),
                  g=float(g))


def drive_train(gear_ratio: float = DRIVE_TRAIN['gear_ratio'], rotor_inertia: float = DRIVE_TRAIN['rotor_inertia'],
                gear_inertia: float = DRIVE_TRAIN['gear_inertia'],
                torque_per_volt: float = DRIVE_TRAIN['torque_per_volt'],
                torque_limit: float = DRIVE_TRAIN['torque_limit'],
                counts_per_rev: float = DRIVE_TRAIN['counts_per_rev']) -> Struct:
    """The drive train of :data:`DRIVE_TRAIN` (SI; the same for the four joints)."""
    return Struct('Par4DriveTrain', gear_ratio=float(gear_ratio), rotor_inertia=float(rotor_inertia),
                  gear_inertia=float(gear_inertia), torque_per_volt=float(torque_per_volt),
                  torque_limit=float(torque_limit), counts_per_rev=float(counts_per_rev))


def model(geometry: Struct | None = None, body_: Struct | None = None, drive: Struct | None = None) -> Struct:
    """The whole robot: geometry (:func:`.kinematics.geometry`), body, drive train — the plant's true rig or the
    controller's nominal model (defaults: Table 1, :data:`BODY`, :data:`DRIVE_TRAIN`)."""
    return Struct('Par4Model', geometry=kin.geometry() if geometry is None else geometry,
                  body=body() if body_ is None else body_, drive=drive_train() if drive is None else drive)


# --- derived constants (a few flops; computed where used, so a struct holds only the declared values) ---------

@kernel
def reflected_inertia(dr) -> float:
    """n² (J_rotor + J_gear) [kg·m²] at the arm."""
    return dr.gear_ratio * dr.gear_ratio * (dr.rotor_inertia + dr.gear_inertia)


@kernel
def arm_torque_per_volt(dr) -> float:
    """n k_V [N·m/V] at the arm, below saturation."""
    return dr.gear_ratio * dr.torque_per_volt


@kernel
def elbow_mass(b) -> float:
    """m_e = f m_f [kg]."""
    return b.elbow_fraction * b.forearm_mass


@kernel
def platform_mass(b) -> float:
    """m_P = plate + payload + 4 (1 − f) m_f [kg]."""
    return b.plate_mass + b.payload + 4.0 * (1.0 - b.elbow_fraction) * b.forearm_mass


@kernel
def joint_inertia(m) -> float:
    """Iᵢ = I_arm + m_e L1² + n² (J_rotor + J_gear) [kg·m²] (the same for every arm)."""
    L1 = m.geometry.L1
    return m.body.arm_inertia + elbow_mass(m.body) * (L1 * L1) + reflected_inertia(m.drive)


@kernel
def gravity_moment(m) -> float:
    """(m_a l_a + m_e L1) g [N·m], the arm's gravity torque at q = 0."""
    b = m.body
    return (b.arm_mass * b.arm_com + elbow_mass(b) * m.geometry.L1) * b.g


@kernel
def joint_gravity(q: float, gm: float) -> float:
    """G_q,i = ∂V_arms/∂qᵢ = −(m_a l_a + m_e L1) g cos qᵢ [N·m] (``gm``: :func:`gravity_moment`)."""
    return -gm * cos(q)


# --- the slots ----------------------------------------------------------------------------------------------

@kernel
def derivative(ps, p, y, out) -> None:
    """Slot ``derivative``: ẏ for y = (P, Ṗ), P̈ from (Kᵀ I K + D) P̈ = Kᵀ (τ − τ_f(q̇) − I κ − G_q) − G_D (module
    doc) with τ the arm torques ``ps.effort`` [N·m] (α τ plus any external load, from the generic transition),
    τ_f = c_v q̇ + F_c tanh(q̇/v_s) + ``ps.damping`` q̇ (the drive-train friction of
    :func:`parasync_core.sim.actuation.friction`, plus the braking damping), q̇ = K Ṗ. ``p.body``: the rig
    (:func:`model`). A NaN state gives a NaN derivative (nothing raises)."""
    m, ws = p.body, ps.ws
    g, bd = m.geometry, m.body
    A, b, K, q, qd, kappa, M, rhs = ws[0:16], ws[16:20], ws[20:36], ws[36:40], ws[40:44], ws[44:48], ws[48:64], \
        ws[64:68]
    P, Pd = y[0:4], y[4:8]
    motion_terms(P, Pd, g, q, A, b, K, qd, kappa)
    Ii = joint_inertia(m)
    gm = gravity_moment(m)
    for i in range(N_ARMS):       # v = τ − τ_f − I κ − G_q, kept in qd (q̇ is not needed after this)
        net = ps.effort[i] - (friction(qd[i], i, p) + ps.damping[i] * qd[i])
        qd[i] = net - Ii * kappa[i] - joint_gravity(q[i], gm)
    for i in range(N_ARMS):
        s = 0.0
        for k in range(N_ARMS):
            s = s + K[4 * k + i] * qd[k]
        rhs[i] = s
        for j in range(N_ARMS):   # Kᵀ I K
            s = 0.0
            for k in range(N_ARMS):
                s = s + Ii * K[4 * k + i] * K[4 * k + j]
            M[4 * i + j] = s
    mP = platform_mass(bd)
    rhs[2] = rhs[2] - mP * bd.g
    M[0] = M[0] + mP
    M[5] = M[5] + mP
    M[10] = M[10] + mP
    M[15] = M[15] + bd.plate_inertia
    solve(M, rhs, N_ARMS)
    for i in range(N_ARMS):
        out[i] = Pd[i]
        out[4 + i] = rhs[i]


@kernel
def dynamics_compensation(model, cs, q, ref, out) -> None:
    """Slot ``dynamics_compensation``: SC–DC and APD–DC of 000 (eq. 25–26, 38–39) on the robot of 001.

    000's u_d = J⁻ᵀ(x)(M(x) ẍ_d + C(x, ẋ) ẋ_d + G(x)) in the Par4's task-space model (module doc),
    (Kᵀ I K + D) P̈ + Kᵀ I κ(P, Ṗ) + Kᵀ G_q + G_D = Kᵀ τ, solved for τ at the desired acceleration:

        τ_d = I (K P̈_d + κ(P, Ṗ_d)) + G_q(q) + Jᵀ (D P̈_d + G_D)      [N·m],   out = τ_d / (n k_V)   [V]

    (the generic :func:`parasync_core.control.compensation.dynamics` multiplies by K_T) at the measured pose
    P = FK(q) (Newton, :func:`.kinematics.forward`, warm-started at the previous tick's pose ``cs.pose``, valid
    while ``cs.counters[1]`` = 1; the first call, and the one after a failure, start from the reference pose
    ``ref.x``), q = IK(P). The Par4's velocity terms are a quadratic form κ(P, Ṗ) without a factored C;
    κ(P, Ṗ_d) — the desired velocity in both slots, where eq. 26 has C(x, ẋ) ẋ_d — keeps the encoders' backward
    differences out of the feedforward. ``model`` is the controller's nominal robot, not the plant's true one.
    Readings no pose reaches (Newton does not converge) give a NaN compensation and drop the warm start.
    """
    g, bd, ws, P = model.geometry, model.body, cs.ws, cs.pose
    A, b, K, qk, qd, kappa, M, v = ws[0:16], ws[16:20], ws[20:36], ws[36:40], ws[40:44], ws[44:48], ws[48:64], \
        ws[64:68]
    if cs.counters[1] == 0:
        for j in range(N_ARMS):
            P[j] = ref.x[j]
    ok = forward(q, g, P, A, v, FK_MAX_ITER, FK_TOL)
    cs.counters[1] = 1 if ok else 0
    xd, xdd = ref.xd, ref.xdd
    motion_terms(P, xd, g, qk, A, b, K, qd, kappa)
    mP = platform_mass(bd)
    v[0] = mP * xdd[0]                                # D P̈_d + G_D
    v[1] = mP * xdd[1]
    v[2] = mP * xdd[2] + mP * bd.g
    v[3] = bd.plate_inertia * xdd[3]
    jacobian_transpose_times(A, b, v, M)
    Ii = joint_inertia(model)
    gm = gravity_moment(model)
    scale = arm_torque_per_volt(model.drive)
    for i in range(N_ARMS):
        s = 0.0
        for j in range(N_ARMS):
            s = s + K[4 * i + j] * xdd[j]
        out[i] = quotient(Ii * (s + kappa[i]) + joint_gravity(qk[i], gm) + v[i], scale)


# --- set-up time (numpy allowed) ------------------------------------------------------------------------------

def _terms(m, P, Pd=None):
    """q, A, b, K, q̇, κ at (P, Ṗ) by the kernels (CPython), as arrays; ``m``: a model struct or its view."""
    m = m.view if isinstance(m, Struct) else m
    q, b, qd, kappa, A, K = np.zeros(4), np.zeros(4), np.zeros(4), np.zeros(4), np.zeros(16), np.zeros(16)
    motion_terms(np.asarray(P, dtype=float), np.zeros(4) if Pd is None else np.asarray(Pd, dtype=float),
                 m.geometry, q, A, b, K, qd, kappa)
    return q, A.reshape(4, 4), b, K.reshape(4, 4), qd, kappa


def plate_matrix(m) -> np.ndarray:
    """D = diag(m_P, m_P, m_P, I_θ) [kg, kg·m²]."""
    m = m.view if isinstance(m, Struct) else m
    mP = platform_mass(m.body)
    return np.diag([mP, mP, mP, m.body.plate_inertia])


def joint_mass_matrix(m, P) -> np.ndarray:
    """M(q) = I + Jᵀ D J at the pose P [kg·m²] (eq. 9 in joint space), J = −A⁻¹B (eq. 7)."""
    m = m.view if isinstance(m, Struct) else m
    _, A, b, _, _, _ = _terms(m, P)
    J = -np.linalg.solve(A, np.diag(b))
    return joint_inertia(m) * np.eye(N_ARMS) + J.T @ plate_matrix(m) @ J


def command_mass_matrix(m, P) -> np.ndarray:
    """M(q) / (n k_V) at pose P [V·s²/rad]: eq. 9's inertia in the units of the command (for 001 eq. 25)."""
    m = m.view if isinstance(m, Struct) else m
    return joint_mass_matrix(m, P) / arm_torque_per_volt(m.drive)


def energy(m, P, Pd) -> float:
    """T + V [J] (module doc) at (P, Ṗ)."""
    m = m.view if isinstance(m, Struct) else m
    q, _, _, _, qd, _ = _terms(m, P, Pd)
    Pd = np.asarray(Pd, dtype=float)
    T = 0.5 * joint_inertia(m) * qd @ qd + 0.5 * Pd @ plate_matrix(m) @ Pd
    V = -gravity_moment(m) * np.sum(np.sin(q)) + platform_mass(m.body) * m.body.g * P[2]
    return float(T + V)


def lsb(dr) -> float:
    """One encoder count at the arm, 2π / (cpr · n) [rad]."""
    return 2.0 * math.pi / (dr.counts_per_rev * dr.gear_ratio)
