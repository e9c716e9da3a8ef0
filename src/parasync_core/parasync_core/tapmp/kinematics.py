"""TAPMP kinematics, eq. 1–4 of Zhou et al. (2024).

Task coordinates x = (X, Z, B): platform displacement along X and Z [m] and rotation about Y [rad].
Joint coordinates q = (q1, q2, q3): displacements of the three common-stator linear motors [m].
All functions broadcast over leading axes: ``x`` of shape (..., 3) gives ``q`` of shape (..., 3).
"""
from __future__ import annotations

import numpy as np

SQRT3 = np.sqrt(3.0)
S3 = SQRT3 / 3.0  # the √3/3 that appears throughout eq. 2 and 4
_S3 = float(S3)


def inverse(x: np.ndarray, L1: float) -> np.ndarray:
    """Inverse kinematics q = IK(x), eq. 2.

    q1 = X + (√3/3) Z + L1 (1 − cos B + (√3/3) sin B)
    q2 = X
    q3 = X − (√3/3) Z − L1 (1 − cos B − (√3/3) sin B)
    """
    x = np.asarray(x, dtype=float)
    X, Z, B = x[..., 0], x[..., 1], x[..., 2]
    c, s = np.cos(B), np.sin(B)
    q1 = X + S3 * Z + L1 * (1.0 - c + S3 * s)
    q3 = X - S3 * Z - L1 * (1.0 - c - S3 * s)
    return np.stack([q1, X, q3], axis=-1)


def inverse_pose(x: np.ndarray, L1: float) -> np.ndarray:
    """:func:`inverse` of a single pose x = (X, Z, B), shape (3,) → (3,): the same operations in the same
    order on Python floats (NumPy's cos and sin), so bit for bit the same q without the overhead of
    broadcasting 0-d arrays (the plant's encoder reading, every servo tick)."""
    X, Z, B = np.asarray(x, dtype=float).tolist()
    c, s = float(np.cos(B)), float(np.sin(B))
    q1 = X + _S3 * Z + L1 * (1.0 - c + _S3 * s)
    q3 = X - _S3 * Z - L1 * (1.0 - c - _S3 * s)
    return np.array((q1, X, q3))


def forward(q: np.ndarray, L1: float) -> np.ndarray:
    """Forward kinematics x = FK(q), eq. 1 (closed form, exact inverse of eq. 2 for |B| < π/2).

    X = q2,  B = −arcsin(√3 (2 q2 − q1 − q3) / (2 L1)),  Z = (√3/2)(q1 − q3 − 2 L1 + 2 L1 cos B)
    """
    q = np.asarray(q, dtype=float)
    q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2]
    B = -np.arcsin(SQRT3 * (2.0 * q2 - q1 - q3) / (2.0 * L1))
    Z = 0.5 * SQRT3 * (q1 - q3 - 2.0 * L1 + 2.0 * L1 * np.cos(B))
    return np.stack([q2, Z, B], axis=-1)


def jacobian(x: np.ndarray, L1: float) -> np.ndarray:
    """Velocity Jacobian J(x) with q̇ = J ẋ, eq. 3–4. Shape (..., 3, 3).

    J = [[1,  √3/3, L1 ((√3/3) cos B + sin B)],
         [1,  0,    0                         ],
         [1, −√3/3, L1 ((√3/3) cos B − sin B)]]
    """
    B = np.asarray(x, dtype=float)[..., 2]
    c, s = np.cos(B), np.sin(B)
    J = np.zeros(B.shape + (3, 3))
    J[..., :, 0] = 1.0
    J[..., 0, 1] = S3
    J[..., 2, 1] = -S3
    J[..., 0, 2] = L1 * (S3 * c + s)
    J[..., 2, 2] = L1 * (S3 * c - s)
    return J


def jacobian_dot(x: np.ndarray, xd: np.ndarray, L1: float) -> np.ndarray:
    """Time derivative J̇(x, ẋ) of eq. 4: only the B column moves, d/dt = Ḃ ∂/∂B. Shape (..., 3, 3)."""
    B = np.asarray(x, dtype=float)[..., 2]
    Bd = np.asarray(xd, dtype=float)[..., 2]
    c, s = np.cos(B), np.sin(B)
    Jd = np.zeros(B.shape + (3, 3))
    Jd[..., 0, 2] = L1 * Bd * (c - S3 * s)
    Jd[..., 2, 2] = -L1 * Bd * (c + S3 * s)
    return Jd


def joint_reference(x: np.ndarray, xd: np.ndarray, xdd: np.ndarray, L1: float
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Joint-space reference from a task-space one, with analytic derivatives.

    q = IK(x),  q̇ = J ẋ,  q̈ = J ẍ + J̇ ẋ.
    """
    J = jacobian(x, L1)
    Jd = jacobian_dot(x, xd, L1)
    q = inverse(x, L1)
    qd = np.einsum('...ij,...j->...i', J, xd)
    qdd = np.einsum('...ij,...j->...i', J, xdd) + np.einsum('...ij,...j->...i', Jd, xd)
    return q, qd, qdd
