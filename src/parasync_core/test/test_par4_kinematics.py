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

"""Par4 kinematics (001 Section 2.1, Appendix A): IK on the constraint, FK both ways, J and q̈ by finite differences,
and the same numbers from both engines (the kernels run by CPython and compiled by numba)."""
import numpy as np
import pytest

from parasync_core import kernels
from parasync_core.kernels import kernel
from parasync_core.platforms.par4 import PLATFORM
from parasync_core.platforms.par4 import kinematics as kin
from parasync_core.platforms.par4 import dynamics as dyn
from parasync_core.platforms.par4.dynamics import WORKSPACE
from parasync_core.platforms.par4.kinematics import FK_MAX_ITER, FK_TOL, forward
from parasync_core.platforms.par4.trajectory import Circle, path
from parasync_core.sim.slots import joint_motion, joint_positions
from parasync_core.structs import Struct

GEOMETRY = kin.geometry()
G = GEOMETRY.view


def poses(n=40, seed=3):
    """Random poses around the workspace centre (0, −h/2, −0.5): ±0.12 m, ±0.05 m in Z, ±0.4 rad."""
    rng = np.random.default_rng(seed)
    return np.array([0.0, -0.04, -0.5, 0.0]) + rng.uniform(-1, 1, (n, 4)) * [0.12, 0.12, 0.05, 0.4]


def ik(P, g=G):
    """IK of one pose or of rows of poses."""
    P = np.asarray(P, dtype=float)
    out = np.zeros(P.shape)
    for x, q in zip(P.reshape(-1, 4), out.reshape(-1, 4)):
        kin.inverse(x, g, q)
    return out


def efg(P, g=G):
    """Eᵢ, Fᵢ, Gᵢ of eq. 2 at one pose, each (4,)."""
    ct, st = np.cos(P[3]), np.sin(P[3])
    return np.array([kin.efg(*kin.ball_pair(P, ct, st, g, i), g, i) for i in range(4)]).T


def residual(P, q, g=G):
    """|A_i D_i| − L2 [m] (eq. 1) of every arm."""
    ct, st = np.cos(P[3]), np.sin(P[3])
    return np.array([np.linalg.norm(np.subtract(kin.ball_pair(P, ct, st, g, i),
                                                kin.elbow(np.cos(q[i]), np.sin(q[i]), g, i))) - g.L2
                     for i in range(4)])


def fk(q, P0=None, method='newton', rho=1.0, tol=1e-14, max_iter=100):
    """(FK(q), converged) from P0 (default: the geometry's home pose)."""
    P = np.array(G.home if P0 is None else P0, dtype=float)
    q = np.asarray(q, dtype=float)
    if method == 'newton':
        ok = kin.forward(q, G, P, np.zeros(16), np.zeros(4), max_iter, tol)
    else:
        ok = kin.forward_eq8(q, G, P, rho, np.zeros(16), np.zeros(4), np.zeros(4), max_iter, tol)
    return P, ok


def terms(P, Pd=np.zeros(4)):
    """q, A, b, K, q̇, κ at (P, Ṗ)."""
    q, b, qd, kappa = (np.zeros(4) for _ in range(4))
    A, K = np.zeros(16), np.zeros(16)
    kin.motion_terms(np.asarray(P, dtype=float), np.asarray(Pd, dtype=float), G, q, A, b, K, qd, kappa)
    return q, A.reshape(4, 4), b, K.reshape(4, 4), qd, kappa


def jacobian(P):
    """J = −A⁻¹ B (eq. 7)."""
    _, A, b, _, _, _ = terms(P)
    return -np.linalg.solve(A, np.diag(b))


def test_ik_puts_every_ball_pair_at_forearm_length():
    for P in poses():
        q = ik(P)
        assert np.all(np.isfinite(q))
        assert np.max(np.abs(residual(P, q))) <= 1e-12


def test_ik_equals_eq_3_as_printed_where_it_is_defined():
    for P in poses():
        E, F, Gc = efg(P)
        printed = 2 * np.arctan((-E - np.sqrt(E * E + F * F - Gc * Gc)) / (Gc - F))
        ok = np.abs(Gc - F) > 1e-3
        np.testing.assert_allclose(ik(P)[ok], printed[ok], atol=1e-12)


