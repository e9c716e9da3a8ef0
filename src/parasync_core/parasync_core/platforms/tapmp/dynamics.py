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

"""TAPMP rigid-body dynamics, eq. 5–14 of Zhou et al. (2024), in task space x = (X, Z, B), as kernels.

    M(x) ẍ + C(x, ẋ) ẋ + G(x) = u,        u = Jᵀ(x) u₁         (eq. 11, 14)

with u = (u_X [N], u_Z [N], u_B [N·m]) and u₁ the three motor forces [N].

Two mass models are kept (``Body.exact``):

exact  M = diag(mp, mp, Iy) + Jᵀ diag(m1, m2, m3) J and C = Jᵀ diag(m1, m2, m3) J̇ — the Lagrangian of eq. 5 + 9
       without simplification. Used by the plant (the "true" physics).
eq13   the matrices exactly as printed in eq. 13, which substitute m3 = m1 (the paper's identified masses differ
       by 1 g: 4.776 vs 4.775 kg). Used by default for the controllers' model (the paper's model).

The platform carries all the potential energy (P₁ = mp g Z, eq. 6); the auxiliary blocks move along X only.
Only C's third column is non-zero in both forms (the blocks' velocities depend on x through B only).
"""
from __future__ import annotations

from ...elementary import cos, sin
from ...kernels import kernel
from ...structs import Struct
from ...sim.actuation import friction
from ...sim.linalg import solve_sym3
from .kinematics import SQRT3, forward, jacobian, jacobian_dot, jacobian_inverse

MODELS = ('exact', 'eq13')
WORKSPACE = 30          # floats of scratch: M(x) [0:9], a right-hand side [9:12], J(x) [12:21], J⁻¹(x) [21:30]


def body(mp: float, m1: float, m2: float, m3: float, Iy: float, L1: float, g: float, exact: bool) -> Struct:
    """Inertial and geometric parameters (SI): platform mass mp, auxiliary blocks m1 (left, with the motor mover),
    m2 (middle), m3 (right) [kg], platform inertia Iy about Y [kg·m²], platform width L1 [m], gravity g [m/s²];
    ``exact``: which mass model (module doc)."""
    return Struct('TapmpBody', mp=float(mp), m1=float(m1), m2=float(m2), m3=float(m3), Iy=float(Iy), L1=float(L1),
                  g=float(g), exact=bool(exact))


@kernel
def mass_coriolis(c: float, s: float, Bd: float, b, J, M) -> tuple[float, float, float]:
    """M ← M(x) (row-major, eq. 12–13) at cos B = ``c``, sin B = ``s``, J = J(x) (read by the exact form);
    returns the third column of C(x, ẋ) (Ḃ = ``Bd``) [kg, kg·m, kg·m² and their rates]."""
    if b.exact:                       # M = diag(mp, mp, Iy) + Σ_k m_k r_kᵀ r_k over the rows r_k of J
        m1, m2, m3 = b.m1, b.m2, b.m3
        a0, a1, a2, r0, r1, r2, c0, c1, c2 = J[0], J[1], J[2], J[3], J[4], J[5], J[6], J[7], J[8]
        M[0] = m1 * a0 * a0 + m2 * r0 * r0 + m3 * c0 * c0 + b.mp
        M[1] = m1 * a0 * a1 + m2 * r0 * r1 + m3 * c0 * c1
        M[2] = m1 * a0 * a2 + m2 * r0 * r2 + m3 * c0 * c2
        M[4] = m1 * a1 * a1 + m2 * r1 * r1 + m3 * c1 * c1 + b.mp
        M[5] = m1 * a1 * a2 + m2 * r1 * r2 + m3 * c1 * c2
        M[8] = m1 * a2 * a2 + m2 * r2 * r2 + m3 * c2 * c2 + b.Iy
        M[3], M[6], M[7] = M[1], M[2], M[5]
        d0, d2 = jacobian_dot(c, s, Bd, b.L1)     # C = Jᵀ diag(m) J̇: J̇ has only the entries (0, 2), (2, 2)
        return m1 * a0 * d0 + m3 * c0 * d2, m1 * a1 * d0 + m3 * c1 * d2, m1 * a2 * d0 + m3 * c2 * d2
    k = 2.0 * SQRT3 * b.m1 * b.L1 / 3.0
    L1sq = b.L1 * b.L1
    M[0] = b.mp + b.m1 + b.m2 + b.m3
    M[1] = 0.0
    M[2] = k * c
    M[3] = 0.0
    M[4] = b.mp + 2.0 * b.m1 / 3.0
    M[5] = k * s
    M[6] = k * c
    M[7] = k * s
    M[8] = b.Iy + 2.0 * b.m1 * (L1sq * (c * c) / 3.0 + L1sq * (s * s))
    kd = k * Bd
    return -kd * s, kd * c, 4.0 * b.m1 * L1sq * Bd * c * s / 3.0


