"""The discrete-time check of SPD–TDE's sampled loop (parasync_core.loop: L = Ts, the command delays, the zero-order
hold) against simulated runs on the Par4: it tells a divergence from a neighbouring stable case where 001's eq. 25,
a continuous-time condition, gives the same 0.976 for both."""
import numpy as np
import pytest

from parasync_core import loop
from parasync_core.setups import load_run
from parasync_core.sim import runner

from conftest import CONFIG
from test_engines import overlay

PAR4 = [str(CONFIG / 'par4_sim.yaml'), str(CONFIG / 'par4' / 'case1.yaml'), str(CONFIG / 'laws' / 'spd_tde.yaml')]


def par4(tmp_path, viscous: float, duration: float):
    """Case 1 with SPD–TDE as printed, the drive train's viscous friction ``viscous`` and no Coulomb term (which
    the linearization leaves out)."""
    extra = overlay(tmp_path, f'v{viscous}', {'plant': {'viscous': [viscous] * 4, 'coulomb': [0.0] * 4},
                                              '/**': {'duration': duration}})
    return load_run(PAR4 + [extra])


@pytest.mark.parametrize('viscous,stable', [(2.0, False), (4.0, True)])
def test_the_sampled_loop_predicts_which_damping_diverges(tmp_path, viscous, stable):
    """2 N·m·s/rad: ρ > 1 and the simulated loop diverges (the cabinet's fatal following error trips); 4: ρ < 1 and
    the start transient decays."""
    cfg = par4(tmp_path, viscous, 6.0)
    rho = loop.linearize(cfg).spectral_radius
    assert (rho < 1.0) == stable and abs(rho - 1.0) > 4e-3, rho
    assert cfg.controller.tde_condition == pytest.approx(0.976, abs=5e-4)      # eq. 25: no difference
    ts = runner.run(cfg, 'numba')
    e = np.abs(ts.q_ref - ts.q_meas)
    if stable:
        assert ts.meta['cabinet']['trip'] is None
        assert e[600:].max() < 0.2 * e[:600].max()                       # the last 3 s well below the first 3 s
    else:
        assert ts.meta['cabinet']['trip'] == 'fatal_following_error'


def test_the_configured_time_delay_runs():
    """Case 1 as configured: ρ < 1. Case 2's 2 kg payload puts the linearized loop just beyond 1: the configured run
    stays stable only through the smooth Coulomb term the linearization leaves out (test_par4_cases: healthy).
    The TAPMP's time-delay laws at 10 kHz: stable."""
    assert loop.linearize(load_run(PAR4)).spectral_radius == pytest.approx(0.978, abs=1e-3)
    case2 = loop.linearize(load_run([PAR4[0], str(CONFIG / 'par4' / 'case2.yaml'), PAR4[2]])).spectral_radius
    assert 1.0 < case2 < 1.01
    for law in ('spd_tde', 'sc_tde'):
        cfg = load_run([str(CONFIG / 'tapmp_sim.yaml'), str(CONFIG / 'laws' / f'{law}.yaml')])
        assert loop.linearize(cfg).spectral_radius < 1.0


def test_the_start_seeds_histories_and_leaves_the_loop_alone(tmp_path):
    """A flying start only sets where the histories begin: the linearized loop is the same from rest."""
    rest = load_run(PAR4 + [overlay(tmp_path, 'rest', {'/**': {'start': 'at_rest'}})])
    a, b = loop.linearize(load_run(PAR4)), loop.linearize(rest)
    np.testing.assert_allclose(a.closed_loop, b.closed_loop, rtol=0, atol=1e-9)
