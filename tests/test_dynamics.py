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

"""TAPMP dynamics (000 eq. 5–14): structure, identities and energy."""
import math

import numpy as np
import pytest

from parasync_core import kernels
from parasync_core.control.controller import new_reference_row, new_state as controller_state
from parasync_core.platforms.tapmp import PLATFORM
from parasync_core.platforms.tapmp import dynamics as dyn
from parasync_core.platforms.tapmp import kinematics as kin
from parasync_core.platforms.tapmp.params import CONTROLLER, IDENTIFIED, command_mass_matrix
from parasync_core.sim import plant as pl

P = dyn.body(**IDENTIFIED, exact=True)          # the identified parameters of 000 Section 5.1
rng = np.random.default_rng(3)
STATES = [(np.array([rng.uniform(-.03, .03), rng.uniform(-.03, .03), rng.uniform(-.5, .5)]), rng.normal(0, .2, 3))
          for _ in range(20)]


def body(model='exact', **kw):
    """The identified body with some values replaced, with the mass model ``model``."""
    return dyn.body(**{**IDENTIFIED, **kw}, exact=model == 'exact')


def jac(x, L1=P.L1):
    J = np.zeros(9)
    kin.jacobian(math.cos(x[2]), math.sin(x[2]), L1, J)
    return J.reshape(3, 3)


def mass_coriolis(x, xd, b=P):
    """M(x) and C(x, ẋ) as 3×3 matrices (the kernel gives C's only non-zero column, the third)."""
    c, s = math.cos(x[2]), math.sin(x[2])
    J, M, C = np.zeros(9), np.zeros(9), np.zeros((3, 3))
    kin.jacobian(c, s, b.L1, J)
    C[:, 2] = dyn.mass_coriolis(c, s, xd[2], b.view, J, M)
    return M.reshape(3, 3), C


def inertia(x, b=P):
    return mass_coriolis(x, np.zeros(3), b)[0]


def gravity(b=P):
    """G = (0, mp g, 0) (eq. 13), written out."""
    return np.array([0.0, b.mp * b.g, 0.0])


def energy(x, xd, b=P):
    """Total mechanical energy ½ ẋᵀ M ẋ + mp g Z [J] (eq. 5, 6, 9) with the exact mass matrix."""
    assert b.exact
    return float(0.5 * xd @ inertia(x, b) @ xd + b.mp * b.g * x[1])


def plant(b=P, servo_period=1e-4, substeps=1):
    """Frictionless, ideal plant parameters around the body ``b``."""
    return pl.plant_params(b, servo_period, substeps, (0,) * 3, (1.0,) * 3, (math.inf,) * 3, (1.0,) * 3,
                           (0.0,) * 3, (0.0,) * 3, 1e-4, 0.0, 0.0)


def transition(state, p, u):
    """One servo period of the plant (the kernel bound to the TAPMP, run by CPython)."""
    run = kernels.build('numpy', {'measure': pl.measure_entry, 'transition': pl.transition_entry},
                        PLATFORM.kernels, 'tapmp_plant')['transition']
    run(state.handle('numpy'), p.handle('numpy'), np.asarray(u, dtype=float), pl.new_drive(3).handle('numpy'))


def compensation(q, qd, xd_ref, xdd_ref, model):
    """u_d of eq. 26 at the pose the encoders ``q`` imply, with the backward difference ``qd``."""
    cs, ref = controller_state(3, 3, PLATFORM.workspace), new_reference_row(3, 3)
    cs.qd[:], ref.xd[:], ref.xdd[:] = qd, xd_ref, xdd_ref
    out = np.zeros(3)
    dyn.dynamics_compensation(model.view, cs.view, np.asarray(q, dtype=float), ref.view, out)
    return out


@pytest.mark.parametrize('model', dyn.MODELS)
@pytest.mark.parametrize('x,xd', STATES[:8])
def test_mass_matrix_is_symmetric_positive_definite(model, x, xd):
    M = inertia(x, body(model))
    np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-14)
    assert np.linalg.eigvalsh(M).min() > 1e-4


def test_paper_value_of_iy_is_77_68_kg_cm2():
    assert P.Iy == pytest.approx(77.68e-4)
    assert CONTROLLER.get('model.Iy').default == pytest.approx(77.68e-4)     # the controller's model by default