@kernel
def derivative(ps, p, y, out) -> None:
    """Slot ``derivative``: ẍ = M⁻¹ (Jᵀ f − C ẋ − G), f = effort − friction(q̇) − damping q̇, q̇ = J ẋ (eq. 3, 11,
    14); G = (0, mp g, 0) (eq. 13)."""
    b, ws, effort, damping = p.body, ps.ws, ps.effort, ps.damping
    c, s = cos(y[2]), sin(y[2])
    J, M, rhs = ws[12:21], ws[0:9], ws[9:12]
    jacobian(c, s, b.L1, J)
    qd0 = J[0] * y[3] + J[1] * y[4] + J[2] * y[5]
    qd1 = J[3] * y[3] + J[4] * y[4] + J[5] * y[5]
    qd2 = J[6] * y[3] + J[7] * y[4] + J[8] * y[5]
    f0 = effort[0] - friction(qd0, 0, p) - damping[0] * qd0
    f1 = effort[1] - friction(qd1, 1, p) - damping[1] * qd1
    f2 = effort[2] - friction(qd2, 2, p) - damping[2] * qd2
    C0, C1, C2 = mass_coriolis(c, s, y[5], b, J, M)
    rhs[0] = J[0] * f0 + J[3] * f1 + J[6] * f2 - C0 * y[5]
    rhs[1] = J[1] * f0 + J[4] * f1 + J[7] * f2 - C1 * y[5] - b.mp * b.g
    rhs[2] = J[2] * f0 + J[5] * f1 + J[8] * f2 - C2 * y[5]
    solve_sym3(M, rhs)
    out[0], out[1], out[2] = y[3], y[4], y[5]
    out[3], out[4], out[5] = rhs[0], rhs[1], rhs[2]


@kernel
def dynamics_compensation(model, cs, q, ref, out) -> None:
    """Slot ``dynamics_compensation``, 000 eq. 26 (and eq. 39 with J⁻ᵀ, see below):

        u_d = J⁻ᵀ(x) (M(x) ẍ_d + C(x, ẋ) ẋ_d + G(x))     [N]

    at the pose of the encoders x = FK(q) (eq. 1) with ẋ = J⁻¹(x) q̇ (eq. 3), ẋ_d, ẍ_d from the task-space
    reference, ``model`` the controller's identified parameters. Eq. 39 (APD–DC) prints J⁻¹ where the virtual-work
    map of eq. 14 requires J⁻ᵀ: a typo, since J(x) is not symmetric; both laws use J⁻ᵀ here.
    """
    b, qd, xd_ref, xdd_ref = model, cs.qd, ref.xd, ref.xdd
    J, M, K = cs.ws[12:21], cs.ws[0:9], cs.ws[21:30]
    X, Z, B = forward(q[0], q[1], q[2], b.L1)
    c, s = cos(B), sin(B)
    jacobian(c, s, b.L1, J)
    jacobian_inverse(c, s, b.L1, K)
    Bd = K[6] * qd[0] + K[7] * qd[1] + K[8] * qd[2]        # ẋ = J⁻¹ q̇: its B rate is all C(x, ẋ) needs
    C0, C1, C2 = mass_coriolis(c, s, Bd, b, J, M)
    u0 = M[0] * xdd_ref[0] + M[1] * xdd_ref[1] + M[2] * xdd_ref[2] + C0 * xd_ref[2]
    u1 = M[3] * xdd_ref[0] + M[4] * xdd_ref[1] + M[5] * xdd_ref[2] + C1 * xd_ref[2] + b.mp * b.g
    u2 = M[6] * xdd_ref[0] + M[7] * xdd_ref[1] + M[8] * xdd_ref[2] + C2 * xd_ref[2]
    for i in range(3):                                     # u_d = J⁻ᵀ u
        out[i] = K[i] * u0 + K[3 + i] * u1 + K[6 + i] * u2
