"""TAPMP kinematics (000 eq. 1–4) against identities and finite differences."""
import numpy as np
import pytest

from parasync_core.tapmp import kinematics as kin

L1 = 0.09
rng = np.random.default_rng(7)
POSES = np.column_stack([rng.uniform(-0.05, 0.05, 500), rng.uniform(-0.05, 0.05, 500),
                         rng.uniform(-0.6, 0.6, 500)])


def test_forward_inverts_inverse_to_1e12():
    assert np.max(np.abs(kin.forward(kin.inverse(POSES, L1), L1) - POSES)) <= 1e-12


def test_home_pose_is_zero_joint_displacement():
    np.testing.assert_array_equal(kin.inverse(np.zeros(3), L1), np.zeros(3))


def test_inverse_matches_eq2_written_out():
    X, Z, B = 0.01, -0.02, 0.1
    s3 = np.sqrt(3) / 3
    expected = [X + s3 * Z + L1 * (1 - np.cos(B) + s3 * np.sin(B)), X,
                X - s3 * Z - L1 * (1 - np.cos(B) - s3 * np.sin(B))]
    np.testing.assert_allclose(kin.inverse([X, Z, B], L1), expected, rtol=0, atol=1e-15)


@pytest.mark.parametrize('x', POSES[:20])
def test_jacobian_matches_central_differences_of_ik(x):
    h = 1e-6
    fd = np.column_stack([(kin.inverse(x + h * d, L1) - kin.inverse(x - h * d, L1)) / (2 * h) for d in np.eye(3)])
    np.testing.assert_allclose(kin.jacobian(x, L1), fd, rtol=0, atol=1e-9)


def test_jacobian_broadcasts_over_poses():
    J = kin.jacobian(POSES[:5], L1)
    assert J.shape == (5, 3, 3)
    np.testing.assert_array_equal(J[3], kin.jacobian(POSES[3], L1))


@pytest.mark.parametrize('i', range(10))
def test_jacobian_dot_matches_time_derivative_of_j(i):
    x, xd, h = POSES[i], rng.normal(0, 0.3, 3), 1e-6
    fd = (kin.jacobian(x + h * xd, L1) - kin.jacobian(x - h * xd, L1)) / (2 * h)
    np.testing.assert_allclose(kin.jacobian_dot(x, xd, L1), fd, rtol=0, atol=1e-9)


def test_joint_reference_derivatives_match_differences_of_ik_along_a_path():
    t, h = np.linspace(0, 2, 50), 1e-5
    path = lambda t: np.stack([0.01 * np.sin(3 * t), 0.02 * np.cos(2 * t) - 0.01, 0.1 * np.sin(5 * t)], -1)
    x = path(t)
    xd = (path(t + h) - path(t - h)) / (2 * h)
    xdd = (path(t + h) - 2 * x + path(t - h)) / h ** 2
    q, qd, qdd = kin.joint_reference(x, xd, xdd, L1)
    q_of = lambda t: kin.inverse(path(t), L1)
    np.testing.assert_allclose(qd, (q_of(t + h) - q_of(t - h)) / (2 * h), atol=1e-8)
    np.testing.assert_allclose(qdd, (q_of(t + h) - 2 * q + q_of(t - h)) / h ** 2, atol=1e-4)
