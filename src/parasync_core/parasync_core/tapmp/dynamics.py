"""TAPMP rigid-body dynamics, eq. 5–14 of Zhou et al. (2024), in task space x = (X, Z, B).

    M(x) ẍ + C(x, ẋ) ẋ + G(x) = u,        u = Jᵀ(x) u₁         (eq. 11, 14)

with u = (u_X [N], u_Z [N], u_B [N·m]) and u₁ the three motor forces [N].

Two mass models are kept (`model=` argument):

``'exact'``  M = diag(mp, mp, Iy) + Jᵀ diag(m1, m2, m3) J and C = Jᵀ diag(m1, m2, m3) J̇ — the Lagrangian of
             eq. 5 + 9 without simplification. Used by the plant (the "true" physics).
``'eq13'``   the matrices exactly as printed in eq. 13, which substitute m3 = m1 (the paper's identified masses
             differ by 1 g: 4.776 vs 4.775 kg). Used by default for the controllers' model (the paper's model).

The platform carries all the potential energy (P₁ = mp g Z, eq. 6); the auxiliary blocks move along X only.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import kinematics as kin

MODELS = ('exact', 'eq13')


@dataclass(frozen=True)
class TapmpParams:
    """Inertial and geometric parameters (SI). Defaults: the identified values of Section 5.1."""

    mp: float = 1.835       # platform mass [kg]
    m1: float = 4.776       # left auxiliary block + motor mover [kg]
    m2: float = 1.946       # middle auxiliary block [kg]
    m3: float = 4.775       # right auxiliary block [kg]
    Iy: float = 77.68e-4    # platform inertia about Y, 77.68 kg·cm² [kg·m²]
    L1: float = 0.090       # platform width [m]
    g: float = 9.8          # gravity [m/s²]

    @property
    def block_masses(self) -> np.ndarray:
        return np.array([self.m1, self.m2, self.m3])

    def scaled(self, mass_scale: np.ndarray | float = 1.0, inertia_scale: float = 1.0) -> 'TapmpParams':
        """A copy with (mp, m1, m2, m3) multiplied by ``mass_scale`` (scalar or 4 values) and Iy by ``inertia_scale``."""
        s = np.broadcast_to(np.asarray(mass_scale, dtype=float), (4,))
        return TapmpParams(self.mp * s[0], self.m1 * s[1], self.m2 * s[2], self.m3 * s[3],
                           self.Iy * inertia_scale, self.L1, self.g)


def _check_model(model: str) -> None:
    if model not in MODELS:
        raise ValueError(f"dynamics model must be one of {MODELS}, got {model!r}")


def inertia(x: np.ndarray, p: TapmpParams, model: str = 'exact') -> np.ndarray:
    """Generalized mass matrix M(x) [kg, kg·m, kg·m²], eq. 12–13 (see module doc for ``model``)."""
    _check_model(model)
    if model == 'exact':
        J = kin.jacobian(x, p.L1)
        return np.diag([p.mp, p.mp, p.Iy]) + J.T @ (p.block_masses[:, None] * J)
    c, s = np.cos(x[2]), np.sin(x[2])
    k = 2.0 * kin.SQRT3 * p.m1 * p.L1 / 3.0
    return np.array([
        [p.mp + p.m1 + p.m2 + p.m3, 0.0, k * c],
        [0.0, p.mp + 2.0 * p.m1 / 3.0, k * s],
        [k * c, k * s, p.Iy + 2.0 * p.m1 * (p.L1 ** 2 * c ** 2 / 3.0 + p.L1 ** 2 * s ** 2)],
    ])


def joint_inertia(x: np.ndarray, p: TapmpParams, model: str = 'exact') -> np.ndarray:
    """The mass matrix the motors see, M_q = J⁻ᵀ M(x) J⁻¹ [kg] (eq. 3, 14): ½ q̇ᵀ M_q q̇ = ½ ẋᵀ M ẋ.
    Time-delay estimation's M̄ is compared with it (001 eq. 25)."""
    J_inv = np.linalg.inv(kin.jacobian(x, p.L1))
    return J_inv.T @ inertia(x, p, model) @ J_inv


