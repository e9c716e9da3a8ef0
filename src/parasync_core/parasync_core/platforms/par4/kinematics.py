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

"""Par4 kinematics, 001 Section 2.1 and Appendix A, derived from the geometry (Table 1, Figure 2), as kernels
(:mod:`parasync_core.kernels`).

Frames and coordinates (SI): base frame OXYZ, Z up (gravity along −Z), the platform below the base (Z < 0).
Pose P = (X, Y, Z, θ) of the controller point P [m, m, m, rad]; joints q = (q1 … q4) [rad], the upper-arm angles
below the horizontal (q > 0: arm pointing down). Arm i sits at B_i = r (cos αᵢ, sin αᵢ, 0), αᵢ = (2i − 1)π/4, and
turns in the vertical plane through O and B_i:

    elbow      A_i = ((r + L1 cos qᵢ) cos αᵢ, (r + L1 cos qᵢ) sin αᵢ, −L1 sin qᵢ)
    ball pair  D_i = (X + aᵢ − sᵢ h sin θ, Y + bᵢ + sᵢ h cos θ, Z)

with (aᵢ, bᵢ) = (d/2 + d1, h1), (−d/2 − d2, h2), (−d/2 − d3, −h3), (d/2 + d4, −h4) and sᵢ = 1, 1, 0, 0: arms 3–4
hold the bar of P, arms 1–2 the bar moved by the parallelogram links (length h, angle θ). These offsets are
the ones Appendix A's F₁ … F₄ encode.

Constraint (eq. 1, 5): |A_i D_i|² = L2². Expanded, it is eq. 2, Eᵢ sin qᵢ + Fᵢ cos qᵢ + Gᵢ = 0, with

    Eᵢ = 2 L1 Z
    Fᵢ = 2 L1 r − 2 L1 (Dᵢₓ cos αᵢ + Dᵢᵧ sin αᵢ)
    Gᵢ = |D_i − B_i|² + L1² − L2²

Appendix A as printed has typos, corrected here: E₃ = 2L₃Z and E₄ = 2L₄Z must be 2L₁Z (there is no L₃, L₄);
F₄'s "2L₁d₄ cos α₃" must be cos α₄; Gᵢ = −Eᵢ sin qᵢ − Fᵢ cos qᵢ is circular (it only restates eq. 2) and G₄
uses F₃ — the G above follows from expanding |A_i D_i|² = L2².

Every kernel works on one pose (1-D buffers of 4; 4 × 4 matrices as row-major buffers of 16) and writes into the
buffers it is given. The geometry ``g`` is read as ``g.L1``, ``g.ca[i]`` …: the :func:`geometry` struct (its
record in numba, its NamedTuple of views in CPython) or its value :class:`Geometry`, the same fields either way.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ...elementary import atan2, cos, sin
from ...kernels import NAN, kernel, quotient, sqrt
from ...sim.linalg import solve
from ...structs import Struct

N_ARMS = 4
#: arms whose ball pair rides on the parallelogram bar (moves with θ)
ON_PARALLELOGRAM = np.array([1.0, 1.0, 0.0, 0.0])
#: Table 1 of 001 [m]
TABLE_1 = {'L1': 0.181, 'L2': 0.498, 'r': 0.1365, 'd': 0.080, 'h': 0.080, 'hi': (0.0207,) * 4, 'di': (0.0207,) * 4}
#: forward kinematics: Newton stops when every step component is below this [m, rad] …
FK_TOL = 1e-14
#: … or gives up (NaN) after this many iterations
FK_MAX_ITER = 100


class Geometry(NamedTuple):
    """The geometry as a value (hashable, comparable): the fields of :func:`geometry`'s struct, the per-arm ones as
    tuples. What the reference is computed with (:func:`parasync_core.sim.reference.reference_arrays` hands the
    setup's geometry to the kernels as it is, and a sweep keys shared references by it); kernels read it exactly
    as the struct (``g.L1``, ``g.ca[i]``)."""

    L1: float
    L2: float
    r: float
    d: float
    h: float
    hi: tuple
    di: tuple
    ca: tuple
    sa: tuple
    a: tuple
    b: tuple
    sh: tuple
    home: tuple

    @classmethod
    def of(cls, s: Struct) -> 'Geometry':
        """The value of the geometry struct ``s`` (the same numbers)."""
        v = s.view
        return cls(*(getattr(v, k) if np.isscalar(getattr(v, k)) else tuple(float(x) for x in getattr(v, k))
                     for k in cls._fields))


def geometry(L1: float = TABLE_1['L1'], L2: float = TABLE_1['L2'], r: float = TABLE_1['r'], d: float = TABLE_1['d'],
             h: float = TABLE_1['h'], hi=TABLE_1['hi'], di=TABLE_1['di']) -> Struct:
    """The geometry struct: Table 1 of 001 [m] (``hi``/``di``: offsets C_i → D_i along P_Y / P_X, one per arm)
    and what the kernels read of it, computed once here:

    ca, sa   cos αᵢ, sin αᵢ, αᵢ = (2i − 1)π/4
    a, b     the ball-pair offsets (aᵢ, bᵢ) of the module doc;  sh: sᵢ h
    home     (0, −h/2, z, 0): the four ball pairs symmetric about the base axis (for the default geometry), z the
             height where q = 0 there — the starting guess of :func:`forward` when nothing better is known
    """
    hi, di = np.asarray(hi, dtype=float), np.asarray(di, dtype=float)
    alpha = (2.0 * np.arange(1, N_ARMS + 1) - 1.0) * np.pi / 4.0
    half = d / 2.0
    a = np.array([half + di[0], -half - di[1], -half - di[2], half + di[3]])
    b = np.array([hi[0], hi[1], -hi[2], -hi[3]])
    rho = np.hypot(a[2], b[2] - h / 2.0)
    with np.errstate(invalid='ignore'):      # NaN for a geometry with no such pose: check_path refuses it
        z = -np.sqrt(L2 * L2 - (r + L1 - rho) ** 2)
    return Struct('Par4Geometry', L1=float(L1), L2=float(L2), r=float(r), d=float(d), h=float(h), hi=hi, di=di,
                  ca=np.cos(alpha), sa=np.sin(alpha), a=a, b=b, sh=ON_PARALLELOGRAM * h,
                  home=np.array([0.0, -h / 2.0, float(z), 0.0]))


# --- one arm ------------------------------------------------------------------------------------------------

@kernel
def ball_pair(P, ct: float, st: float, g, i: int) -> tuple[float, float, float]:
    """D_i(P) [m] at cos θ = ``ct``, sin θ = ``st``."""
    return P[0] + g.a[i] - g.sh[i] * st, P[1] + g.b[i] + g.sh[i] * ct, P[2]


@kernel
def elbow(cq: float, sq: float, g, i: int) -> tuple[float, float, float]:
    """A_i(qᵢ) [m] at cos qᵢ = ``cq``, sin qᵢ = ``sq``."""
    rho = g.r + g.L1 * cq
    return rho * g.ca[i], rho * g.sa[i], -g.L1 * sq


@kernel
def efg(x: float, y: float, z: float, g, i: int) -> tuple[float, float, float]:
    """Eᵢ, Fᵢ, Gᵢ of eq. 2 (corrected Appendix A, see module doc) [m²] of ball pair D_i = (x, y, z)."""
    ca, sa = g.ca[i], g.sa[i]
    E = 2.0 * g.L1 * z
    F = 2.0 * g.L1 * (g.r - x * ca - y * sa)
    dx = x - g.r * ca
    dy = y - g.r * sa
    G = dx * dx + dy * dy + z * z + g.L1 * g.L1 - g.L2 * g.L2
    return E, F, G


@kernel
def arm_angle(x: float, y: float, z: float, g, i: int) -> float:
    """qᵢ = IK of ball pair D_i = (x, y, z) [rad], eq. 3 in a form without its 0/0 (see :func:`inverse`)."""
    E, F, G = efg(x, y, z, g, i)
    return 2.0 * atan2(G + F, sqrt(E * E + F * F - G * G) - E)


@kernel
def constraint_row(x: float, y: float, z: float, ct: float, st: float, cq: float, sq: float, g, i: int, A
                   ) -> tuple[float, float, float, float]:
    """Row i of A (written to ``A[4i : 4i + 4]``) and bᵢ of eq. 6, A Ṗ + B q̇ = 0, and w_i = D_i − A_i.

    From d/dt ½|A_i D_i|² = w_iᵀ (S_i Ṗ − ∂A_i/∂qᵢ q̇ᵢ) = 0 (eq. 5 differentiated; the paper's A, B may carry a
    common factor 2, which cancels in eq. 7): row i of A is w_iᵀ S_i (S_i = ∂D_i/∂P: identity on X, Y, Z and
    sᵢ h (−cos θ, −sin θ, 0) on θ), B = diag(b) with bᵢ = −w_iᵀ ∂A_i/∂qᵢ,
    ∂A_i/∂qᵢ = L1 (−sin qᵢ cos αᵢ, −sin qᵢ sin αᵢ, −cos qᵢ). Returns (w_x, w_y, w_z, bᵢ).
    """
    ex, ey, ez = elbow(cq, sq, g, i)
    w0, w1, w2 = x - ex, y - ey, z - ez
    A[4 * i] = w0
    A[4 * i + 1] = w1
    A[4 * i + 2] = w2
    A[4 * i + 3] = -g.sh[i] * (w0 * ct + w1 * st)
    return w0, w1, w2, g.L1 * (sq * (w0 * g.ca[i] + w1 * g.sa[i]) + cq * w2)


# --- one pose -----------------------------------------------------------------------------------------------

@kernel
def inverse(P, g, q) -> None:
    """q ← IK(P) [rad], eq. 3 in a form without its 0/0.

    Eq. 3, qᵢ = 2 atan((−Eᵢ − √(Eᵢ² + Fᵢ² − Gᵢ²)) / (Gᵢ − Fᵢ)), is 0/0 when Gᵢ = Fᵢ. Multiplying numerator and
    denominator by (√· − Eᵢ) gives the same root as qᵢ = 2 atan2(Gᵢ + Fᵢ, √(Eᵢ² + Fᵢ² − Gᵢ²) − Eᵢ), whose
    denominator is > 0 below the base (Eᵢ = 2 L1 Z < 0). Outside the workspace (Eᵢ² + Fᵢ² < Gᵢ²) it is NaN.
    """
    ct, st = cos(P[3]), sin(P[3])
    for i in range(N_ARMS):
        x, y, z = ball_pair(P, ct, st, g, i)
        q[i] = arm_angle(x, y, z, g, i)


@kernel
def constraints(P, q, g, A, b) -> None:
    """A (16, row-major) and the diagonal ``b`` of B of eq. 6, A Ṗ + B q̇ = 0, at pose P and joints q
    (:func:`constraint_row`)."""
    ct, st = cos(P[3]), sin(P[3])
    for i in range(N_ARMS):
        x, y, z = ball_pair(P, ct, st, g, i)
        w0, w1, w2, bi = constraint_row(x, y, z, ct, st, cos(q[i]), sin(q[i]), g, i, A)
        b[i] = bi


@kernel
def motion_terms(P, Pd, g, q, A, b, K, qd, kappa) -> None:
    """q, K, q̇, κ of a task-space motion, with q̈ = K P̈ + κ (and A, b of eq. 6 on the way).

    q = IK(P), K = J⁻¹ = −B⁻¹A (B is diagonal, so K needs no matrix inversion; row-major), q̇ = K Ṗ and, from
    d²/dt² ½|w_i|² = 0 with w_i = D_i − A_i: w_i·(S_i P̈ + Ṡ_i Ṗ − A_i' q̈ᵢ − A_i'' q̇ᵢ²) + |ẇ_i|² = 0, so
    q̈ᵢ = (a_i P̈ + cᵢ) / (−bᵢ), i.e. κᵢ = −cᵢ / bᵢ with cᵢ = w_i·(Ṡ_i Ṗ − A_i'' q̇ᵢ²) + |ẇ_i|²,
    Ṡ_i Ṗ = sᵢ h θ̇² (sin θ, −cos θ, 0), ẇ_i = S_i Ṗ − A_i' q̇ᵢ, A_i'' = L1 (−cos qᵢ cos αᵢ, −cos qᵢ sin αᵢ, sin qᵢ).
    Arm i's row needs only arm i, so the four are done one after the other. A zero bᵢ (a singular pose) gives
    ±inf or NaN, never an exception.
    """
    ct, st = cos(P[3]), sin(P[3])
    thd = Pd[3]
    for i in range(N_ARMS):
        x, y, z = ball_pair(P, ct, st, g, i)
        qi = arm_angle(x, y, z, g, i)
        q[i] = qi
        cq, sq = cos(qi), sin(qi)
        w0, w1, w2, bi = constraint_row(x, y, z, ct, st, cq, sq, g, i, A)
        b[i] = bi
        s = 0.0
        for j in range(N_ARMS):
            k = quotient(-A[4 * i + j], bi)
            K[4 * i + j] = k
            s = s + k * Pd[j]
        qd[i] = s
        sh, ca, sa = g.sh[i], g.ca[i], g.sa[i]
        L1qd = g.L1 * s
        wd0 = Pd[0] - sh * ct * thd + L1qd * sq * ca
        wd1 = Pd[1] - sh * st * thd + L1qd * sq * sa
        wd2 = Pd[2] + L1qd * cq
        shw = sh * (thd * thd)
        L1qd2 = L1qd * s
        c = (w0 * (shw * st + L1qd2 * cq * ca) + w1 * (-shw * ct + L1qd2 * cq * sa) - w2 * L1qd2 * sq
             + wd0 * wd0 + wd1 * wd1 + wd2 * wd2)
        kappa[i] = quotient(-c, bi)


@kernel
def jacobian_transpose_times(A, b, v, M) -> None:
    """v ← Jᵀ v with J = −A⁻¹ B (eq. 7: Ṗ = J q̇, eq. 4), i.e. Jᵀ v = −B A⁻ᵀ v: A⁻ᵀ by :func:`solve` on a copy
    of Aᵀ in ``M`` (16 floats of scratch); ``A``, ``b`` as :func:`constraints` leaves them."""
    for i in range(N_ARMS):
        for j in range(N_ARMS):
            M[4 * i + j] = A[4 * j + i]
    solve(M, v, N_ARMS)
    for i in range(N_ARMS):
        v[i] = -(b[i] * v[i])


@kernel
def residuals(P, q, g, A, f) -> None:
    """A of eq. 6 (:func:`constraint_row`) and the constraints fᵢ(P) = |D_i(P) − A_i(qᵢ)|² − L2² [m²] at joints
    q (eq. 1); ∂f/∂P = 2A."""
    ct, st = cos(P[3]), sin(P[3])
    for i in range(N_ARMS):
        x, y, z = ball_pair(P, ct, st, g, i)
        w0, w1, w2, bi = constraint_row(x, y, z, ct, st, cos(q[i]), sin(q[i]), g, i, A)
        f[i] = w0 * w0 + w1 * w1 + w2 * w2 - g.L2 * g.L2


@kernel
def newton_update(P, d, rho: float, tol: float) -> bool:
    """P ← P − ρ d (the Newton step of :func:`forward` and :func:`forward_eq8`); True when every component of
    the step is below ``tol`` [m, rad] (False for a NaN step)."""
    small = True
    for j in range(N_ARMS):
        step = rho * -d[j]
        P[j] = P[j] + step
        if not abs(step) < tol:
            small = False
    return small


@kernel
def forward(q, g, P, A, f, max_iter: int, tol: float) -> bool:
    """P ← FK(q) by Newton on the constraints fᵢ(P) = |D_i(P) − A_i(qᵢ)|² − L2² (∂f/∂P = 2A), iterating from the
    pose ``P`` holds (the warm start: the previous tick's pose, or the geometry's ``home``); ``A`` (16) and
    ``f`` (4) are scratch. Stops when every component of the step is below ``tol`` [m, rad] and returns True.

    Without convergence in ``max_iter`` steps (joints no pose reaches, a guess too far, NaN readings) P is set
    to NaN and False is returned: a kernel raises nothing (the old vectorized code raised ``ValueError``), and a
    NaN pose propagates as NaN into whatever is computed from it.
    """
    for _ in range(max_iter):
        residuals(P, q, g, A, f)
        for k in range(16):
            A[k] = 2.0 * A[k]
        solve(A, f, N_ARMS)
        if newton_update(P, f, 1.0, tol):
            return True
    for j in range(N_ARMS):
        P[j] = NAN
    return False


@kernel
def forward_eq8(q, g, P, rho: float, A, b, qn, max_iter: int, tol: float) -> bool:
    """P ← FK(q) by eq. 8's iteration χₙ₊₁ = χₙ + ρ J(χₙ) (q − qₙ), qₙ = IK(χₙ), J = −A⁻¹B: with ρ = 1 it is
    Newton on IK(χ) = q. Starts from ``P``; ``A`` (16), ``b``, ``qn`` (4) are scratch; convergence and failure
    (NaN, False) as :func:`forward`."""
    for _ in range(max_iter):
        inverse(P, g, qn)
        constraints(P, qn, g, A, b)
        for i in range(N_ARMS):
            qn[i] = b[i] * (q[i] - qn[i])          # B (q − qₙ); J (q − qₙ) = −A⁻¹ B (q − qₙ)
        solve(A, qn, N_ARMS)
        if newton_update(P, qn, rho, tol):
            return True
    for j in range(N_ARMS):
        P[j] = NAN
    return False


# --- the slots ----------------------------------------------------------------------------------------------

@kernel
def joint_positions(x, body, q) -> None:
    """Slot ``joint_positions``: q ← IK(x) with the rig's true geometry (``body.geometry``)."""
    inverse(x, body.geometry, q)


@kernel
def joint_motion(x, xd, xdd, geometry, q, qd, qdd, ws) -> None:
    """Slot ``joint_motion``: q = IK(x), q̇ = K ẋ, q̈ = K ẍ + κ (:func:`motion_terms`); ``ws``: A [0:16],
    b [16:20], K [20:36], κ [44:48] (the layout of :mod:`.dynamics`)."""
    A, b, K, kappa = ws[0:16], ws[16:20], ws[20:36], ws[44:48]
    motion_terms(x, xd, geometry, q, A, b, K, qd, kappa)
    for i in range(N_ARMS):
        s = 0.0
        for j in range(N_ARMS):
            s = s + K[4 * i + j] * xdd[j]
        qdd[i] = s + kappa[i]
