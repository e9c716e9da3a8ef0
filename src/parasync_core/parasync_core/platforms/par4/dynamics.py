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

"""A Delta-style rigid-body model of the Par4-like robot in the form of 001 eq. 9 (the paper gives no masses), as
kernels.

The standard simplified model of Delta/Par4 robots (Codourey 1998; Pierrot et al.): each forearm pair is two
massless rods whose mass is lumped at its ends — a fraction ``elbow_fraction`` at the elbow A_i, the rest at
its ball pair — and the upper arm is a rigid link turning about its motor axis. The travelling plate is the two
bars of a Par4 plate (:mod:`.kinematics`): bar A carries P and the ball pairs of arms 3–4, bar B those of arms
1–2 and sits at P + h o(θ), o(θ) = (−sin θ, cos θ, 0); both translate, the parallelogram links turn with θ.
Kinetic and potential energy (Z up, q below the horizontal):

    T = ½ q̇ᵀ I q̇ + ½ m_A |Ṗ|² + ½ m_B |Ṗ + h θ̇ e|² + ½ I_θ θ̇² = ½ q̇ᵀ I q̇ + ½ Ṗᵀ D(θ) Ṗ
    e = do/dθ = (−cos θ, −sin θ, 0)
    I = diag(Iᵢ),  Iᵢ = I_arm + m_e L1² + n² (J_rotor + J_gear)
    D(θ) = [[m_P 1₃, m_B h e], [m_B h eᵀ, I_θ + m_B h²]]
    V = Σᵢ −(m_a l_a + m_e L1) g sin qᵢ + m_P g Z

with m_e = f·m_f (elbow share), m_B = b·m_plate + 2 (1 − f) m_f (bar B: share b of the plate, arms 1–2),
m_A = (1 − b) m_plate + payload + 2 (1 − f) m_f (bar A: the rest, the payload at P, arms 3–4), m_P = m_A + m_B.
The first-order m_B h terms couple θ with X, Y; Lagrange's equations add the velocity term
c_D = m_B h θ̇² (de/dθ, 0) = m_B h θ̇² (sin θ, −cos θ, 0, 0) (the θ row has none: |e| = 1). Virtual work with
q̇ = K Ṗ (K = ∂q/∂P) and q̈ = K P̈ + κ (:func:`.kinematics.motion_terms`) gives the task-space equations the
plant integrates,

    (Kᵀ I K + D(θ)) P̈ = Kᵀ (τ_net − I κ − G_q(q)) − c_D − G_D,   G_q = −(m_a l_a + m_e L1) g cos q,
    G_D = (0, 0, m_P g, 0)

with τ_net = α τ − τ_f the arm torques (eq. 9: efficiency fault α, drive-train friction τ_f; τ = η n τ_motor,
:data:`DRIVE_TRAIN`). The same model in joint space is eq. 9 with M(q) = I + Jᵀ D(θ) J (J = K⁻¹), which the
eq. 25 check uses.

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

from ...elementary import cos, sin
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
#: a rod with symmetric ends. plate_mass 0.8 kg: the plastic travelling plate, two bars of 0.32 kg and a 0.16 kg
#: end effector on the bar of P, so bar_fraction 0.4 of it on bar B (arms 1–2); plate_inertia 1.0·10⁻³ kg·m²:
#: the parallelogram links turning with θ. payload: case study 2 (2 kg), at P (bar A).
BODY = {'arm_mass': 0.7, 'arm_com': 0.09, 'arm_inertia': 8.0e-3, 'forearm_mass': 0.2, 'elbow_fraction': 0.5,
        'plate_mass': 0.8, 'bar_fraction': 0.4, 'plate_inertia': 1.0e-3, 'payload': 0.0, 'g': 9.81}

#: One joint's drive train: MR-JE-40A amplifier in torque mode, HG-KN43 400 W motor, 1:25 gear.
#:
#: - amplifier: motor torque τ_m = ``torque_per_volt`` · volts, clipped at ``torque_limit`` (MR-JE torque mode:
#:   analog input TC ±8 V = maximum torque with PC13 = 100 %; HG-KN43: 1.3 N·m rated, 3.8 N·m maximum,
#:   so 0.475 N·m/V) — the generic amplifier of :mod:`parasync_core.sim.actuation` with k = k_V, r = η n;
#: - gear: arm torque τ = η n τ_m (``efficiency`` η, ``gear_ratio`` n; one η in both directions of the power
#:   flow, a simplification), arm angle = motor angle / n. η = 0.94: a 2-stage planetary gearhead (25 = 5 × 5)
#:   at rated load, catalogue class 0.92–0.95 (≈ 0.97 per stage);
#: - encoder: ``counts_per_rev`` counts per motor revolution as the STM32 counts them (MR-JE encoder pulse
#:   output, PA15 = 4000 pulses/rev, ×4 quadrature = 16 000), i.e. 2π / (16 000 · 25) = 1.57·10⁻⁵ rad at the arm;
#: - motor ratings (HG-KN43 catalogue): ``rated_torque`` 1.3 N·m, ``rated_speed`` 3000 r/min, ``max_speed``
#:   6000 r/min (the maximum torque is ``torque_limit``): the report's RMS-torque and speed checks.
#:
#: Reflected inertia n² (J_rotor + J_gear): HG-KN43 rotor 0.371·10⁻⁴ kg·m² (catalogue), an assumed
#: 0.06·10⁻⁴ kg·m² for a 1:25 planetary gear at its input: 0.0269 kg·m² at the arm, the largest term of Iᵢ.
DRIVE_TRAIN = {'gear_ratio': 25.0, 'rotor_inertia': 0.371e-4, 'gear_inertia': 0.06e-4, 'torque_per_volt': 0.475,
               'torque_limit': 3.8, 'counts_per_rev': 16000.0, 'efficiency': 0.94, 'rated_torque': 1.3,
               'rated_speed': 3000.0, 'max_speed': 6000.0}

#: The drive train's friction at the motor shaft (motor bearings and oil seal + the gearhead's no-load running
#: torque), assumed within what a 400 W servo with a 2-stage planetary shows: Coulomb 0.04 N·m (3 % of the
#: rated 1.3 N·m) and viscous 8·10⁻⁵ N·m·s/rad (0.025 N·m, 2 % of rated, more at 3000 r/min): 0.065 N·m of drag
#: at rated speed, 5 % of the rated torque. Referred to the arm through the gear (:func:`arm_friction`).
MOTOR_FRICTION = {'coulomb': 0.04, 'viscous': 8.0e-5}


def arm_friction(gear_ratio: float = DRIVE_TRAIN['gear_ratio'], coulomb: float = MOTOR_FRICTION['coulomb'],
                 viscous: float = MOTOR_FRICTION['viscous']) -> tuple[float, float]:
    """(F_c, c_v) at the arm of motor-side friction (F_m [N·m], c_m [N·m·s/rad]): F_c = n F_m [N·m] (a torque
    through the gear), c_v = n² c_m [N·m·s/rad] (a torque ∝ the motor speed n q̇) — the platform's defaults of the
    generic ``coulomb`` and ``viscous``: 1.0 N·m and 0.05 N·m·s/rad."""
    return gear_ratio * coulomb, gear_ratio * gear_ratio * viscous


def _values(defaults: dict, values: dict) -> dict:
    """``defaults`` with ``values`` put in, as floats (a key not in ``defaults`` is a TypeError)."""
    unknown = sorted(set(values) - set(defaults))
    if unknown:
        raise TypeError(f'unknown keys {unknown}')
    return {k: float(values.get(k, v)) for k, v in defaults.items()}


def body(**values: float) -> Struct:
    """The masses of :data:`BODY` (SI), any of them replaced by ``values``."""
    return Struct('Par4Body', **_values(BODY, values))


def drive_train(**values: float) -> Struct:
    """The drive train of :data:`DRIVE_TRAIN` (SI, speeds in r/min; the same for the four joints), any of its
    values replaced by ``values``."""
    return Struct('Par4DriveTrain', **_values(DRIVE_TRAIN, values))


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
def torque_ratio(dr) -> float:
    """η n: arm torque per motor torque through the gear (τ = η n τ_m, :data:`DRIVE_TRAIN`)."""
    return dr.efficiency * dr.gear_ratio


@kernel
def arm_torque_per_volt(dr) -> float:
    """η n k_V [N·m/V] at the arm, below saturation."""
    return torque_ratio(dr) * dr.torque_per_volt


@kernel
def elbow_mass(b) -> float:
    """m_e = f m_f [kg]."""
    return b.elbow_fraction * b.forearm_mass


@kernel
def platform_mass(b) -> float:
    """m_P = m_A + m_B = plate + payload + 4 (1 − f) m_f [kg]."""
    return b.plate_mass + b.payload + 4.0 * (1.0 - b.elbow_fraction) * b.forearm_mass


@kernel
def bar_b_mass(b) -> float:
    """m_B = b m_plate + 2 (1 − f) m_f [kg]: bar B (arms 1–2) with its share of the plate and the forearms' ends."""
    return b.bar_fraction * b.plate_mass + 2.0 * (1.0 - b.elbow_fraction) * b.forearm_mass


