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

"""Par4 dynamics (eq. 9 form, Delta-style model), the dynamics compensation and the STM32/MR-JE cabinet profile of
the plant — and the same numbers from both engines (the kernels run by CPython and compiled by numba)."""
import numpy as np
import pytest

from parasync_core import kernels
from parasync_core.control.compensation import tde_condition
from parasync_core.control.controller import new_reference_row
from parasync_core.control.controller import new_state as controller_state
from parasync_core.kernels import kernel
from parasync_core.params.reader import load_param_files
from parasync_core.platforms.par4 import PLATFORM
from parasync_core.platforms.par4 import dynamics as dyn
from parasync_core.platforms.par4 import kinematics as kin
from parasync_core.setups import load_run, plant_from
from parasync_core.sim import plant as pl
from parasync_core.sim.actuation import amplifier
from parasync_core.sim.integrators import rk4
from parasync_core.sim.slots import derivative, dynamics_compensation
from parasync_core.structs import Struct

from conftest import CONFIG

GEOMETRY = kin.geometry()
G = GEOMETRY.view
DR = dyn.drive_train()
P0 = np.array([0.04, -0.02, -0.5, 0.1])
PD0 = np.array([0.2, -0.1, 0.05, 1.0])
N = 4
#: the generic kernels bound to the Par4's (CPython), and the Par4's own slot implementations
ENGINE = {**kernels.build('numpy', {'rk4': rk4, 'measure': pl.measure, 'transition': pl.transition},
                          PLATFORM.kernels, 'test_cpython'),
          'derivative': dyn.derivative, 'compensation': dyn.dynamics_compensation}


def rig(**body):
    return dyn.model(GEOMETRY, dyn.body(**body), DR)


def plant(model=None, delay=(0, 0, 0, 0), viscous=0.0, coulomb=0.0, substeps=2):
    """Plant parameters of the rig ``model`` with the drive train's conversions (as params.plant_body gives)."""
    m = rig() if model is None else model
    d = m.view.drive
    return pl.plant_params(m, 0.005, substeps, delay, [d.torque_per_volt] * N, [d.torque_limit] * N,
                           [dyn.torque_ratio(d)] * N, [viscous] * N, [coulomb] * N, 0.05, dyn.lsb(d), 0.0)


def state(p, P=P0, Pd=np.zeros(4)):
    return pl.new_state(p, P, Pd, dyn.WORKSPACE)


def accel(m, P, Pd, tau, damping=np.zeros(4)):
    """P̈ of the rig ``m`` (frictionless plant) under arm torques ``tau``."""
    p = plant(m)
    s = state(p, P, Pd)
    s.effort[:] = tau
    s.damping[:] = damping
    out = np.zeros(8)
    ENGINE['derivative'](s.view, p.view, s.y, out)
    np.testing.assert_array_equal(out[:4], Pd)
    return out[4:]


def unforced(m, P, Pd, h, steps):
    p = plant(m)
    s = state(p, P, Pd)
    ENGINE['rk4'](s.view, p.view, steps, h)
    return s.y.copy()


def transition(p, s, u, drive=None):
    ENGINE['transition'](s.view, p.view, np.asarray(u, dtype=float), (pl.new_drive(N) if drive is None else drive).view)


def test_unforced_frictionless_motion_conserves_energy():
    for m, steps in ((rig(), 100), (rig(g=0.0), 400)):       # falling for 0.1 s; coasting 0.4 s
        e0 = dyn.energy(m, P0, PD0)
        y = unforced(m, P0, PD0, 1e-3, steps)
        assert np.max(np.abs(y[:4] - P0)) > 0.01          # it really moved
        assert abs(dyn.energy(m, y[:4], y[4:]) - e0) < 1e-9 * max(1.0, abs(e0))


def test_joint_mass_matrix_is_the_kinetic_energy_and_positive_definite():
    M = dyn.joint_mass_matrix(rig(), P0)
    q, A, b, K, qd, kappa = dyn._terms(rig(), P0, PD0)
    T = dyn.energy(rig(g=0.0), P0, PD0)
    np.testing.assert_allclose(0.5 * qd @ M @ qd, T, rtol=1e-12)
    np.testing.assert_allclose(M, M.T, atol=1e-15)
    assert np.all(np.linalg.eigvalsh(M) > 0)
    np.testing.assert_array_equal(dyn.command_mass_matrix(rig(), P0), M / (0.94 * 25 * 0.475))   # V·s²/rad


def lagrangian(m, P, Pd):
    """L = T − V from the model's energy (T + V): V = energy at rest, T = the rest."""
    V = dyn.energy(m, P, np.zeros(4))
    return dyn.energy(m, P, Pd) - 2.0 * V


