"""Par4 kinematics, 001 Section 2.1 and Appendix A, derived from the geometry (Table 1, Figure 2).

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

All functions broadcast over leading axes (P of shape (..., 4) gives q of shape (..., 4)).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

N_ARMS = 4
#: arms whose ball pair rides on the parallelogram bar (moves with θ)
ON_PARALLELOGRAM = np.array([1.0, 1.0, 0.0, 0.0])


@dataclass(frozen=True)
class Par4Geometry:
    """Table 1 of 001 [m]. ``hi``/``di``: offsets C_i → D_i along P_Y / P_X, one per arm."""

    L1: float = 0.181
    L2: float = 0.498
    r: float = 0.1365
    d: float = 0.080
    h: float = 0.080
    hi: tuple[float, ...] = (0.0207,) * 4
    di: tuple[float, ...] = (0.0207,) * 4

    @cached_property
    def alpha(self) -> np.ndarray:
        """αᵢ = (2i − 1)π/4 [rad]."""
        return (2.0 * np.arange(1, N_ARMS + 1) - 1.0) * np.pi / 4.0

    @cached_property
    def consts(self) -> tuple[np.ndarray, ...]:
        """(cos αᵢ, sin αᵢ, aᵢ, bᵢ, sᵢ h): the per-arm constants of the module doc."""
        di, hi, half = np.asarray(self.di), np.asarray(self.hi), self.d / 2.0
        a = np.array([half + di[0], -half - di[1], -half - di[2], half + di[3]])
        b = np.array([hi[0], hi[1], -hi[2], -hi[3]])
        return np.cos(self.alpha), np.sin(self.alpha), a, b, ON_PARALLELOGRAM * self.h

    def home(self, z: float | None = None) -> np.ndarray:
        """(0, −h/2, z, 0): the four ball pairs symmetric about the base axis (for the default geometry); z
        defaults to the height where q = 0 there (the FK starting guess)."""
        if z is None:
            _, _, a, b, _ = self.consts
            rho = np.hypot(a[2], b[2] - self.h / 2.0)
            z = -np.sqrt(self.L2 ** 2 - (self.r + self.L1 - rho) ** 2)
        return np.array([0.0, -self.h / 2.0, z, 0.0])


def _ball(P: np.ndarray, g: Par4Geometry) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Components (x, y, z) of D_i(P), each (..., 4)."""
    _, _, a, b, sh = g.consts
    th = P[..., 3:4]
    x = P[..., 0:1] + a - sh * np.sin(th)
    return x, P[..., 1:2] + b + sh * np.cos(th), P[..., 2:3] + np.zeros(N_ARMS)


def _elbow(q: np.ndarray, g: Par4Geometry) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Components of A_i(qᵢ), each (..., 4)."""
    ca, sa, _, _, _ = g.consts
    rho = g.r + g.L1 * np.cos(q)
    return rho * ca, rho * sa, -g.L1 * np.sin(q)


def ball_pairs(P: np.ndarray, g: Par4Geometry) -> np.ndarray:
    """D_i(P) of every arm [m], shape (..., 4, 3)."""
    return np.stack(_ball(np.asarray(P, dtype=float), g), axis=-1)


def elbows(q: np.ndarray, g: Par4Geometry) -> np.ndarray:
    """A_i(qᵢ) [m], shape (..., 4, 3)."""
    return np.stack(_elbow(np.asarray(q, dtype=float), g), axis=-1)


def efg(P: np.ndarray, g: Par4Geometry, ball: tuple[np.ndarray, ...] | None = None
        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eᵢ, Fᵢ, Gᵢ of eq. 2 (corrected Appendix A, see module doc) [m²], each of shape (..., 4); ``ball``: the
    components of D_i(P) if already computed."""
    ca, sa, _, _, _ = g.consts
    x, y, z = _ball(np.asarray(P, dtype=float), g) if ball is None else ball
    E = 2.0 * g.L1 * z
    F = 2.0 * g.L1 * (g.r - x * ca - y * sa)
    G = (x - g.r * ca) ** 2 + (y - g.r * sa) ** 2 + z * z + g.L1 ** 2 - g.L2 ** 2
    return E, F, G