def test_ik_is_finite_where_eq_3_is_zero_over_zero():
    def g_minus_f(z):  # Gᵢ − Fᵢ at the centre of the workspace, the same for the four arms there
        _, F, Gc = efg(np.array([0.0, -0.04, z, 0.0]))
        return (Gc - F)[2]
    lo, hi = -0.5, -0.45                # G − F changes sign between (near the horizontal arm)
    assert g_minus_f(lo) > 0 > g_minus_f(hi)
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if g_minus_f(mid) > 0 else (lo, mid)
    P = np.array([0.0, -0.04, lo, 0.0])
    assert abs(g_minus_f(lo)) < 1e-15
    q = ik(P)
    assert np.isfinite(q).all()
    assert np.max(np.abs(residual(P, q))) <= 1e-12


def test_ik_is_nan_outside_the_workspace_without_raising():
    q = ik(np.array([0.0, -0.04, -1.5, 0.0]))          # 1.5 m below the base: beyond L1 + L2
    assert np.isnan(q).all()
    q = ik(np.array([np.nan, 0.0, -0.5, np.inf]))       # a diverged state
    assert np.isnan(q).all()


def test_f_terms_are_appendix_a_with_its_typos_corrected():
    X, Y, Z, th = 0.03, -0.02, -0.5, 0.2
    L1, r, d, h, hi, di = G.L1, G.r, G.d, G.h, 0.0207, 0.0207
    a = (2.0 * np.arange(1, 5) - 1.0) * np.pi / 4.0
    c, s = np.cos(a), np.sin(a)
    F = [2*L1*r - 2*L1*X*c[0] - L1*d*c[0] - 2*L1*di*c[0] - 2*L1*Y*s[0] - 2*L1*hi*s[0]
         + 2*L1*h*c[0]*np.sin(th) - 2*L1*h*s[0]*np.cos(th),
         2*L1*r - 2*L1*X*c[1] + L1*d*c[1] + 2*L1*di*c[1] - 2*L1*Y*s[1] - 2*L1*hi*s[1]
         + 2*L1*h*c[1]*np.sin(th) - 2*L1*h*s[1]*np.cos(th),
         2*L1*r - 2*L1*X*c[2] + L1*d*c[2] + 2*L1*di*c[2] - 2*L1*Y*s[2] + 2*L1*hi*s[2],
         2*L1*r - 2*L1*X*c[3] - L1*d*c[3] - 2*L1*di*c[3] - 2*L1*Y*s[3] + 2*L1*hi*s[3]]  # F4: cos α4, not α3
    E, Fk, _ = efg(np.array([X, Y, Z, th]))
    np.testing.assert_allclose(Fk, F, rtol=0, atol=1e-15)
    np.testing.assert_allclose(E, 2 * L1 * Z)      # E3 = E4 = 2 L1 Z (printed 2 L3 Z, 2 L4 Z)
    np.testing.assert_array_equal(G.ca, c)         # αᵢ = (2i − 1)π/4
    np.testing.assert_array_equal(G.sa, s)


@pytest.mark.parametrize('method', ['newton', 'jacobian'])
def test_fk_of_ik_is_the_pose(method):
    for P in poses(12):
        x, ok = fk(ik(P), method=method)
        assert ok
        np.testing.assert_allclose(x, P, rtol=0, atol=1e-12)


def test_fk_returns_nan_instead_of_an_unconverged_pose():
    q = ik(poses(1)[0])
    x, ok = fk(q, method='jacobian', rho=1e-3, max_iter=5)
    assert not ok and np.isnan(x).all()
    x, ok = fk(q, max_iter=1)                            # one Newton step from home is not enough
    assert not ok and np.isnan(x).all()
    x, ok = fk(np.full(4, np.nan))                       # NaN readings: NaN, no exception
    assert not ok and np.isnan(x).all()
    for q in (np.full(4, 1.5), np.array([-1.2, 1.4, -1.2, 1.4])):    # far from home: a pose, or NaN
        x, ok = fk(q)
        assert (ok and np.allclose(ik(x), q, rtol=0, atol=1e-12)) or (not ok and np.isnan(x).all())


