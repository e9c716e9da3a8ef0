"""TAPMP dynamics (000 eq. 5–14): structure, identities and energy."""
import numpy as np
import pytest

from parasync_core import plant as pl
from parasync_core.tapmp import dynamics as dyn
from parasync_core.tapmp import kinematics as kin

P = dyn.TapmpParams()
rng = np.random.default_rng(3)
STATES = [(np.array([rng.uniform(-.03, .03), rng.uniform(-.03, .03), rng.uniform(-.5, .5)]), rng.normal(0, .2, 3))
          for _ in range(20)]


@pytest.mark.parametrize('model', dyn.MODELS)
@pytest.mark.parametrize('x,xd', STATES[:8])
def test_mass_matrix_is_symmetric_positive_definite(model, x, xd):
    M = dyn.inertia(x, P, model)
    np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-14)
    assert np.linalg.eigvalsh(M).min() > 1e-4


def test_paper_value_of_iy_is_77_68_kg_cm2():
    assert P.Iy == pytest.approx(77.68e-4)


@pytest.mark.parametrize('x,xd', STATES[:8])
def test_eq13_as_printed_equals_exact_model_when_m3_equals_m1(x, xd):
    p = dyn.TapmpParams(m3=dyn.TapmpParams().m1)
    np.testing.assert_allclose(dyn.inertia(x, p, 'eq13'), dyn.inertia(x, p, 'exact'), rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(dyn.coriolis(x, xd, p, 'eq13') @ xd, dyn.coriolis(x, xd, p, 'exact') @ xd,
                               rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize('x,xd', STATES)
def test_mdot_minus_2c_is_skew_symmetric(x, xd):
    h = 1e-6
    Mdot = (dyn.inertia(x + h * xd, P) - dyn.inertia(x - h * xd, P)) / (2 * h)
    S = Mdot - 2 * dyn.coriolis(x, xd, P)
    np.testing.assert_allclose(S, -S.T, rtol=0, atol=1e-8)


@pytest.mark.parametrize('model', dyn.MODELS)
@pytest.mark.parametrize('x,xd', STATES[:8])
def test_forward_dynamics_inverts_inverse_dynamics(model, x, xd):
    xdd = rng.normal(0, 1, 3)
    u = dyn.rne(x, xd, xdd, P, model)
    np.testing.assert_allclose(dyn.accel(x, xd, u, P, model), xdd, rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize('x,xd', STATES[:5])
def test_joint_forces_invert_virtual_work_map(x, xd):
    f = rng.normal(0, 10, 3)
    np.testing.assert_allclose(dyn.joint_forces(x, dyn.generalized_forces(x, f, P), P), f, atol=1e-10)


def test_gravity_only_loads_z_with_platform_weight():
    np.testing.assert_array_equal(dyn.gravload(P), [0.0, P.mp * P.g, 0.0])


def test_feedforward_at_home_matches_hand_solution_of_eq14():
    # At B = 0, ẋ = 0, ẍ_d = (a, 0, 0): u = (Σm a, mp g, k a), k = 2√3 m1 L1 / 3 (eq 13).
    # Jᵀ f = u at B = 0: f1 + f2 + f3 = uX, (√3/3)(f1 − f3) = uZ, L1 (√3/3)(f1 + f3) = uB.
    a, s3 = 0.7, np.sqrt(3) / 3
    k = 2 * np.sqrt(3) * P.m1 * P.L1 / 3
    uX, uZ, uB = (P.mp + P.m1 + P.m2 + P.m3) * a, P.mp * P.g, k * a
    f13, d13 = uB / (P.L1 * s3), uZ / s3
    f1, f3 = (f13 + d13) / 2, (f13 - d13) / 2
    expected = [f1, uX - f13, f3]
    got = dyn.feedforward(np.zeros(3), np.zeros(3), np.zeros(3), np.array([a, 0, 0]), P, 'eq13')
    np.testing.assert_allclose(got, expected, rtol=1e-13)


def test_unforced_frictionless_plant_conserves_energy_with_gravity():
    params = pl.PlantParams(body=P, servo_period=1e-4, substeps=1)
    state = pl.initial_state(params, np.array([0.0, 0.0, 0.05]), np.array([0.05, 0.1, 0.8]))
    e0 = dyn.energy(state.x, state.xd, P)
    drift = 0.0
    for _ in range(2000):  # 0.2 s of free motion under gravity, zero motor force
        state = pl.transition(state, np.zeros(3), params)
        drift = max(drift, abs(dyn.energy(state.x, state.xd, P) - e0))
    assert state.x[1] < -0.03  # it really fell (slower than g: the blocks' inertia couples into Z)
    assert drift / abs(e0) < 1e-10


def test_static_holding_force_keeps_the_platform_still():
    params = pl.PlantParams(body=P)
    x0 = np.array([0.004, -0.003, 0.02])
    hold = dyn.joint_forces(x0, dyn.gravload(P), P)
    state = pl.initial_state(params, x0)
    for _ in range(100):
        state = pl.transition(state, hold, params)
    np.testing.assert_allclose(state.x, x0, atol=1e-13)
    np.testing.assert_allclose(state.xd, 0, atol=1e-12)


@pytest.mark.parametrize('x,xd', STATES[:6])
def test_joint_inertia_gives_the_same_kinetic_energy_in_joint_space(x, xd):
    Mq = dyn.joint_inertia(x, P)
    qd = kin.jacobian(x, P.L1) @ xd
    assert 0.5 * qd @ Mq @ qd == pytest.approx(0.5 * xd @ dyn.inertia(x, P) @ xd, rel=1e-12)
    np.testing.assert_allclose(Mq, Mq.T, atol=1e-12)