def momentum(m, P, Pd, eps=1e-3):
    """∂L/∂Ṗ by central differences (exact up to rounding: L is quadratic in Ṗ)."""
    e = np.eye(4) * eps
    return np.array([(lagrangian(m, P, Pd + e[j]) - lagrangian(m, P, Pd - e[j])) / (2 * eps) for j in range(4)])


def test_task_space_accel_satisfies_lagranges_equations_by_finite_differences():
    """d/dt ∂L/∂Ṗ − ∂L/∂P = Kᵀ τ (τ·q̇ = (Kᵀτ)·Ṗ) with the simulated P̈: the two-bar plate's D(θ), its m_B h θ̇²
    term, the arms' I κ and gravity, all against finite differences of the Lagrangian (θ = 0.1, θ̇ = 1)."""
    m = rig()
    tau = np.array([0.5, -1.0, 2.0, 0.3])
    Pdd = accel(m, P0, PD0, tau)
    h = 1e-5
    dp = (momentum(m, P0 + h * PD0, PD0 + h * Pdd) - momentum(m, P0 - h * PD0, PD0 - h * Pdd)) / (2 * h)
    e = np.eye(4) * 1e-6
    dL = np.array([(lagrangian(m, P0 + e[j], PD0) - lagrangian(m, P0 - e[j], PD0)) / 2e-6 for j in range(4)])
    _, _, _, K, _, _ = dyn._terms(m, P0, PD0)
    np.testing.assert_allclose(dp - dL, K.T @ tau, rtol=1e-6, atol=1e-6)


def test_the_two_bars_couple_theta_with_the_plane_by_m_b_h():
    """D(θ)'s off-diagonal is m_B h (−cos θ, −sin θ), its θθ entry I_θ + m_B h², with m_B = 0.4 of the plate and
    the two forearm ends of arms 1–2."""
    m = rig()
    bd = m.view.body
    mB = 0.4 * 0.8 + 2 * 0.5 * 0.2
    assert dyn.bar_b_mass(bd) == pytest.approx(mB)
    D = dyn.plate_matrix(m, P0)
    h = 0.08
    np.testing.assert_allclose(D[:3, 3], mB * h * np.array([-np.cos(0.1), -np.sin(0.1), 0.0]), rtol=1e-14)
    np.testing.assert_allclose(D, D.T, rtol=0, atol=0)
    assert D[3, 3] == pytest.approx(1e-3 + mB * h * h)
    np.testing.assert_allclose(np.diag(D)[:3], dyn.platform_mass(bd))


def test_gravity_holding_torque_keeps_the_robot_still():
    m = rig()
    P = np.array([0.0, -0.04, -0.5, 0.0])
    q, A, b, _, _, _ = dyn._terms(m, P)
    J = -np.linalg.solve(A, np.diag(b))
    b_ = m.view.body
    hold = -dyn.gravity_moment(m.view) * np.cos(q) + J.T @ [0, 0, dyn.platform_mass(b_) * b_.g, 0]   # at rest: c_D = 0
    np.testing.assert_allclose(accel(m, P, np.zeros(4), hold), 0.0, atol=1e-12)
    np.testing.assert_allclose(hold, hold[0])           # the symmetric centre: the same torque on every arm
    assert hold[0] < 0                                  # lifting (q > 0 points down)


def test_braking_damping_is_joint_damping():
    """The cabinet's braking damping d acts as −d q̇ at the joints: the same P̈ as the torque −d q̇ applied."""
    m = rig()
    _, _, _, _, qd, _ = dyn._terms(m, P0, PD0)
    d = np.array([20.0, 10.0, 5.0, 1.0])
    np.testing.assert_allclose(accel(m, P0, PD0, np.zeros(4), damping=d), accel(m, P0, PD0, -d * qd),
                               rtol=1e-12, atol=1e-12)


def test_drive_converts_volts_to_arm_torque_and_counts_to_radians():
    setup = plant_from(load_param_files([CONFIG / 'par4_sim.yaml'])['plant'])
    p = setup.params.view
    torque = [amplifier(u, i, p) for i, u in enumerate([1.0, -2.0, 8.0, 20.0])]
    eta_n = 0.94 * 25                                  # τ = η n τ_m
    np.testing.assert_allclose(torque, [eta_n * 0.475, -eta_n * 0.95, eta_n * 3.8, eta_n * 3.8])   # ±8 V = 3.8 N·m
    assert p.lsb == 2 * np.pi / (16000 * 25)
    assert np.isclose(dyn.reflected_inertia(p.body.drive), 625 * (0.371e-4 + 0.06e-4))
    np.testing.assert_allclose(setup.effort_limit, [0.94 * 25 * 3.8] * 4)
    np.testing.assert_array_equal(p.viscous, [625 * 8e-5] * 4)        # the drive train's friction, at the arm
    np.testing.assert_array_equal(p.coulomb, [25 * 0.04] * 4)


