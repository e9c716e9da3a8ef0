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

"""One law, one registry entry: everything that lists laws reads ``parasync_core.control.laws.LAWS``, and a law
built from existing parts is one entry plus its gains in a parameter file.

The new law here — tracking errors, PD feedback, time-delay estimation (SPD–TDE without its cross-coupling) —
is added the way README's "Adding a law" says: one :class:`~parasync_core.control.laws.Law` in the registry and
its gains in an overlay, and then it is validated, declared, run by both engines and reported like any other.
"""
import numpy as np
import pytest

from parasync_core.control import compensation as comp
from parasync_core.control import errors as err
from parasync_core.control import feedback as fb
from parasync_core.control.laws import LAWS, Gain, Law
from parasync_core.params.reader import ConfigError
from parasync_core.setups import declarations, load_run
from parasync_core.sim import runner

from conftest import CONFIG

PD_TDE = Law('pd_tde', 'PD–TDE', 'test: 001 eq. 19–22 with β* = 0',
             (Gain('kp_star', '1/s²', 'K_P*'), Gain('kd_star', '1/s', 'K_D*'), Gain('M_bar', 'u·s²/q', 'M̄')),
             'tracking', 'pd', 'time_delay',
             lambda g: (err.tracking_gains(),
                        fb.pd_gains([m * k for m, k in zip(g['M_bar'], g['kp_star'])],
                                    [m * k for m, k in zip(g['M_bar'], g['kd_star'])]),
                        comp.time_delay_gains(g['M_bar'])))
GAINS = """
/**: {ros__parameters: {duration: 0.05}}
controller:
  ros__parameters:
    law: pd_tde
    gains: {pd_tde: {kp_star: [2666.7, 2666.7, 2950.0], kd_star: [50.0, 52.83, 36.17], M_bar: [3.0, 3.0, 3.0]}}
"""


@pytest.fixture
def pd_tde(monkeypatch, tmp_path):
    monkeypatch.setitem(LAWS, PD_TDE.name, PD_TDE)
    path = tmp_path / 'pd_tde.yaml'
    path.write_text(GAINS)
    return [str(CONFIG / 'tapmp_sim.yaml'), str(path)]


def test_a_law_from_existing_parts_is_one_entry_plus_its_gains(pd_tde):
    cfg = load_run(pd_tde)
    assert cfg.controller.law is PD_TDE and cfg.controller.tde_condition < 1.0       # 001 eq. 25 checked
    a, b = runner.run(cfg, 'numpy'), runner.run(cfg, 'numba')
    np.testing.assert_array_equal(a.command, b.command)
    e = a.q_ref - a.q_meas
    assert a.meta['law'] == 'pd_tde' and np.max(np.abs(e)) < 1e-4 and a.meta['cabinet']['trip'] is None


def test_the_new_law_s_gains_are_declared_and_tunable_at_run_time(pd_tde):
    from parasync_core import platforms
    decls = declarations('controller', platforms.get('tapmp'))
    p = decls.get('gains.pd_tde.M_bar')
    assert p is not None and p.runtime and p.unit == 'N·s²/m'


def test_a_misspelled_law_and_its_gains_are_refused_naming_the_key(pd_tde, tmp_path):
    bad = tmp_path / 'typo.yaml'
    bad.write_text('controller: {ros__parameters: {gains: {pd_tdee: {kp_star: [1.0, 1.0, 1.0]}}}}\n')
    with pytest.raises(ConfigError, match=r'controller\.gains\.pd_tdee\.kp_star: unknown parameter'):
        load_run(pd_tde + [str(bad)])
    bad.write_text('controller: {ros__parameters: {law: pd_tdee}}\n')
    with pytest.raises(ConfigError, match=r'controller\.law: expected one of .*pd_tde'):
        load_run(pd_tde + [str(bad)])


def test_labels_and_the_eq_25_check_come_from_the_registry():
    assert {name: law.label for name, law in LAWS.items()} == {
        'pd': 'PD', 'spd': 'SPD', 'spd_tde': 'SPD–TDE', 'apd_dc': 'APD–DC', 'sc_dc': 'SC–DC', 'sc_tde': 'SC–TDE'}
    assert [n for n, law in LAWS.items() if law.time_delay] == ['spd_tde', 'sc_tde']
    # the model-based laws read the task reference, and so do the time-delay laws (a flying start seeds their
    # τ history with the nominal model's command)
    assert [n for n, law in LAWS.items() if law.needs_task] == ['spd_tde', 'apd_dc', 'sc_dc', 'sc_tde']


def test_the_new_law_is_reported_with_its_label_from_its_bag(pd_tde, tmp_path):
    from parasync_record.export import write_timeseries_bag
    from parasync_record.report import write_report
    cfg = load_run(pd_tde)
    runs = []
    for law, files in (('pd_tde', pd_tde), ('sc_dc', pd_tde + [str(CONFIG / 'laws' / 'sc_dc.yaml')])):
        bag = tmp_path / f'{law}.mcap'
        write_timeseries_bag(runner.run(load_run(files), 'numba'), bag, law, files)
        runs.append(bag)
    out = write_report(runs, tmp_path / 'report', figures=False)
    text = (tmp_path / 'report' / 'report.md').read_text()
    assert 'PD–TDE' in text and 'SC–DC' in text and cfg.controller.law.label == 'PD–TDE'
    assert out['report']
