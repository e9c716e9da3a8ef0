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

"""000's PMAC unit model: counts ↔ metres and DAC counts ↔ newtons by hand, the targets mode of parasync-calibrate
recovering hidden unit factors from the metrics of a run, and the shipped fit of Tables 4–6 reproducing itself."""
import json

import numpy as np
import pytest
import yaml

from parasync_core import metrics, topics
from parasync_core.control.controller import Controller, Reference
from parasync_core.params.reader import ConfigError, Overlay
from parasync_core.platforms.tapmp import paper
from parasync_core.setups import load_run
from parasync_core.sim import runner
from parasync_record import analysis, bag_reader, export, report, sim_cli
from parasync_tune import calibrate_cli, calibrate_targets

from conftest import CONFIG

PMAC = [str(CONFIG / 'tapmp_sim.yaml'), str(CONFIG / 'tapmp_experiment.yaml'), str(CONFIG / 'pmac' / 'tapmp_pmac.yaml')]
FIT = CONFIG / 'pmac' / 'fit'


def _with(*docs: dict) -> list:
    return [*PMAC, *(Overlay(f'o{i}', d) for i, d in enumerate(docs))]


def test_a_dac_count_is_volts_times_amps_per_volt_times_the_force_constant():
    """10 V / 32767 · 1 A/V · 10.92 N/A = 3.3326 mN per DAC count; full scale 32767 counts = 109.2 N."""
    cfg = load_run(_with({'controller': {'ros__parameters': {'law': 'apd_dc'}}}))
    kappa = 3.0518e-4 * 1.0 * 10.92
    assert cfg.plant.params.gain.tolist() == [kappa] * 3
    assert kappa == pytest.approx(3.3326e-3, rel=1e-4) and 32767 * kappa == pytest.approx(109.2, rel=1e-3)
    doubled = load_run(_with({'plant': {'ros__parameters': {'drive_chain': {'amps_per_volt': 2.0}}}}))
    assert doubled.plant.params.gain[0] == pytest.approx(2 * kappa, rel=1e-15)


def test_kappa_is_set_once_the_drive_chain_or_force_per_command_unit():
    with pytest.raises(ConfigError, match='force_per_command_unit'):
        load_run(_with({'plant': {'ros__parameters': {'force_per_command_unit': 2.0}}}))


def test_the_law_reads_counts_and_counts_per_servo_cycle_and_outputs_dac_counts():
    """APD–DC (K_T1 = 0) with eq. 43's k_p = 3.8, k_v = 30: a 1 µm error is 10 counts → 38 DAC counts; one more
    count of error in one servo cycle adds ė' = 1 count/cycle → 30 DAC counts: 3.8·11 + 30 = 71.8."""
    cfg = load_run(_with({'controller': {'ros__parameters': {'law': 'apd_dc', 'gains': {'apd_dc': {
        'K_T1': [0.0, 0.0, 0.0]}}}}}))
    g = cfg.controller.gains.feedback
    assert g.kp.tolist() == pytest.approx([3.8e7, 3.0e7, 4.0e7], rel=1e-15)     # DAC counts per metre
    assert g.kd.tolist() == pytest.approx([3.0e4, 3.0e4, 2.8e4], rel=1e-15)     # DAC counts per m/s
    ctl = Controller(cfg.controller, 'numpy')
    z = np.zeros(3)
    ref = Reference(np.full(3, 0.01), z, z, np.zeros(3), z, z)
    q = np.full(3, 0.01 - 1e-6)
    assert ctl.step(q, ref, 1e-4) == pytest.approx([38.0, 30.0, 40.0], rel=1e-9)
    assert ctl.step(q - 1e-7, ref, 1e-4) == pytest.approx([71.8, 63.0, 72.0], rel=1e-9)


def test_the_feedforward_reads_u_d_in_counts():
    """K_T = 3e-5 on u_d in kg·counts/s² (1e7 · N) is 300 DAC counts per newton of model force."""
    cfg = load_run(_with())
    assert cfg.controller.gains.compensation.K.tolist() == pytest.approx([300.0] * 3, rel=1e-12)
    assert cfg.controller.values['K_T'] == (3e-5,) * 3                          # as printed (eq. 42)


def _targets(path, metrics: dict) -> None:
    entries = [{'law': law, 'group': g, 'stat': s, 'values': [v * 1e6 for v in a[g][s]], 'cite': f'{law} {g} {s}'}
               for law, a in metrics.items() for g in ('tracking', 'synchronization', 'task') for s in ('std', 'mae')]
    path.write_text(yaml.safe_dump({'source': 'a run with hidden factors', 'basis': 'encoders', 'scale': 1e-6,
                                    'targets': entries}), encoding='utf-8')


