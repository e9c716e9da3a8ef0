"""Par4 dynamics (eq. 9 form, Delta-style model) and the STM32/MR-JE cabinet profile of the plant."""
import dataclasses

import numpy as np

from parasync_core.integrators import rk4
from parasync_core.par4 import dynamics as dyn
from parasync_core.par4 import kinematics as kin
from parasync_core.par4 import plant as pp
from parasync_core.plant import Drive
from parasync_core import plant as pl

G, B, DR = kin.Par4Geometry(), dyn.Par4Body(), dyn.Drive()
P0 = np.array([0.04, -0.02, -0.5, 0.1])
PD0 = np.array([0.2, -0.1, 0.05, 1.0])


def unforced(body, P, Pd, h, steps):
    f = lambda y: np.concatenate([y[4:], dyn.accel(y[:4], y[4:], np.zeros(4), body, DR, G)])  # noqa: E731
    return rk4(f, np.concatenate([P, Pd]), h, steps)


def test_unforced_frictionless_motion_conserves_energy():
    for body, steps in ((B, 100), (dataclasses.replace(B, g=0.0), 400)):   # falling for 0.1 s; coasting 0.4 s
        e0 = dyn.energy(P0, PD0, body, DR, G)
        y = unforced(body, P0, PD0, 1e-3, steps)
        assert np.max(np.abs(y[:4] - P0)) > 0.01          # it really moved
        assert abs(dyn.energy(y[:4], y[4:], body, DR, G) - e0) < 1e-9 * max(1.0, abs(e0))


def test_joint_mass_matrix_is_the_kinetic_energy_and_positive_definite():
    M = dyn.joint_mass_matrix(P0, B, DR, G)
    qd = kin.inverse_jacobian(P0, G) @ PD0
    T = dyn.energy(P0, PD0, dataclasses.replace(B, g=0.0), DR, G)
    np.testing.assert_allclose(0.5 * qd @ M @ qd, T, rtol=1e-12)
    np.testing.assert_allclose(M, M.T, atol=1e-15)
    assert np.all(np.linalg.eigvalsh(M) > 0)


def test_task_space_accel_satisfies_the_joint_space_balance():
    """I q̈ + G_q + Jᵀ (D P̈ + G_D) = τ (virtual work), with q̈ = K P̈ + κ."""
    tau = np.array([0.5, -1.0, 2.0, 0.3])
    Pdd = dyn.accel(P0, PD0, tau, B, DR, G)
    q, K, _, kappa = kin.motion_terms(P0, PD0, G)
    qdd = K @ Pdd + kappa
    GD = np.array([0.0, 0.0, B.platform_mass * B.g, 0.0])
    lhs = dyn.joint_inertia(B, DR, G) * qdd + dyn.joint_gravity(q, B, G) + kin.jacobian(P0, G).T @ (
        dyn.plate_matrix(B) @ Pdd + GD)
    np.testing.assert_allclose(lhs, tau, atol=1e-12)


def test_gravity_holding_torque_keeps_the_robot_still():
    P = np.array([0.0, -0.04, -0.5, 0.0])
    q = kin.inverse(P, G)
    hold = dyn.joint_gravity(q, B, G) + kin.jacobian(P, G).T @ [0, 0, B.platform_mass * B.g, 0]
    np.testing.assert_allclose(dyn.accel(P, np.zeros(4), hold, B, DR, G), 0.0, atol=1e-12)
    np.testing.assert_allclose(hold, hold[0])           # the symmetric centre: the same torque on every arm
    assert hold[0] < 0                                  # lifting (q > 0 points down)


def test_drive_converts_volts_to_arm_torque_and_counts_to_radians():
    np.testing.assert_allclose(DR.arm_torque(np.array([1.0, -2.0, 8.0, 20.0])),
                               [25 * 0.475, -25 * 0.95, 25 * 3.8, 25 * 3.8])      # ±8 V = 3.8 N·m at the motor
    assert DR.rad_per_count == 2 * np.pi / (16000 * 25)
    assert np.isclose(DR.reflected_inertia, 625 * (0.371e-4 + 0.06e-4))


def test_encoder_reads_whole_motor_counts_through_the_gear():
    p = pp.Par4PlantParams()
    q = pl.measure(pl.initial_state(p, P0), np.random.default_rng(0), p)
    counts = q / p.drive.rad_per_count
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)
    assert np.max(np.abs(q - kin.inverse(P0, G))) <= 0.5 * p.drive.rad_per_count + 1e-15


def test_can_link_delays_only_the_slave_board_joints():
    p = pp.Par4PlantParams(command_delay=(0, 0, 1, 1))
    s = pl.initial_state(p, P0)
    applied = []
    for k in range(3):
        s = pl.transition(s, np.full(4, float(k + 1)), p)
        applied.append(s.applied / DR.arm_torque_per_volt)
    np.testing.assert_allclose(applied, [[1, 1, 0, 0], [2, 2, 1, 1], [3, 3, 2, 2]])


def test_efficiency_from_the_cabinet_scales_the_torque_it_produces():
    p = pp.Par4PlantParams()
    s = pl.initial_state(p, P0)
    alpha = np.array([0.85, 0.75, 0.8, 1.0])
    a = pl.transition(s, np.ones(4), p, Drive(efficiency=alpha))
    np.testing.assert_allclose(a.applied, alpha * DR.arm_torque_per_volt)
    b = pl.transition(s, alpha, p)          # the same torques commanded directly: the same motion
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-15)


def test_drive_train_friction_dissipates_and_a_diverged_state_stays_nan():
    p = pp.Par4PlantParams(viscous=(4.0,) * 4, coulomb=(1.0,) * 4, body=dataclasses.replace(B, g=0.0))
    s = pl.initial_state(p, P0, PD0)
    e0 = dyn.energy(s.x, s.xd, p.body, DR, G)
    for _ in range(40):
        s = pl.transition(s, np.zeros(4), p)
    assert dyn.energy(s.x, s.xd, p.body, DR, G) < 0.5 * e0
    lost = dataclasses.replace(s, x=np.full(4, np.nan))
    after = pl.transition(lost, np.zeros(4), p)
    assert after.k == lost.k + 1 and np.isnan(after.x).all()
    assert np.isnan(pl.measure(after, np.random.default_rng(0), p)).all()