def coriolis(x: np.ndarray, xd: np.ndarray, p: TapmpParams, model: str = 'exact') -> np.ndarray:
    """Coriolis/centrifugal matrix C(x, ẋ), eq. 13; satisfies Ṁ − 2C skew-symmetric (model 'exact')."""
    _check_model(model)
    if model == 'exact':
        J = kin.jacobian(x, p.L1)
        return J.T @ (p.block_masses[:, None] * kin.jacobian_dot(x, xd, p.L1))
    c, s, Bd = np.cos(x[2]), np.sin(x[2]), xd[2]
    k = 2.0 * kin.SQRT3 * p.m1 * p.L1 * Bd / 3.0
    C = np.zeros((3, 3))
    C[0, 2] = -k * s
    C[1, 2] = k * c
    C[2, 2] = 4.0 * p.m1 * p.L1 ** 2 * Bd * c * s / 3.0
    return C


def gravload(p: TapmpParams) -> np.ndarray:
    """Gravity term G = (0, mp g, 0) [N], eq. 13 (independent of x)."""
    return np.array([0.0, p.mp * p.g, 0.0])


def rne(x: np.ndarray, xd: np.ndarray, xdd: np.ndarray, p: TapmpParams, model: str = 'exact') -> np.ndarray:
    """Inverse dynamics u = M ẍ + C ẋ + G (generalized forces, eq. 11)."""
    return inertia(x, p, model) @ xdd + coriolis(x, xd, p, model) @ xd + gravload(p)


def accel(x: np.ndarray, xd: np.ndarray, u: np.ndarray, p: TapmpParams, model: str = 'exact') -> np.ndarray:
    """Forward dynamics ẍ = M⁻¹ (u − C ẋ − G), solved with ``np.linalg.solve``."""
    rhs = u - coriolis(x, xd, p, model) @ xd - gravload(p)
    return np.linalg.solve(inertia(x, p, model), rhs)


def joint_forces(x: np.ndarray, u: np.ndarray, p: TapmpParams) -> np.ndarray:
    """Motor forces from generalized forces, u₁ = J⁻ᵀ(x) u, eq. 14."""
    return np.linalg.solve(kin.jacobian(x, p.L1).T, u)


def generalized_forces(x: np.ndarray, f: np.ndarray, p: TapmpParams) -> np.ndarray:
    """Generalized forces of motor forces, u = Jᵀ(x) u₁ (principle of virtual work)."""
    return kin.jacobian(x, p.L1).T @ f


def feedforward(x: np.ndarray, xd: np.ndarray, xd_ref: np.ndarray, xdd_ref: np.ndarray, p: TapmpParams,
                model: str = 'eq13') -> np.ndarray:
    """Motor-force compensation command, eq. 26 (and eq. 39 with J⁻ᵀ, see below):

        u_d = J⁻ᵀ(x) (M(x) ẍ_d + C(x, ẋ) ẋ_d + G(x))

    ``x``, ``xd`` are the measured pose and velocity, ``xd_ref``, ``xdd_ref`` the desired velocity and
    acceleration. Eq. 39 (APD–DC) prints J⁻¹ where the virtual-work map of eq. 14 requires J⁻ᵀ: a typo, since
    J(x) is not symmetric; both controllers use J⁻ᵀ here.
    """
    u = inertia(x, p, model) @ xdd_ref + coriolis(x, xd, p, model) @ xd_ref + gravload(p)
    return joint_forces(x, u, p)


def energy(x: np.ndarray, xd: np.ndarray, p: TapmpParams) -> float:
    """Total mechanical energy ½ ẋᵀ M ẋ + mp g Z [J] (eq. 5, 6, 9) with the exact mass matrix."""
    return float(0.5 * xd @ inertia(x, p, 'exact') @ xd + p.mp * p.g * x[1])