def test_the_targets_mode_recovers_hidden_unit_factors_from_a_runs_metrics(tmp_path):
    short = tmp_path / 'short.yaml'
    short.write_text('/**: {ros__parameters: {duration: 1.5}}\n')
    hidden = {'plant': {'ros__parameters': {'drive_chain': {'newtons_per_amp': 10.6}}},
              'controller': {'ros__parameters': {'units': {'velocity_time': 5e-4}}}}
    metrics = {law: analysis.analyse_timeseries(runner.run(load_run(
        [*PMAC, str(short), Overlay('law', {'controller': {'ros__parameters': {'law': law}}}), Overlay('h', hidden)]),
        'numba')) for law in ('apd_dc', 'sc_dc')}
    _targets(tmp_path / 'targets.yaml', metrics)
    out = tmp_path / 'fit'
    assert calibrate_cli.main(['--targets', str(tmp_path / 'targets.yaml'), '--base', *PMAC, str(short),
                               '--fit', 'plant.drive_chain.newtons_per_amp', '--fit', 'controller.units.velocity_time',
                               '--bound', 'controller.units.velocity_time=1e-5:1e-2', '-o', str(out)]) == 0
    record = json.loads((out / 'calibration.json').read_text(encoding='utf-8'))
    assert record['values']['plant.drive_chain.newtons_per_amp'] == pytest.approx(10.6, rel=0.02)
    assert record['values']['controller.units.velocity_time'] == pytest.approx(5e-4, rel=0.02)
    assert record['base_rms_log_ratio'] > 0.3 and record['rms_log_ratio'] < 0.01


def test_a_bad_targets_file_is_refused_before_any_run(tmp_path, capsys):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('targets:\n  - {law: sc_dc, group: tracking, stat: rms, values: [1.0]}\n', encoding='utf-8')
    out = tmp_path / 'fit'
    assert calibrate_cli.main(['--targets', str(bad), '--base', *PMAC, '--fit', 'plant.drive_chain.newtons_per_amp',
                               '-o', str(out)]) == 2
    err = capsys.readouterr().err
    assert 'targets[0]' in err and err.count('\n') == 1 and not out.exists()


def test_the_shipped_fit_validates_and_reproduces_its_recorded_metrics():
    files = [*PMAC, str(FIT / 'calibrated.yaml')]
    assert sim_cli.main([*files, '--check']) == 0
    record = json.loads((FIT / 'calibration.json').read_text(encoding='utf-8'))
    got = {law: analysis.analyse_timeseries(runner.run(load_run(
        [*files, Overlay('law', {'controller': {'ros__parameters': {'law': law}}})]), 'numba'))
        for law in ('apd_dc', 'sc_dc')}
    for c in record['cells']:
        assert got[c['law']][c['group']][c['stat']][c['axis'] - 1] == pytest.approx(c['fitted'], rel=1e-6), c['cite']
    assert record['rms_log_ratio'] < record['base_rms_log_ratio']
    assert all(p['inside'] for p in record['plausibility'])


# --- the report of an experiment run: Tables 4–6 beside the printed values; the command unit from the files ----

def _law(law: str, duration: float) -> Overlay:
    return Overlay(f'{law} {duration}', {'/**': {'ros__parameters': {'duration': duration}},
                                         'controller': {'ros__parameters': {'law': law}}})


@pytest.fixture(scope='module')
def experiment_bags(tmp_path_factory):
    """0.2 s of the fitted experiment (APD–DC and SC–DC) in process, exported as the graph records it."""
    tmp = tmp_path_factory.mktemp('experiment')
    return [export.write_timeseries_bag(runner.run(load_run([*PMAC, str(FIT / 'calibrated.yaml'), _law(law, 0.2)]),
                                                   'numba'), tmp / f'{law}.mcap', law) for law in ('apd_dc', 'sc_dc')]


def test_the_printed_tables_have_one_source_the_targets_file_names_it():
    """config/pmac/tables_4_6.yaml names the paper layout's table set; the cells are the report's printed values."""
    t = calibrate_targets.load_targets(CONFIG / 'pmac' / 'tables_4_6.yaml')
    assert len(t.cells) == 36 and t.basis == 'encoders' and set(t.plausible) == {
        'plant.drive_chain.newtons_per_amp', 'controller.units.velocity_time'}
    for c in t.cells:
        assert c.value == pytest.approx(paper.printed(c.law, c.group, c.stat)[c.axis] * 1e-6, rel=1e-15), c.cite
    assert paper.printed('sc_dc', 'tracking', 'mae') == [1.17, 1.43, 1.21]           # Table 4, Proposed, MAE
    assert [c.cite for c in t.cells if c.axis == 0][:2] == ['Table 4, APD–DC, STD', 'Table 4, APD–DC, MAE']