@kernel
def plate_inertia_add(m, ct: float, st: float, M) -> None:
    """M ← M + D(θ) (4 × 4, row-major; module doc) at cos θ = ``ct``, sin θ = ``st`` [kg, kg·m, kg·m²]."""
    bd = m.body
    mP = platform_mass(bd)
    mh = bar_b_mass(bd) * m.geometry.h
    M[0] = M[0] + mP
    M[5] = M[5] + mP
    M[10] = M[10] + mP
    M[3] = M[3] - mh * ct
    M[12] = M[12] - mh * ct
    M[7] = M[7] - mh * st
    M[13] = M[13] - mh * st
    M[15] = M[15] + bd.plate_inertia + mh * m.geometry.h


@kernel
def plate_bias(m, ct: float, st: float, thd: float, v) -> None:
    """v ← c_D + G_D = m_B h θ̇² (sin θ, −cos θ, 0, 0) + (0, 0, m_P g, 0) [N, N·m] (module doc)."""
    bd = m.body
    c = bar_b_mass(bd) * m.geometry.h * (thd * thd)
    v[0] = c * st
    v[1] = -c * ct
    v[2] = platform_mass(bd) * bd.g
    v[3] = 0.0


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
    """Slot ``derivative``: ẏ for y = (P, Ṗ), P̈ from (Kᵀ I K + D(θ)) P̈ = Kᵀ (τ − τ_f(q̇) − I κ − G_q) − c_D − G_D
    (module doc) with τ the arm torques ``ps.effort`` [N·m] (α τ plus any external load, from the generic transition),
    τ_f = c_v q̇ + F_c tanh(q̇/v_s) + ``ps.damping`` q̇ (the drive-train friction of
    :func:`parasync_core.sim.actuation.friction`, plus the braking damping), q̇ = K Ṗ. ``p.body``: the rig
    (:func:`model`). A NaN state gives a NaN derivative (nothing raises)."""
    m, ws = p.body, ps.ws
    g = m.geometry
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
    ct, st = cos(P[3]), sin(P[3])
    plate_inertia_add(m, ct, st, M)
    plate_bias(m, ct, st, Pd[3], qd)      # c_D + G_D, in qd (free again)
    for i in range(N_ARMS):
        rhs[i] = rhs[i] - qd[i]
    solve(M, rhs, N_ARMS)
    for i in range(N_ARMS):
        out[i] = Pd[i]
        out[4 + i] = rhs[i]


