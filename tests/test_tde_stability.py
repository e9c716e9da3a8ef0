"""The discrete-time check of the sampled time-delay loop (control/stability.py): its parts by hand, and its verdict
against simulated runs — a divergence it predicts and a neighbouring stable case — where eq. 25 sees no difference."""
import math

import numpy as np
import pytest

from parasync_core.control import stability as st
from parasync_core.setups import load_run
from parasync_core.sim import runner

from conftest import CONFIG
from test_engines import overlay

PAR4 = [str(CONFIG / 'par4_sim.yaml'), str(CONFIG / 'par4' / 'case1.yaml'), str(CONFIG / 'laws' / 'spd_tde.yaml')]


def test_zoh_is_the_exact_discretization_of_a_damped_mass():
    """m q̈ + c q̇ = τ held: q̇(Ts) = e^(−aTs) q̇0 + (1 − e^(−aTs)) τ / c, q(Ts) = q0 + (1 − e^(−aTs))/a q̇0 +
    (Ts − (1 − e^(−aTs))/a) τ / c with a = c/m; c = 0 is the double integrator."""
    m, c, ts = 2.0, 3.0, 0.1
    a, E = c / m, math.exp(-0.15)
    phi, gamma = st.zoh(np.array([[m]]), [c], ts)
    np.testing.assert_allclose(phi, [[1.0, (1 - E) / a], [0.0, E]], rtol=1e-13)
    np.testing.assert_allclose(gamma[:, 0], [(ts - (1 - E) / a) / c, (1 - E) / c], rtol=1e-12)
    phi0, gamma0 = st.zoh(np.array([[m]]), [0.0], ts)
    np.testing.assert_allclose(phi0, [[1.0, ts], [0.0, 1.0]], rtol=1e-14)
    np.testing.assert_allclose(gamma0[:, 0], [ts * ts / (2 * m), ts / m], rtol=1e-14)


def test_the_loop_matrix_is_the_law_and_the_plant_tick_by_tick():
    """One joint, d = 0: A z_k = z_(k+1) for z = (q, q̇, q_(k−1), q_(k−2), τ_(k−1)), with τ_k of 001 eq. 19–22."""
    m, c, ts, Mb, kp, kd = 0.8, 0.5, 0.005, 0.6, 2.5, 0.24
    A = st.tde_loop(np.array([[m]]), [c], ts, [0], [Mb], np.array([[kp]]), np.array([[kd]]))
    q, v, q1, q2, t1 = 1e-3, -2e-2, 2e-3, 2.5e-3, 0.3
    tau = -kp * q - kd * (q - q1) / ts - Mb * (q - 2 * q1 + q2) / ts ** 2 + t1
    phi, gamma = st.zoh(np.array([[m]]), [c], ts)
    qv = phi @ [q, v] + gamma[:, 0] * tau
    np.testing.assert_allclose(A @ [q, v, q1, q2, t1], [qv[0], qv[1], q, q1, tau], rtol=1e-12)
    # with a command delay of 2 the amplifier applies τ_(k−2): the state carries τ_(k−1), τ_(k−2)
    A2 = st.tde_loop(np.array([[m]]), [c], ts, [2], [Mb], np.array([[kp]]), np.array([[kd]]))
    t2 = -0.1
    qv2 = phi @ [q, v] + gamma[:, 0] * t2
    np.testing.assert_allclose(A2 @ [q, v, q1, q2, t1, t2], [qv2[0], qv2[1], q, q1, tau, t1], rtol=1e-12)


def test_feedback_matrices_of_spd_tde_are_mbar_gains_times_the_cross_coupling():
    cfg = load_run(PAR4)
    Kp, Kd = st.feedback_matrices(cfg.controller.law, cfg.controller.gains)
    T, _ = st.ring(4)
    S = np.eye(4) + 0.15 * T                                             # E = (I + β*T) e, 001 eq. 13
    np.testing.assert_allclose(Kp, np.diag(0.0006 * np.array([4200, 4200, 4150, 4100.0])) @ S, rtol=1e-14)
    np.testing.assert_allclose(Kd, np.diag(0.0006 * np.array([400, 400, 395, 390.0])) @ S, rtol=1e-14)


def par4(tmp_path, viscous: float, duration: float):
    """Case 1 with SPD–TDE as printed, the drive train's viscous friction ``viscous`` and no Coulomb term (which
    the linear check leaves out)."""
    extra = overlay(tmp_path, f'v{viscous}', {'plant': {'viscous': [viscous] * 4, 'coulomb': [0.0] * 4},
                                              '/**': {'duration': duration}})
    cfg = load_run(PAR4 + [extra])
    return cfg, runner.run(cfg, 'numba')


@pytest.mark.parametrize('viscous,stable', [(2.0, False), (4.0, True)])
def test_the_check_predicts_which_damping_diverges(tmp_path, viscous, stable):
    """2 N·m·s/rad: ρ > 1 and the simulated loop diverges (the cabinet's fatal following error trips); 4: ρ < 1 and
    the start transient decays. Eq. 25 is the same 0.976 for both: it does not see the sampled loop."""
    cfg, ts = par4(tmp_path, viscous, 6.0)
    assert (cfg.tde_radius < 1.0) == stable, cfg.tde_radius
    assert cfg.controller.tde_condition == pytest.approx(0.976, abs=5e-4)
    e = np.abs(ts.q_ref - ts.q_meas)
    if stable:
        assert ts.meta['cabinet']['trip'] is None
        assert e[600:].max() < 0.2 * e[:600].max()                       # the last 3 s well below the first 3 s
    else:
        assert ts.meta['cabinet']['trip'] == 'fatal_following_error'


def test_the_configured_runs():
    """Case 1 as configured is stable (ρ < 1); case 2's payload puts the linear loop just beyond 1 — the smooth
    Coulomb term keeps the simulated run stable (README 'Hazard'); the TAPMP's time-delay laws are stable at 10 kHz."""
    assert load_run(PAR4).tde_radius == pytest.approx(0.9797, abs=1e-4)
    case2 = load_run([PAR4[0], str(CONFIG / 'par4' / 'case2.yaml'), PAR4[2]])
    assert 1.0 < case2.tde_radius < 1.01
    for law in ('spd_tde', 'sc_tde'):
        assert load_run([str(CONFIG / 'tapmp_sim.yaml'), str(CONFIG / 'laws' / f'{law}.yaml')]).tde_radius < 1.0
    assert load_run([str(CONFIG / 'tapmp_sim.yaml'), str(CONFIG / 'laws' / 'sc_dc.yaml')]).tde_radius is None