def test_jacobian_matches_finite_differences_and_inverts_k():
    h = 1e-6
    for P in poses(8):
        q = ik(P)
        J = jacobian(P)
        fd = np.stack([(fk(q + h * e, P)[0] - fk(q - h * e, P)[0]) / (2 * h) for e in np.eye(4)], -1)
        np.testing.assert_allclose(J, fd, rtol=1e-6, atol=1e-8)
        _, _, _, K, _, _ = terms(P)
        fdk = np.stack([(ik(P + h * e) - ik(P - h * e)) / (2 * h) for e in np.eye(4)], -1)
        np.testing.assert_allclose(K, fdk, rtol=1e-6, atol=1e-8)
        np.testing.assert_allclose(J @ K, np.eye(4), atol=1e-12)


def test_jacobian_transpose_product_is_jt_times_v():
    rng = np.random.default_rng(5)
    for P in poses(8):
        _, A, b, _, _, _ = terms(P)
        v = rng.normal(size=4)
        out = v.copy()
        kin.jacobian_transpose_times(A.reshape(-1).copy(), b, out, np.zeros(16))
        np.testing.assert_allclose(out, jacobian(P).T @ v, rtol=1e-12, atol=1e-15)


def sample(c, t):
    x, xd, xdd = np.zeros(4), np.zeros(4), np.zeros(4)
    path(float(t), c, x, xd, xdd)
    return x, xd, xdd


def test_joint_motion_is_the_derivative_of_ik_along_a_path():
    c = Circle(theta=0.1)
    h = 1e-4
    for t in np.linspace(0.0, 10.0, 7):
        x, xd, xdd = sample(c, t)
        q, qd, qdd = np.zeros(4), np.zeros(4), np.zeros(4)
        kin.joint_motion(x, xd, xdd, G, q, qd, qdd, np.zeros(WORKSPACE))
        ikt = lambda tt: ik(sample(c, tt)[0])  # noqa: E731
        np.testing.assert_array_equal(q, ikt(t))
        np.testing.assert_allclose(qd, (ikt(t + h) - ikt(t - h)) / (2 * h), atol=1e-8)
        np.testing.assert_allclose(qdd, (ikt(t + h) - 2 * ikt(t) + ikt(t - h)) / h ** 2, atol=1e-5)
        qm, _, _, K, qdm, kappa = terms(x, xd)       # q̈ = K P̈ + κ with the terms of motion_terms
        np.testing.assert_array_equal(qdm, qd)
        np.testing.assert_allclose(qdd, K @ xdd + kappa, rtol=1e-14, atol=1e-15)


def test_path_is_the_circle_and_its_derivatives():
    c = Circle()
    h = 1e-5
    for t in np.linspace(0.0, 10.0, 9):
        x, xd, xdd = sample(c, t)
        np.testing.assert_allclose(x, [0.1 * np.cos(0.2 * np.pi * t), -0.04 + 0.1 * np.sin(0.2 * np.pi * t), -0.5,
                                       0.0], atol=1e-15)
        np.testing.assert_allclose(xd, (sample(c, t + h)[0] - sample(c, t - h)[0]) / (2 * h), atol=1e-9)
        np.testing.assert_allclose(xdd, (sample(c, t + h)[1] - sample(c, t - h)[1]) / (2 * h), atol=1e-9)


def test_default_circle_stays_in_the_workspace_with_arms_below_horizontal():
    c = Circle()
    q = np.array([ik(sample(c, t)[0]) for t in np.linspace(0, 10, 200)])
    assert np.all(np.isfinite(q))
    assert 0.05 < q.min() and q.max() < np.deg2rad(40)
    # the symmetric centre: the four joints follow one profile, each a quarter turn after the previous one
    q = np.array([ik(sample(c, t)[0]) for t in np.linspace(0, 10, 101)])
    for i in range(3):
        np.testing.assert_allclose(q[25:, i + 1], q[:-25, i], atol=1e-12)   # 25 samples = 2.5 s = a quarter