def inverse(P: np.ndarray, g: Par4Geometry, ball: tuple[np.ndarray, ...] | None = None) -> np.ndarray:
    """Inverse kinematics q = IK(P) [rad], eq. 3 in a form without its 0/0.

    Eq. 3, qᵢ = 2 atan((−Eᵢ − √(Eᵢ² + Fᵢ² − Gᵢ²)) / (Gᵢ − Fᵢ)), is 0/0 when Gᵢ = Fᵢ. Multiplying numerator and
    denominator by (√· − Eᵢ) gives the same root as qᵢ = 2 atan2(Gᵢ + Fᵢ, √(Eᵢ² + Fᵢ² − Gᵢ²) − Eᵢ), whose
    denominator is > 0 below the base (Eᵢ = 2 L1 Z < 0). Outside the workspace (Eᵢ² + Fᵢ² < Gᵢ²) it is NaN.
    """
    E, F, G = efg(P, g, ball)
    with np.errstate(invalid='ignore'):
        root = np.sqrt(E * E + F * F - G * G)
    return 2.0 * np.arctan2(G + F, root - E)


def constraint_residual(P: np.ndarray, q: np.ndarray, g: Par4Geometry) -> np.ndarray:
    """|A_i D_i| − L2 [m] (eq. 1), shape (..., 4)."""
    return np.linalg.norm(ball_pairs(P, g) - elbows(q, g), axis=-1) - g.L2


def _rows(P: np.ndarray, q: np.ndarray, g: Par4Geometry, ball: tuple[np.ndarray, ...] | None = None
          ) -> tuple[tuple[np.ndarray, ...], np.ndarray, np.ndarray]:
    """(w, A, b): w_i = D_i − A_i (components), A with rows w_iᵀ S_i (S_i = ∂D_i/∂P: identity on X, Y, Z and
    sᵢ h (−cos θ, −sin θ, 0) on θ) and the diagonal b_i = −w_iᵀ ∂A_i/∂qᵢ of B,
    ∂A_i/∂qᵢ = L1 (−sin qᵢ cos αᵢ, −sin qᵢ sin αᵢ, −cos qᵢ)."""
    ca, sa, _, _, sh = g.consts
    dx, dy, dz = _ball(P, g) if ball is None else ball
    ex, ey, ez = _elbow(q, g)
    w = (dx - ex, dy - ey, dz - ez)
    th = P[..., 3:4]
    A = np.empty(w[0].shape + (4,))
    A[..., 0], A[..., 1], A[..., 2] = w
    A[..., 3] = -sh * (w[0] * np.cos(th) + w[1] * np.sin(th))
    sq = np.sin(q)
    b = g.L1 * (sq * (w[0] * ca + w[1] * sa) + np.cos(q) * w[2])
    return w, A, b


def constraint_jacobians(P: np.ndarray, q: np.ndarray | None, g: Par4Geometry) -> tuple[np.ndarray, np.ndarray]:
    """A (..., 4, 4) and the diagonal of B (..., 4) of eq. 6, A Ṗ + B q̇ = 0.

    From d/dt ½|A_i D_i|² = w_iᵀ (S_i Ṗ − ∂A_i/∂qᵢ q̇ᵢ) = 0 (eq. 5 differentiated; the paper's A, B may carry a
    common factor 2, which cancels in eq. 7). ``q`` defaults to IK(P).
    """
    P = np.asarray(P, dtype=float)
    _, A, b = _rows(P, inverse(P, g) if q is None else q, g)
    return A, b


def jacobian(P: np.ndarray, g: Par4Geometry) -> np.ndarray:
    """J = −A⁻¹ B (eq. 7): Ṗ = J q̇ (eq. 4), shape (..., 4, 4)."""
    A, b = constraint_jacobians(P, None, g)
    return -np.linalg.solve(A, b[..., None] * np.eye(N_ARMS))


def inverse_jacobian(P: np.ndarray, g: Par4Geometry) -> np.ndarray:
    """K = J⁻¹ = −B⁻¹ A: q̇ = K Ṗ (B is diagonal, so K needs no matrix inversion), shape (..., 4, 4)."""
    A, b = constraint_jacobians(P, None, g)
    return -A / b[..., None]