@pytest.mark.parametrize('x,xd', STATES[:8])
def test_eq13_as_printed_equals_exact_model_when_m3_equals_m1(x, xd):
    m1 = IDENTIFIED['m1']
    (M13, C13), (Mex, Cex) = (mass_coriolis(x, xd, body(model, m3=m1)) for model in ('eq13', 'exact'))
    np.testing.assert_allclose(M13, Mex, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(C13 @ xd, Cex @ xd, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize('x,xd', STATES)
def test_mdot_minus_2c_is_skew_symmetric(x, xd):
    h = 1e-6
    Mdot = (inertia(x + h * xd) - inertia(x - h * xd)) / (2 * h)
    S = Mdot - 2 * mass_coriolis(x, xd)[1]
    np.testing.assert_allclose(S, -S.T, rtol=0, atol=1e-8)


@pytest.mark.parametrize('model', dyn.MODELS)
@pytest.mark.parametrize('x,xd', STATES[:8])
def test_forward_dynamics_inverts_inverse_dynamics(model, x, xd):
    xdd = rng.normal(0, 1, 3)
    b = body(model)
    M, C = mass_coriolis(x, xd, b)
    u = M @ xdd + C @ xd + gravity(b)                           # inverse dynamics (eq. 11)
    p = plant(b)
    state = pl.new_state(p, x, xd, PLATFORM.workspace)
    state.effort[:] = np.linalg.solve(jac(x).T, u)             # the motor forces of u (eq. 14)
    out = np.zeros(6)
    dyn.derivative(state.view, p.view, state.y, out)           # forward dynamics: the plant's ẏ
    np.testing.assert_array_equal(out[:3], xd)
    np.testing.assert_allclose(out[3:], xdd, rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize('x,xd', STATES[:5])
def test_joint_forces_invert_virtual_work_map(x, xd):
    f = rng.normal(0, 10, 3)
    u = jac(x).T @ f                                             # generalized forces u = Jᵀ u₁ (virtual work)
    K = np.zeros(9)
    kin.jacobian_inverse(math.cos(x[2]), math.sin(x[2]), P.L1, K)
    np.testing.assert_allclose(K.reshape(3, 3).T @ u, f, atol=1e-10)      # u₁ = J⁻ᵀ u (eq. 14)


@pytest.mark.parametrize('q', [np.zeros(3), np.array([4e-3, 1e-3, -2e-3]), np.array([-0.01, 0.02, 0.005])])
def test_gravity_only_loads_z_with_platform_weight(q):
    # with no reference motion the compensation is J⁻ᵀ(x) G alone, G = (0, mp g, 0) at any pose and velocity
    for form in dyn.MODELS:
        model = body(form)
        X, Z, B = kin.forward(*q, model.L1)
        K = np.zeros(9)
        kin.jacobian_inverse(math.cos(B), math.sin(B), model.L1, K)
        got = compensation(q, [1e-3, -2e-3, 5e-4], np.zeros(3), np.zeros(3), model)
        np.testing.assert_array_equal(got, K[3:6] * (model.mp * model.g))       # = J⁻ᵀ (0, mp g, 0)
    # and the plant at rest without motor force accelerates under G only: M ẍ = −G
    x = np.array([0.004, -0.003, 0.02])
    p = plant()
    state = pl.new_state(p, x, np.zeros(3), PLATFORM.workspace)
    out = np.zeros(6)
    dyn.derivative(state.view, p.view, state.y, out)
    np.testing.assert_allclose(inertia(x) @ out[3:], -gravity(), rtol=0, atol=1e-12)


def test_feedforward_at_home_matches_hand_solution_of_eq14():
    # At B = 0, ẋ = 0, ẍ_d = (a, 0, 0): u = (Σm a, mp g, k a), k = 2√3 m1 L1 / 3 (eq 13).
    # Jᵀ f = u at B = 0: f1 + f2 + f3 = uX, (√3/3)(f1 − f3) = uZ, L1 (√3/3)(f1 + f3) = uB.
    a, s3 = 0.7, np.sqrt(3) / 3
    k = 2 * np.sqrt(3) * P.m1 * P.L1 / 3
    uX, uZ, uB = (P.mp + P.m1 + P.m2 + P.m3) * a, P.mp * P.g, k * a
    f13, d13 = uB / (P.L1 * s3), uZ / s3
    f1, f3 = (f13 + d13) / 2, (f13 - d13) / 2
    expected = [f1, uX - f13, f3]
    got = compensation(np.zeros(3), np.zeros(3), np.zeros(3), np.array([a, 0, 0]), body('eq13'))
    np.testing.assert_allclose(got, expected, rtol=1e-13)


def test_unforced_frictionless_plant_conserves_energy_with_gravity():
    p = plant(P, servo_period=1e-4, substeps=1)
    state = pl.new_state(p, np.array([0.0, 0.0, 0.05]), np.array([0.05, 0.1, 0.8]), PLATFORM.workspace)
    e0 = energy(state.y[:3], state.y[3:])
    drift = 0.0
    for _ in range(2000):  # 0.2 s of free motion under gravity, zero motor force
        transition(state, p, np.zeros(3))
        drift = max(drift, abs(energy(state.y[:3], state.y[3:]) - e0))
    assert state.y[1] < -0.03  # it really fell (slower than g: the blocks' inertia couples into Z)
    assert drift / abs(e0) < 1e-10


def test_static_holding_force_keeps_the_platform_still():
    p = plant(P)
    x0 = np.array([0.004, -0.003, 0.02])
    hold = np.linalg.solve(jac(x0).T, gravity())                # u₁ = J⁻ᵀ G (eq. 14)
    state = pl.new_state(p, x0, np.zeros(3), PLATFORM.workspace)
    for _ in range(100):
        transition(state, p, hold)
    np.testing.assert_allclose(state.y[:3], x0, atol=1e-13)
    np.testing.assert_allclose(state.y[3:], 0, atol=1e-12)


@pytest.mark.parametrize('x,xd', STATES[:6])
def test_joint_inertia_gives_the_same_kinetic_energy_in_joint_space(x, xd):
    Mq = command_mass_matrix(P, x)
    qd = jac(x) @ xd
    assert 0.5 * qd @ Mq @ qd == pytest.approx(0.5 * xd @ inertia(x) @ xd, rel=1e-12)
    np.testing.assert_allclose(Mq, Mq.T, atol=1e-12)