def test_home_pose_has_the_arms_horizontal():
    np.testing.assert_allclose(ik(G.home), 0.0, atol=1e-12)


# --- both engines give the same numbers ------------------------------------------------------------------------

RIG = dyn.model(GEOMETRY)       # a whole robot: joint_positions reads the plant body's geometry


@kernel
def ik_rows(P, body, Q):
    for k in range(P.shape[0]):
        joint_positions(P[k], body[0], Q[k])


@kernel
def fk_rows(Qm, g, P, A, f, ok):
    for k in range(Qm.shape[0]):
        ok[k] = 1.0 if forward(Qm[k], g[0], P[k], A, f, FK_MAX_ITER, FK_TOL) else 0.0


@kernel
def motion_rows(X, XD, XDD, g, Q, QD, QDD, ws):
    for k in range(X.shape[0]):
        joint_motion(X[k], XD[k], XDD[k], g[0], Q[k], QD[k], QDD[k], ws)


def both(name, *args, tag='test'):
    """Kernel ``name`` run by each engine on its own copy of ``args``; a struct is passed by its handle, a
    :class:`~parasync_core.platforms.par4.kinematics.Geometry` value in a 1-tuple (the wrappers take ``h[0]``).
    Returns {engine: the arguments after the call}. A compiled entry keeps the argument types of its first call
    (:class:`parasync_core.kernels._Fast`): other types need another ``tag``."""
    pytest.importorskip('numba')
    entries = {'ik_rows': ik_rows, 'fk_rows': fk_rows, 'motion_rows': motion_rows}
    out = {}
    for engine in kernels.ENGINES:
        k = kernels.build(engine, entries, PLATFORM.kernels, tag)
        mine = [a.handle(engine) if isinstance(a, Struct) else (a,) if isinstance(a, kin.Geometry) else
                a.copy() for a in args]
        k[name](*mine)
        out[engine] = mine
    return out


def test_engines_agree_bit_for_bit_on_ik_fk_and_joint_motion():
    rng = np.random.default_rng(2)
    P = poses(200, seed=9)
    P[::37] = [0.0, -0.04, -1.5, 0.0]                   # some outside the workspace: NaN in both
    Q = ik(P)
    out = both('ik_rows', P, RIG, np.zeros(P.shape))
    np.testing.assert_array_equal(out['numba'][2], out['numpy'][2])
    np.testing.assert_array_equal(out['numpy'][2], Q)

    start = np.where(np.isfinite(Q), P + rng.normal(0, 1e-3, P.shape), 0.0)   # a warm start near the pose
    out = both('fk_rows', Q + rng.normal(0, 1e-4, Q.shape), GEOMETRY, start, np.zeros(16), np.zeros(4),
               np.zeros(len(P)))
    np.testing.assert_array_equal(out['numba'][2], out['numpy'][2])
    np.testing.assert_array_equal(out['numba'][5], out['numpy'][5])
    finite = np.isfinite(Q).all(axis=1)
    assert out['numpy'][5][finite].all() and not out['numpy'][5][~finite].any()

    XD, XDD = rng.normal(0, 0.3, P.shape), rng.normal(0, 2.0, P.shape)
    results = []
    for g, tag in ((kin.Geometry.of(GEOMETRY), 'test'), (GEOMETRY, 'test_struct')):   # the reference's value,
        out = both('motion_rows', P, XD, XDD, g, *(np.zeros(P.shape) for _ in range(3)),   # the model's struct
                   np.zeros(WORKSPACE), tag=tag)
        for i in (4, 5, 6):
            np.testing.assert_array_equal(out['numba'][i], out['numpy'][i])
        results.append(out['numpy'][4:7])
    for a, b in zip(*results):
        np.testing.assert_array_equal(a, b)


def test_geometry_value_is_the_struct_and_hashable():
    value = kin.Geometry.of(GEOMETRY)
    assert hash(value) == hash(kin.Geometry.of(kin.geometry())) and value == kin.Geometry.of(kin.geometry())
    for name in value._fields:
        np.testing.assert_array_equal(np.asarray(getattr(value, name)), getattr(G, name))
