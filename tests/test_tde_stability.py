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

"""The discrete-time check of SPD–TDE's sampled loop (parasync_core.loop: L = Ts, the command delays, the zero-order
hold) against simulated runs of the full nonlinear Par4 (Coulomb friction included unless a test says otherwise).

With the plausible drive train (0.05 N·m·s/rad at the arm) Table 2's SPD–TDE is unstable: at L = Ts the law is a
PID with velocity damping M̄ (K_D* + 1/Ts), which Table 2 makes 0.36 V·s/rad, less than PD's 0.5. The configured
law scales M̄ by s = 8 and K_P*, K_D* by 1/s: M̄ K_P*, M̄ K_D* (and the PID's P and I) stay Table 2's, the damping
grows. s is the smallest whole factor whose sampled loop has ρ ≤ 0.99 with and without the 2 kg payload."""
import numpy as np
import pytest

from parasync_core import loop
from parasync_core.setups import load_run
from parasync_core.sim import runner

from conftest import CONFIG
from test_engines import overlay

PAR4 = [str(CONFIG / 'par4_sim.yaml'), str(CONFIG / 'par4' / 'case1.yaml'), str(CONFIG / 'laws' / 'spd_tde.yaml')]
PRINTED = str(CONFIG / 'par4' / 'spd_tde_printed.yaml')
TABLE_2 = {'kp_star': [4200.0, 4200.0, 4150.0, 4100.0], 'kd_star': [400.0, 400.0, 395.0, 390.0], 'M_bar': [0.0006] * 4}
#: the criterion: every mode of the sampled loop decays by ≥ 1 % per tick
RHO_MAX = 0.99


def case(name: str) -> list[str]:
    return [PAR4[0], str(CONFIG / 'par4' / f'{name}.yaml'), PAR4[2]]


def scaled(tmp_path, s: float) -> str:
    """Table 2 with M̄ × s, K_P* and K_D* ÷ s."""
    g = {k: [v * s if k == 'M_bar' else v / s for v in vs] for k, vs in TABLE_2.items()}
    return overlay(tmp_path, f's{s}', {'controller': {'gains': {'spd_tde': g}}})


def short(tmp_path, seconds: float, coulomb: bool = True) -> str:
    plant = {} if coulomb else {'coulomb': [0.0] * 4}
    return overlay(tmp_path, f'short{seconds}{coulomb}', {'/**': {'duration': seconds}, 'plant': plant})


def test_the_configured_law_is_table_2_scaled_by_8():
    """M̄ K_P* and M̄ K_D* are Table 2's; M̄ is 8 × 0.0006."""
    v = load_run(PAR4).controller.values
    np.testing.assert_allclose(np.multiply(v['M_bar'], v['kp_star']), np.multiply(TABLE_2['M_bar'], TABLE_2['kp_star']))
    np.testing.assert_allclose(np.multiply(v['M_bar'], v['kd_star']), np.multiply(TABLE_2['M_bar'], TABLE_2['kd_star']))
    np.testing.assert_allclose(v['M_bar'], 8 * np.array(TABLE_2['M_bar']))


@pytest.mark.parametrize('name', ['case1', 'case2'])
def test_table_2_as_printed_is_unstable_and_diverges(tmp_path, name):
    """ρ > 1 on the nominal robot and with the payload (eq. 25 holds all the same); the simulated 2 kg case trips
    the cabinet's fatal following error, the nominal one does without its Coulomb term (with it, the smooth sign's
    slope at low speed holds a 10 Hz limit cycle)."""
    cfg = load_run(case(name) + [PRINTED])
    assert loop.linearize(cfg).spectral_radius > 1.03
    assert cfg.controller.tde_condition < 1.0
    ts = runner.run(load_run(case(name) + [PRINTED, short(tmp_path, 6.0, coulomb=name == 'case2')]), 'numba')
    assert ts.meta['cabinet']['trip'] == 'fatal_following_error'


def test_the_criterion_picks_8(tmp_path):
    """s = 7 leaves the 2 kg case above ρ = 0.99, s = 8 brings both cases below it."""
    rho = {(s, name): loop.linearize(load_run(case(name) + [scaled(tmp_path, s)])).spectral_radius
           for s in (7, 8) for name in ('case1', 'case2')}
    assert rho[7, 'case2'] > RHO_MAX > max(rho[8, 'case1'], rho[8, 'case2']), rho
    assert load_run(PAR4).controller.values['M_bar'] == load_run(case('case1') + [scaled(tmp_path, 8)]).controller.values['M_bar']


@pytest.mark.parametrize('name', ['case1', 'case2', 'case3'])
def test_the_configured_law_is_stable_on_every_case_even_without_coulomb(tmp_path, name):
    """ρ < 0.99, and the simulated run started at rest (a large start transient), Coulomb term off, settles: no trip,
    the last 2 s of 6 s below a tenth of the first 2 s."""
    cfg = load_run(case(name))
    assert loop.linearize(cfg).spectral_radius < RHO_MAX
    rest = overlay(tmp_path, 'rest', {'/**': {'start': 'at_rest'}})
    ts = runner.run(load_run(case(name) + [short(tmp_path, 6.0, coulomb=False), rest]), 'numba')
    e = np.abs(ts.q_ref - ts.q_meas)
    assert ts.meta['cabinet']['trip'] is None
    assert e[800:].max() < 0.1 * e[:400].max(), (e[800:].max(), e[:400].max())


def test_the_tapmp_time_delay_laws_are_stable():
    for law in ('spd_tde', 'sc_tde'):
        cfg = load_run([str(CONFIG / 'tapmp_sim.yaml'), str(CONFIG / 'laws' / f'{law}.yaml')])
        assert loop.linearize(cfg).spectral_radius < 1.0


def test_the_start_seeds_histories_and_leaves_the_loop_alone(tmp_path):
    """A flying start only sets where the histories begin: the linearized loop is the same from rest."""
    rest = load_run(PAR4 + [overlay(tmp_path, 'rest', {'/**': {'start': 'at_rest'}})])
    a, b = loop.linearize(load_run(PAR4)), loop.linearize(rest)
    np.testing.assert_allclose(a.closed_loop, b.closed_loop, rtol=0, atol=1e-9)