def test_a_targets_file_naming_no_published_set_is_refused(tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('published: tapmp.tables_9_9\n', encoding='utf-8')
    with pytest.raises(ConfigError, match=r'bad\.yaml: published'):
        calibrate_targets.load_targets(bad)


def test_the_printed_reductions_are_those_of_the_printed_cells():
    """Tables 4–6's last rows are 100 (1 − b/a) of the unrounded cells: within what rounding a and b to 0.005 moves
    it, 100 (0.005/a + 0.005 b/a²) (e.g. Table 5's STD q1: 70.05 from the printed cells, 70.01 printed), so the
    report quotes the printed rows rather than recomputing them."""
    for (group, _, _), laws in paper.PRINTED_4_6.items():
        for stat in ('std', 'mae'):
            a, b = np.array(laws['apd_dc'][stat]), np.array(laws['sc_dc'][stat])
            bound = 100.0 * (0.005 / a + 0.005 * b / a ** 2) + 0.005
            got = metrics.reduction_percent(a, b)
            assert np.all(np.abs(got - paper.REDUCTIONS_4_6[group][stat]) <= bound), (group, stat)


def test_an_experiment_runs_report_shows_tables_4_to_6_beside_the_printed_values(experiment_bags, tmp_path):
    runs = [analysis.analyse(b) for b in experiment_bags]
    res = report.write_report(runs, tmp_path / 'rep', figures=False)
    md = (tmp_path / 'rep' / 'report.md').read_text(encoding='utf-8')
    assert 'Table 4. Experimental comparison of the tracking error for each motor' in md
    assert 'Table 5. Experimental' in md and 'Table 6. Experimental' in md and 'Table 1.' not in md
    apd, sc = runs
    tables = res['markdown_tables'].split('**Table ')[1:]                     # Tables 4, 5, 6 in this order
    for table, group in zip(tables, ('tracking', 'synchronization', 'task'), strict=True):
        for a, row in ((apd, 'APD–DC'), (sc, 'Proposed (SC–DC)')):
            want = [f'{p:.2f} / **{v * 1e6:.2f}**' for s in ('std', 'mae')
                    for p, v in zip(paper.printed(a['law'], group, s), a[group][s])]
            assert '| ' + ' | '.join([row, *want]) + ' |' in table.splitlines(), (group, row)
    red = metrics.reduction_percent(np.array(apd['tracking']['mae']), np.array(sc['tracking']['mae']))
    assert f'71.88 / **{red[0]:.2f}**' in md                                       # Table 4's q1 MAE reduction
    summary = json.loads((tmp_path / 'rep' / 'summary.json').read_text(encoding='utf-8'))
    assert summary['paper_tables'] == 'Tables 4–6' and summary['basis'] == 'encoders'
    assert summary['printed']['values']['task']['sc_dc']['mae'] == [1.43, 0.32, 10.17]
    assert '## The true state' in md


def test_a_simulation_runs_report_keeps_tables_1_to_3(tmp_path):
    """The default reference (0.4 Hz, Section 5.2) is not the experiment's: Tables 1–3, nothing printed beside."""
    ts = runner.run(load_run([str(CONFIG / 'tapmp_sim.yaml'), _law('sc_dc', 0.05)]), 'numba')
    assert not paper.is_experiment(ts.meta['rig']['reference'])
    res = report.write_report([analysis.analyse_timeseries(ts)], tmp_path / 'rep', figures=False)
    assert 'Table 1. Tracking error of each motor' in res['markdown_tables'] and ' / **' not in res['markdown_tables']


def test_the_command_unit_follows_the_drive_chain(experiment_bags, tmp_path):
    """DAC counts when plant.drive_chain.volts_per_unit > 0, else N: in the setup, the bag's run_info, the
    analysis, summary.json and the report's runs table."""
    assert load_run(_with()).plant.command_unit == 'DAC counts'
    assert load_run([str(CONFIG / 'tapmp_sim.yaml'), str(CONFIG / 'laws' / 'sc_dc.yaml')]).plant.command_unit == 'N'
    no_dac = {'plant': {'ros__parameters': {'drive_chain': {'volts_per_unit': 0.0}}}}
    assert load_run(_with(no_dac)).plant.command_unit == 'N'
    a = analysis.analyse(experiment_bags[1])
    assert a['command_unit'] == 'DAC counts' and a['rig']['command_unit'] == 'DAC counts'
    report.write_report([a], tmp_path / 'rep', figures=False)
    summary = json.loads((tmp_path / 'rep' / 'summary.json').read_text(encoding='utf-8'))
    assert summary['runs'][0]['command_unit'] == 'DAC counts'
    assert '| 0.2 | DAC counts | complete |' in (tmp_path / 'rep' / 'report.md').read_text(encoding='utf-8')


@pytest.mark.graph
def test_the_graph_reports_the_command_unit_on_diagnostics_and_the_experiment_tables(tmp_path):
    """A 0.05 s graph run of the PMAC experiment: /diagnostics' amplifiers status says DAC counts, and the
    analysis run_experiment.sh writes is laid out as Tables 4–6."""
    import graph_runs as gr
    bag = tmp_path / 'pmac'                                    # the bag folder
    done = gr.run(bag, [*PMAC, str(CONFIG / 'laws' / 'sc_dc.yaml'), str(gr.short_config(tmp_path, 0.05))])
    assert done.returncode == 0, done.stdout
    amps = [kv for _, _, _, d in bag_reader.read_messages(bag, topics=[topics.DIAGNOSTICS])
            for s in d.status if s.name == 'parasync/plant: amplifiers' for kv in [dict(s.values)]]
    assert amps and all(kv['command_unit'] == 'DAC counts' for kv in amps)
    md = (tmp_path / 'pmac.report' / 'report.md').read_text(encoding='utf-8')
    assert 'Table 4. Experimental comparison' in md and '1.17 / **' in md