@kernel
def dynamics_compensation(model, cs, q, ref, out) -> None:
    """Slot ``dynamics_compensation``: SC–DC and APD–DC of 000 (eq. 25–26, 38–39) on the robot of 001.

    000's u_d = J⁻ᵀ(x)(M(x) ẍ_d + C(x, ẋ) ẋ_d + G(x)) in the Par4's task-space model (module doc),
    (Kᵀ I K + D) P̈ + Kᵀ I κ(P, Ṗ) + Kᵀ G_q + c_D + G_D = Kᵀ τ, solved for τ at the desired acceleration:

        τ_d = I (K P̈_d + κ(P, Ṗ_d)) + G_q(q) + Jᵀ (D(θ) P̈_d + c_D(θ, θ̇_d) + G_D)   [N·m],
        out = τ_d / (η n k_V)   [V]

    (the generic :func:`parasync_core.control.compensation.dynamics` multiplies by K_T) at the measured pose
    P = FK(q) (Newton, :func:`.kinematics.forward`, warm-started at the previous tick's pose ``cs.pose``, valid
    while ``cs.counters[1]`` = 1; the first call, and the one after a failure, start from the reference pose
    ``ref.x``), q = IK(P). The Par4's velocity terms are a quadratic form κ(P, Ṗ) without a factored C;
    κ(P, Ṗ_d) — the desired velocity in both slots, where eq. 26 has C(x, ẋ) ẋ_d — keeps the encoders' backward
    differences out of the feedforward. ``model`` is the controller's nominal robot, not the plant's true one.
    Readings no pose reaches (Newton does not converge) give a NaN compensation and drop the warm start.
    """
    g, ws, P = model.geometry, cs.ws, cs.pose
    A, b, K, qk, qd, kappa, M, v = ws[0:16], ws[16:20], ws[20:36], ws[36:40], ws[40:44], ws[44:48], ws[48:64], \
        ws[64:68]
    if cs.counters[1] == 0:
        for j in range(N_ARMS):
            P[j] = ref.x[j]
    ok = forward(q, g, P, A, v, FK_MAX_ITER, FK_TOL)
    cs.counters[1] = 1 if ok else 0
    xd, xdd = ref.xd, ref.xdd
    motion_terms(P, xd, g, qk, A, b, K, qd, kappa)
    ct, st = cos(P[3]), sin(P[3])
    for k in range(16):
        M[k] = 0.0
    plate_inertia_add(model, ct, st, M)
    plate_bias(model, ct, st, xd[3], v)               # v = D(θ) P̈_d + c_D(θ, θ̇_d) + G_D
    for i in range(N_ARMS):
        for j in range(N_ARMS):
            v[i] = v[i] + M[4 * i + j] * xdd[j]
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