def test_encoder_reads_whole_motor_counts_through_the_gear():
    p = plant()
    s = state(p)
    q = np.zeros(4)
    ENGINE['measure'](s.view, p.view, np.zeros(4), q)
    counts = q / p.lsb
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)
    ik = np.zeros(4)
    kin.inverse(P0, G, ik)
    assert np.max(np.abs(q - ik)) <= 0.5 * p.lsb + 1e-15


def test_can_link_delays_only_the_slave_board_joints():
    p = plant(delay=(0, 0, 1, 1))
    s = state(p)
    applied = []
    for k in range(3):
        transition(p, s, np.full(4, float(k + 1)))
        applied.append(s.applied / dyn.arm_torque_per_volt(DR.view))
    np.testing.assert_allclose(applied, [[1, 1, 0, 0], [2, 2, 1, 1], [3, 3, 2, 2]])


def test_efficiency_from_the_cabinet_scales_the_torque_it_produces():
    p = plant()
    a, b = state(p), state(p)
    alpha = np.array([0.85, 0.75, 0.8, 1.0])
    drive = pl.new_drive(N)
    drive.efficiency[:] = alpha
    transition(p, a, np.ones(4), drive)
    np.testing.assert_allclose(a.applied, alpha * dyn.arm_torque_per_volt(DR.view))
    transition(p, b, alpha)                    # the same torques commanded directly: the same motion
    np.testing.assert_allclose(a.y, b.y, rtol=0, atol=1e-15)


def test_drive_train_friction_dissipates_and_a_diverged_state_stays_nan():
    p = plant(rig(g=0.0), viscous=4.0, coulomb=1.0)
    s = state(p, P0, PD0)
    m = p.view.body
    e0 = dyn.energy(m, s.y[:4], s.y[4:])
    for _ in range(40):
        transition(p, s, np.zeros(4))
    assert dyn.energy(m, s.y[:4], s.y[4:]) < 0.5 * e0
    s.y[:] = np.nan
    k = s.counters[1]
    transition(p, s, np.zeros(4))
    assert s.counters[1] == k + 1 and np.isnan(s.y).all()
    q = np.zeros(4)
    ENGINE['measure'](s.view, p.view, np.zeros(4), q)
    assert np.isnan(q).all()


# --- the dynamics compensation ----------------------------------------------------------------------------

def compensate(model, q, x, xd, xdd, cs=None):
    """out of the dynamics_compensation slot [V] and the controller state after it."""
    cs = controller_state(N, 4, dyn.WORKSPACE) if cs is None else cs
    row = new_reference_row(N, 4)
    row.x[:], row.xd[:], row.xdd[:] = x, xd, xdd
    out = np.zeros(4)
    ENGINE['compensation'](model.view, cs.view, np.asarray(q, dtype=float), row.view, out)
    return out, cs


def test_compensation_at_the_true_pose_produces_the_desired_acceleration():
    """With the true model, exact encoders and the true velocity, τ_d = n k_V u_d gives P̈ = P̈_d."""
    m = rig(payload=0.5)
    Pdd = np.array([1.0, -2.0, 0.5, 3.0])
    q = np.zeros(4)
    kin.inverse(P0, G, q)
    u, cs = compensate(m, q, P0 + 1e-3, PD0, Pdd)        # FK from a reference pose 1 mm / 1 mrad off
    np.testing.assert_allclose(cs.pose, P0, rtol=0, atol=1e-12)
    assert cs.counters[1] == 1                           # the warm start is valid
    tau = u * dyn.arm_torque_per_volt(DR.view)
    np.testing.assert_allclose(accel(m, P0, PD0, tau), Pdd, rtol=1e-10, atol=1e-10)


def test_compensation_warm_start_and_unreachable_readings():
    m = rig()
    q = np.zeros(4)
    kin.inverse(P0, G, q)
    u1, cs = compensate(m, q, P0, PD0, np.zeros(4))
    u2, cs = compensate(m, q, np.full(4, np.nan), PD0, np.zeros(4), cs)   # warm start: ref.x not read
    np.testing.assert_array_equal(u1, u2)
    u3, cs = compensate(m, np.full(4, np.nan), P0, PD0, np.zeros(4), cs)
    assert np.isnan(u3).all() and cs.counters[1] == 0    # no pose: NaN, and the warm start is dropped
    u4, cs = compensate(m, q, P0, PD0, np.zeros(4), cs)  # … so the next tick starts from ref.x again
    np.testing.assert_allclose(u4, u1, rtol=1e-12)


