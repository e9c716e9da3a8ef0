"""Par4 kinematics (001 Section 2.1, Appendix A): IK on the constraint, FK both ways, J and q̈ by finite differences."""
import numpy as np
import pytest

from parasync_core.par4 import kinematics as kin
from parasync_core.par4.trajectory import Par4Circle

G = kin.Par4Geometry()


def poses(n=40, seed=3):
    """Random poses around the workspace centre (0, −h/2, −0.5): ±0.12 m, ±0.05 m in Z, ±0.4 rad."""
    rng = np.random.default_rng(seed)
    return np.array([0.0, -0.04, -0.5, 0.0]) + rng.uniform(-1, 1, (n, 4)) * [0.12, 0.12, 0.05, 0.4]


def test_ik_puts_every_ball_pair_at_forearm_length():
    P = poses()
    q = kin.inverse(P, G)
    assert np.all(np.isfinite(q))
    assert np.max(np.abs(kin.constraint_residual(P, q, G))) <= 1e-12


def test_ik_equals_eq_3_as_printed_where_it_is_defined():
    P = poses()
    E, F, Gc = kin.efg(P, G)
    printed = 2 * np.arctan((-E - np.sqrt(E ** 2 + F ** 2 - Gc ** 2)) / (Gc - F))
    ok = np.abs(Gc - F) > 1e-3
    np.testing.assert_allclose(kin.inverse(P, G)[ok], printed[ok], atol=1e-12)


def test_ik_is_finite_where_eq_3_is_zero_over_zero():
    def g_minus_f(z):  # Gᵢ − Fᵢ at the centre of the workspace, the same for the four arms there
        _, F, Gc = kin.efg(np.array([0.0, -0.04, z, 0.0]), G)
        return (Gc - F)[2]
    lo, hi = -0.5, -0.45                # G − F changes sign between (near the horizontal arm)
    assert g_minus_f(lo) > 0 > g_minus_f(hi)
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if g_minus_f(mid) > 0 else (lo, mid)
    P = np.array([0.0, -0.04, lo, 0.0])
    assert abs(g_minus_f(lo)) < 1e-15
    q = kin.inverse(P, G)
    assert np.isfinite(q).all()
    assert np.max(np.abs(kin.constraint_residual(P, q, G))) <= 1e-12


def test_f_terms_are_appendix_a_with_its_typos_corrected():
    X, Y, Z, th = 0.03, -0.02, -0.5, 0.2
    L1, r, d, h, hi, di = G.L1, G.r, G.d, G.h, 0.0207, 0.0207
    a = G.alpha
    c, s = np.cos(a), np.sin(a)
    F = [2*L1*r - 2*L1*X*c[0] - L1*d*c[0] - 2*L1*di*c[0] - 2*L1*Y*s[0] - 2*L1*hi*s[0]
         + 2*L1*h*c[0]*np.sin(th) - 2*L1*h*s[0]*np.cos(th),
         2*L1*r - 2*L1*X*c[1] + L1*d*c[1] + 2*L1*di*c[1] - 2*L1*Y*s[1] - 2*L1*hi*s[1]
         + 2*L1*h*c[1]*np.sin(th) - 2*L1*h*s[1]*np.cos(th),
         2*L1*r - 2*L1*X*c[2] + L1*d*c[2] + 2*L1*di*c[2] - 2*L1*Y*s[2] + 2*L1*hi*s[2],
         2*L1*r - 2*L1*X*c[3] - L1*d*c[3] - 2*L1*di*c[3] - 2*L1*Y*s[3] + 2*L1*hi*s[3]]  # F4: cos α4, not α3
    E, Fk, _ = kin.efg(np.array([X, Y, Z, th]), G)
    np.testing.assert_allclose(Fk, F, rtol=0, atol=1e-15)
    np.testing.assert_allclose(E, 2 * L1 * Z)      # E3 = E4 = 2 L1 Z (printed 2 L3 Z, 2 L4 Z)


@pytest.mark.parametrize('method', ['newton', 'jacobian'])
def test_fk_of_ik_is_the_pose(method):
    for P in poses(12):
        np.testing.assert_allclose(kin.forward(kin.inverse(P, G), G, method=method), P, rtol=0, atol=1e-12)


def test_fk_refuses_to_return_an_unconverged_pose():
    with pytest.raises(ValueError, match='did not converge'):
        kin.forward(kin.inverse(poses(1)[0], G), G, method='jacobian', rho=1e-3, max_iter=5)


def test_jacobian_matches_finite_differences_and_inverts_k():
    h = 1e-6
    for P in poses(8):
        q = kin.inverse(P, G)
        J = kin.jacobian(P, G)
        fd = np.stack([(kin.forward(q + h * e, G, P) - kin.forward(q - h * e, G, P)) / (2 * h) for e in np.eye(4)], -1)
        np.testing.assert_allclose(J, fd, rtol=1e-6, atol=1e-8)
        K = kin.inverse_jacobian(P, G)
        fdk = np.stack([(kin.inverse(P + h * e, G) - kin.inverse(P - h * e, G)) / (2 * h) for e in np.eye(4)], -1)
        np.testing.assert_allclose(K, fdk, rtol=1e-6, atol=1e-8)
        np.testing.assert_allclose(J @ K, np.eye(4), atol=1e-12)


def test_joint_motion_is_the_derivative_of_ik_along_a_path():
    c = Par4Circle(theta=0.1)
    t = np.linspace(0.0, 10.0, 7)
    h = 1e-4
    x, xd, xdd = c.sample(t)
    q, qd, qdd = kin.joint_motion(x, xd, xdd, G)
    ik = lambda tt: kin.inverse(c.sample(tt)[0], G)  # noqa: E731
    np.testing.assert_allclose(qd, (ik(t + h) - ik(t - h)) / (2 * h), atol=1e-8)
    np.testing.assert_allclose(qdd, (ik(t + h) - 2 * ik(t) + ik(t - h)) / h ** 2, atol=1e-5)
    one = kin.joint_motion(x[3], xd[3], xdd[3], G)
    for a, b in zip(one, (q[3], qd[3], qdd[3])):
        np.testing.assert_array_equal(a, b)    # a single pose and a batch give the same numbers


def test_default_circle_stays_in_the_workspace_with_arms_below_horizontal():
    q = kin.inverse(Par4Circle().sample(np.linspace(0, 10, 200))[0], G)
    assert np.all(np.isfinite(q))
    assert 0.05 < q.min() and q.max() < np.deg2rad(40)
    # the symmetric centre: the four joints follow one profile, each a quarter turn after the previous one
    t = np.linspace(0, 10, 101)
    q = kin.inverse(Par4Circle().sample(t)[0], G)
    for i in range(3):
        np.testing.assert_allclose(q[25:, i + 1], q[:-25, i], atol=1e-12)   # 25 samples = 2.5 s = a quarter