def plate_matrix(m, P) -> np.ndarray:
    """D(θ) at the pose P (module doc) [kg, kg·m, kg·m²]."""
    m = m.view if isinstance(m, Struct) else m
    D = np.zeros(16)
    plate_inertia_add(m, math.cos(P[3]), math.sin(P[3]), D)
    return D.reshape(4, 4)


def joint_mass_matrix(m, P) -> np.ndarray:
    """M(q) = I + Jᵀ D(θ) J at the pose P [kg·m²] (eq. 9 in joint space), J = −A⁻¹B (eq. 7)."""
    m = m.view if isinstance(m, Struct) else m
    _, A, b, _, _, _ = _terms(m, P)
    J = -np.linalg.solve(A, np.diag(b))
    return joint_inertia(m) * np.eye(N_ARMS) + J.T @ plate_matrix(m, P) @ J


def command_mass_matrix(m, P) -> np.ndarray:
    """M(q) / (η n k_V) at pose P [V·s²/rad]: eq. 9's inertia in the units of the command (for 001 eq. 25)."""
    m = m.view if isinstance(m, Struct) else m
    return joint_mass_matrix(m, P) / arm_torque_per_volt(m.drive)


def energy(m, P, Pd) -> float:
    """T + V [J] (module doc) at (P, Ṗ)."""
    m = m.view if isinstance(m, Struct) else m
    q, _, _, _, qd, _ = _terms(m, P, Pd)
    Pd = np.asarray(Pd, dtype=float)
    T = 0.5 * joint_inertia(m) * qd @ qd + 0.5 * Pd @ plate_matrix(m, P) @ Pd
    V = -gravity_moment(m) * np.sum(np.sin(q)) + platform_mass(m.body) * m.body.g * P[2]
    return float(T + V)


def lsb(dr) -> float:
    """One encoder count at the arm, 2π / (cpr · n) [rad]."""
    return 2.0 * math.pi / (dr.counts_per_rev * dr.gear_ratio)