def test_tde_condition_of_the_configured_model_is_below_one():
    """001 eq. 25 with the configured M̄ and the nominal model of par4_sim.yaml (README: 0.77)."""
    cfg = load_run([CONFIG / 'par4_sim.yaml', CONFIG / 'laws' / 'spd_tde.yaml'])
    assert 0.75 < cfg.controller.tde_condition < 0.8
    worst = max(tde_condition(PLATFORM.command_mass_matrix(cfg.controller.model, x), [0.0048] * 4)
                for x in PLATFORM.check_poses(cfg.plant.trajectory))
    assert worst == cfg.controller.tde_condition


# --- both engines give the same numbers ------------------------------------------------------------------------

@kernel
def derivative_rows(ps, p, Y, E, D, OUT):
    for k in range(Y.shape[0]):
        for i in range(4):
            ps[0].effort[i] = E[k, i]
            ps[0].damping[i] = D[k, i]
        derivative(ps[0], p[0], Y[k], OUT[k])


@kernel
def compensation_rows(model, cs, Qm, X, XD, XDD, row, OUT):
    c, r = cs[0], row[0]
    for k in range(Qm.shape[0]):
        c.counters[1] = 0
        for j in range(4):
            r.x[j] = X[k, j]
            r.xd[j] = XD[k, j]
            r.xdd[j] = XDD[k, j]
        dynamics_compensation(model[0], c, Qm[k], r, OUT[k])


def both(name, *args):
    """Kernel ``name`` run by each engine on its own copy of ``args`` (structs by their handles)."""
    pytest.importorskip('numba')
    entries = {'derivative_rows': derivative_rows, 'compensation_rows': compensation_rows}
    out = {}
    for engine in kernels.ENGINES:
        k = kernels.build(engine, entries, PLATFORM.kernels, 'test')
        mine = [a.copy().handle(engine) if isinstance(a, Struct) else a.copy() for a in args]
        k[name](*mine)
        out[engine] = mine
    return out


def random_states(n=200, seed=8):
    rng = np.random.default_rng(seed)
    P = np.array([0.0, -0.04, -0.5, 0.0]) + rng.uniform(-1, 1, (n, 4)) * [0.12, 0.12, 0.05, 0.4]
    Pd = rng.normal(0, 1, (n, 4)) * [0.3, 0.3, 0.1, 1.0]
    Pdd = rng.normal(0, 1, (n, 4)) * [2.0, 2.0, 1.0, 5.0]
    P[::41] = np.nan                                    # diverged states: NaN in both
    return rng, P, Pd, Pdd


def test_engines_agree_bit_for_bit_on_derivative_and_compensation():
    rng, P, Pd, Pdd = random_states()
    m = rig(arm_mass=0.7, arm_inertia=8e-3, forearm_mass=0.2, plate_mass=0.8, payload=2.0)
    p = plant(m, viscous=6.0, coulomb=1.0)
    tau = rng.normal(0, 5, P.shape)
    damping = np.where(rng.uniform(size=(len(P), 1)) < 0.3, 20.0, 0.0) * np.ones(P.shape)
    out = both('derivative_rows', state(p), p, np.hstack([P, Pd]), tau, damping, np.zeros((len(P), 8)))
    np.testing.assert_array_equal(out['numba'][5], out['numpy'][5])
    finite = np.isfinite(P).all(axis=1)
    assert np.isfinite(out['numpy'][5][finite]).all() and np.isnan(out['numpy'][5][~finite, 4:]).all()

    Q = np.array([np.full(4, np.nan) if np.isnan(x).any() else _ik(x) for x in P]) + rng.normal(0, 1e-4, P.shape)
    out = both('compensation_rows', m, controller_state(N, 4, dyn.WORKSPACE), Q,
               np.where(np.isfinite(P), P, 0.0) + rng.normal(0, 1e-3, P.shape), Pd, Pdd, new_reference_row(N, 4),
               np.zeros(P.shape))
    np.testing.assert_array_equal(out['numba'][7], out['numpy'][7])
    assert np.isfinite(out['numpy'][7][finite]).all() and np.isnan(out['numpy'][7][~finite]).all()


def _ik(x):
    q = np.zeros(4)
    kin.inverse(x, G, q)
    return q