def motion_terms(P: np.ndarray, Pd: np.ndarray, g: Par4Geometry
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(q, K, q̇, κ) of a task-space motion, with q̈ = K P̈ + κ.

    q = IK(P), K = −B⁻¹A, q̇ = K Ṗ and, from d²/dt² ½|w_i|² = 0 with w_i = D_i − A_i:
    w_i·(S_i P̈ + Ṡ_i Ṗ − A_i' q̈ᵢ − A_i'' q̇ᵢ²) + |ẇ_i|² = 0, so q̈ᵢ = (a_i P̈ + cᵢ) / (−bᵢ), i.e. κᵢ = −cᵢ / bᵢ
    with cᵢ = w_i·(Ṡ_i Ṗ − A_i'' q̇ᵢ²) + |ẇ_i|², Ṡ_i Ṗ = sᵢ h θ̇² (sin θ, −cos θ, 0), ẇ_i = S_i Ṗ − A_i' q̇ᵢ,
    A_i'' = L1 (−cos qᵢ cos αᵢ, −cos qᵢ sin αᵢ, sin qᵢ).
    """
    P, Pd = np.asarray(P, dtype=float), np.asarray(Pd, dtype=float)
    ca, sa, _, _, sh = g.consts
    ball = _ball(P, g)
    q = inverse(P, g, ball)
    w, A, b = _rows(P, q, g, ball)
    K = -A / b[..., None]
    qd = np.einsum('...ij,...j->...i', K, Pd)
    cq, sq, ct, st = np.cos(q), np.sin(q), np.cos(P[..., 3:4]), np.sin(P[..., 3:4])
    thd = Pd[..., 3:4]
    L1qd = g.L1 * qd
    wd = (Pd[..., 0:1] - sh * ct * thd + L1qd * sq * ca, Pd[..., 1:2] - sh * st * thd + L1qd * sq * sa,
          Pd[..., 2:3] + L1qd * cq)
    shw = sh * thd ** 2
    L1qd2 = L1qd * qd
    c = (w[0] * (shw * st + L1qd2 * cq * ca) + w[1] * (-shw * ct + L1qd2 * cq * sa) - w[2] * L1qd2 * sq
         + wd[0] ** 2 + wd[1] ** 2 + wd[2] ** 2)
    return q, K, qd, -c / b


def joint_motion(P: np.ndarray, Pd: np.ndarray, Pdd: np.ndarray, g: Par4Geometry
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Joint reference q, q̇, q̈ = K P̈ + κ of a task-space one, analytically (:func:`motion_terms`)."""
    q, K, qd, kappa = motion_terms(P, Pd, g)
    return q, qd, np.einsum('...ij,...j->...i', K, np.asarray(Pdd, dtype=float)) + kappa


def forward(q: np.ndarray, g: Par4Geometry, P0: np.ndarray | None = None, method: str = 'newton',
            rho: float = 1.0, tol: float = 1e-14, max_iter: int = 100) -> np.ndarray:
    """Forward kinematics P = FK(q) for one joint vector, iterating from ``P0`` (default: ``g.home()``).

    ``method='newton'``: Newton on the constraints fᵢ(P) = |D_i(P) − A_i(qᵢ)|² − L2², ∂f/∂P = 2A.
    ``method='jacobian'``: eq. 8, χₙ₊₁ = χₙ + ρ J(χₙ) (q_d − qₙ) with qₙ = IK(χₙ) and q_d the given joints;
    with ρ = 1 it is Newton on IK(χ) = q_d. Stops when the step is below ``tol`` [m, rad]; raises
    ``ValueError`` without convergence in ``max_iter`` steps.
    """
    P = g.home() if P0 is None else np.array(P0, dtype=float)
    q = np.asarray(q, dtype=float)
    for _ in range(max_iter):
        if method == 'newton':
            w, A, _ = _rows(P, q, g)
            step = -np.linalg.solve(2.0 * A, w[0] ** 2 + w[1] ** 2 + w[2] ** 2 - g.L2 ** 2)
        elif method == 'jacobian':
            step = rho * jacobian(P, g) @ (q - inverse(P, g))
        else:
            raise ValueError(f"method must be 'newton' or 'jacobian', got {method!r}")
        P = P + step
        if np.max(np.abs(step)) < tol:
            return P
    raise ValueError(f'forward kinematics did not converge in {max_iter} iterations (q = {q})')
