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

"""TAPMP kinematics, eq. 1–4 of Zhou et al. (2024), as kernels (:mod:`parasync_core.kernels`).

Task coordinates x = (X, Z, B): platform displacement along X and Z [m] and rotation about Y [rad].
Joint coordinates q = (q1, q2, q3): displacements of the three common-stator linear motors [m].
"""
from __future__ import annotations

import math
from typing import NamedTuple

from ...elementary import asin, cos, sin
from ...kernels import kernel, quotient

SQRT3 = math.sqrt(3.0)
S3 = SQRT3 / 3.0       # the √3/3 of eq. 2 and 4


class Geometry(NamedTuple):
    """The cabinet's nominal geometry for q_d = IK(x_d)."""

    L1: float          # platform width [m]


@kernel
def inverse(X: float, Z: float, B: float, L1: float) -> tuple[float, float, float]:
    """Inverse kinematics q = IK(x), eq. 2.

    q1 = X + (√3/3) Z + L1 (1 − cos B + (√3/3) sin B)
    q2 = X
    q3 = X − (√3/3) Z − L1 (1 − cos B − (√3/3) sin B)
    """
    c, s = cos(B), sin(B)
    return X + S3 * Z + L1 * (1.0 - c + S3 * s), X, X - S3 * Z - L1 * (1.0 - c - S3 * s)


@kernel
def forward(q1: float, q2: float, q3: float, L1: float) -> tuple[float, float, float]:
    """Forward kinematics x = FK(q), eq. 1 (closed form, exact inverse of eq. 2 for |B| < π/2; NaN where the
    readings admit no pose, |√3 (2 q2 − q1 − q3)| > 2 L1).

    X = q2,  B = −arcsin(√3 (2 q2 − q1 − q3) / (2 L1)),  Z = (√3/2)(q1 − q3 − 2 L1 + 2 L1 cos B)
    """
    B = -asin(SQRT3 * (2.0 * q2 - q1 - q3) / (2.0 * L1))
    return q2, 0.5 * SQRT3 * (q1 - q3 - 2.0 * L1 + 2.0 * L1 * cos(B)), B


@kernel
def forward_all(q, L1: float, x) -> None:
    """x[k] ← FK(q[k]) (:func:`forward`) for every row of the (N, 3) arrays ``q`` [m] and ``x`` [m, m, rad]."""
    for k in range(q.shape[0]):
        x[k, 0], x[k, 1], x[k, 2] = forward(q[k, 0], q[k, 1], q[k, 2], L1)


@kernel
def jacobian(c: float, s: float, L1: float, J) -> None:
    """J ← J(x) of eq. 3–4 (q̇ = J ẋ), row-major, at cos B = ``c``, sin B = ``s``:

    J = [[1,  √3/3, L1 ((√3/3) cos B + sin B)],
         [1,  0,    0                         ],
         [1, −√3/3, L1 ((√3/3) cos B − sin B)]]
    """
    J[0], J[1], J[2] = 1.0, S3, L1 * (S3 * c + s)
    J[3], J[4], J[5] = 1.0, 0.0, 0.0
    J[6], J[7], J[8] = 1.0, -S3, L1 * (S3 * c - s)


@kernel
def jacobian_inverse(c: float, s: float, L1: float, K) -> None:
    """K ← J⁻¹(x) (ẋ = J⁻¹ q̇), row-major: the derivative of eq. 1, with a = √3 / (2 L1) and t = tan B,

    J⁻¹ = [[0,                1,    0              ],       (Ẋ = q̇2)
           [√3/2 − 3t/2,      3t,   −√3/2 − 3t/2   ],       (Ż, eq. 1 differentiated)
           [a / cos B,  −2a / cos B,  a / cos B     ]]      (Ḃ)
    """
    a = SQRT3 / (2.0 * L1)
    t = quotient(s, c)
    h = 0.5 * SQRT3
    K[0], K[1], K[2] = 0.0, 1.0, 0.0
    K[3], K[4], K[5] = h - 1.5 * t, 3.0 * t, -h - 1.5 * t
    K[6], K[7], K[8] = quotient(a, c), quotient(-2.0 * a, c), quotient(a, c)


@kernel
def jacobian_dot(c: float, s: float, Bd: float, L1: float) -> tuple[float, float]:
    """The B column of J̇(x, ẋ) = Ḃ ∂J/∂B (its only non-zero column): entries (0, 2) and (2, 2)."""
    return L1 * Bd * (c - S3 * s), -L1 * Bd * (c + S3 * s)


@kernel
def joint_positions(x, body, q) -> None:
    """Slot ``joint_positions``: q ← IK(x) with the rig's true platform width."""
    q[0], q[1], q[2] = inverse(x[0], x[1], x[2], body.L1)


@kernel
def joint_motion(x, xd, xdd, geometry, q, qd, qdd, ws) -> None:
    """Slot ``joint_motion``: q = IK(x), q̇ = J ẋ, q̈ = J ẍ + J̇ ẋ (eq. 2–4)."""
    L1 = geometry.L1
    q[0], q[1], q[2] = inverse(x[0], x[1], x[2], L1)
    c, s = cos(x[2]), sin(x[2])
    J = ws[0:9]
    jacobian(c, s, L1, J)
    d0, d2 = jacobian_dot(c, s, xd[2], L1)
    for i in range(3):
        qd[i] = J[3 * i] * xd[0] + J[3 * i + 1] * xd[1] + J[3 * i + 2] * xd[2]
        qdd[i] = J[3 * i] * xdd[0] + J[3 * i + 1] * xdd[1] + J[3 * i + 2] * xdd[2]
    qdd[0] = qdd[0] + d0 * xd[2]
    qdd[2] = qdd[2] + d2 * xd[2]
