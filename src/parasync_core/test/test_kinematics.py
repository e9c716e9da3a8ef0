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

"""TAPMP kinematics (000 eq. 1–4) against identities and finite differences, and the same numbers from both
engines (the kernels run by CPython and compiled by numba)."""
import numpy as np
import pytest

from parasync_core import kernels
from parasync_core.elementary import cos, sin
from parasync_core.kernels import kernel
from parasync_core.platforms.tapmp import PLATFORM
from parasync_core.platforms.tapmp import kinematics as kin
from parasync_core.platforms.tapmp.kinematics import jacobian

L1 = 0.09
rng = np.random.default_rng(7)
POSES = np.column_stack([rng.uniform(-0.05, 0.05, 500), rng.uniform(-0.05, 0.05, 500),
                         rng.uniform(-0.6, 0.6, 500)])


def ik(x, L1=L1):
    """IK of one pose (3,) or of rows of poses (N, 3)."""
    x = np.asarray(x, dtype=float)
    return np.array([kin.inverse(*p, L1) for p in x.reshape(-1, 3).tolist()]).reshape(x.shape)


def fk(q, L1=L1):
    """FK of one reading (3,) or of rows of readings (N, 3)."""
    q = np.asarray(q, dtype=float)
    return np.array([kin.forward(*r, L1) for r in q.reshape(-1, 3).tolist()]).reshape(q.shape)


def jac(x, L1=L1):
    """J(x) as a 3×3 matrix."""
    J = np.zeros(9)
    kin.jacobian(np.cos(x[2]), np.sin(x[2]), L1, J)
    return J.reshape(3, 3)


def jac_dot(x, xd, L1=L1):
    """J̇(x, ẋ) as a 3×3 matrix: the kernel gives its only non-zero column, entries (0, 2) and (2, 2)."""
    Jd = np.zeros((3, 3))
    Jd[0, 2], Jd[2, 2] = kin.jacobian_dot(np.cos(x[2]), np.sin(x[2]), xd[2], L1)
    return Jd


def test_forward_inverts_inverse_to_1e12():
    assert np.max(np.abs(fk(ik(POSES)) - POSES)) <= 1e-12


def test_home_pose_is_zero_joint_displacement():
    np.testing.assert_array_equal(ik(np.zeros(3)), np.zeros(3))


def test_inverse_matches_eq2_written_out():
    X, Z, B = 0.01, -0.02, 0.1
    s3 = np.sqrt(3) / 3
    expected = [X + s3 * Z + L1 * (1 - np.cos(B) + s3 * np.sin(B)), X,
                X - s3 * Z - L1 * (1 - np.cos(B) - s3 * np.sin(B))]
    np.testing.assert_allclose(ik([X, Z, B]), expected, rtol=0, atol=1e-15)


@pytest.mark.parametrize('x', POSES[:20])
def test_jacobian_matches_central_differences_of_ik(x):
    h = 1e-6
    fd = np.column_stack([(ik(x + h * d) - ik(x - h * d)) / (2 * h) for d in np.eye(3)])
    np.testing.assert_allclose(jac(x), fd, rtol=0, atol=1e-9)


@pytest.mark.parametrize('x', POSES[:20])
def test_jacobian_inverse_inverts_the_jacobian(x):
    K = np.zeros(9)
    kin.jacobian_inverse(np.cos(x[2]), np.sin(x[2]), L1, K)
    np.testing.assert_allclose(K.reshape(3, 3) @ jac(x), np.eye(3), rtol=0, atol=1e-12)


@kernel
def jacobians_of(poses, L1, out):
    """out[k] ← J(poses[k]) for every row: the kinematics kernels over many poses, in one compiled loop."""
    for k in range(poses.shape[0]):
        jacobian(cos(poses[k, 2]), sin(poses[k, 2]), L1, out[k])


def test_jacobian_over_many_poses_is_the_same_in_both_engines_and_per_pose():
    J = {}
    for engine in kernels.ENGINES:
        J[engine] = np.zeros((len(POSES), 9))
        kernels.build(engine, {'J': jacobians_of}, PLATFORM.kernels, 'test_kinematics')['J'](POSES, L1, J[engine])
    np.testing.assert_array_equal(J['numba'], J['numpy'])
    np.testing.assert_array_equal(J['numpy'][3].reshape(3, 3), jac(POSES[3]))


@pytest.mark.parametrize('i', range(10))
def test_jacobian_dot_matches_time_derivative_of_j(i):
    x, xd, h = POSES[i], rng.normal(0, 0.3, 3), 1e-6
    fd = (jac(x + h * xd) - jac(x - h * xd)) / (2 * h)
    np.testing.assert_allclose(jac_dot(x, xd), fd, rtol=0, atol=1e-9)


def test_joint_reference_derivatives_match_differences_of_ik_along_a_path():
    t, h = np.linspace(0, 2, 50), 1e-5

    def path(t):
        return np.stack([0.01 * np.sin(3 * t), 0.02 * np.cos(2 * t) - 0.01, 0.1 * np.sin(5 * t)], -1)

    x = path(t)
    xd = (path(t + h) - path(t - h)) / (2 * h)
    xdd = (path(t + h) - 2 * x + path(t - h)) / h ** 2
    q, qd, qdd = (np.zeros((len(t), 3)) for _ in range(3))
    ws = np.zeros(PLATFORM.workspace)
    for k in range(len(t)):
        kin.joint_motion(x[k], xd[k], xdd[k], kin.Geometry(L1), q[k], qd[k], qdd[k], ws)

    def q_of(t):
        return ik(path(t))

    np.testing.assert_array_equal(q, q_of(t))
    np.testing.assert_allclose(qd, (q_of(t + h) - q_of(t - h)) / (2 * h), atol=1e-8)
    np.testing.assert_allclose(qdd, (q_of(t + h) - 2 * q + q_of(t - h)) / h ** 2, atol=1e-4)
