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

"""The true state beside the encoders: what the plant records of itself (simulation only), and the two views of the
errors the analysis and the reports give — as the rig sees it (encoder readings) and true."""
import csv
import dataclasses
import json

import numpy as np
import pytest

from parasync_core import metrics
from parasync_core.platforms.par4 import kinematics as par4_kin
from parasync_core.platforms.tapmp import kinematics as tapmp_kin
from parasync_core.setups import load_run
from parasync_core.sim import runner
from parasync_record import analysis, report
from parasync_record.export import write_timeseries_bag

from conftest import CONFIG

TAPMP = [str(CONFIG / 'tapmp_sim.yaml')]
PAR4 = [str(CONFIG / 'par4_sim.yaml'), str(CONFIG / 'par4' / 'case1.yaml')]


def run(tmp_path, paths, law, duration=0.05, **plant):
    f = tmp_path / 'overlay.yaml'
    body = ', '.join(f'{k}: {v}' for k, v in plant.items())
    f.write_text(f"/**: {{ros__parameters: {{duration: {duration}}}}}\nplant: {{ros__parameters: {{{body}}}}}\n")
    return runner.run(load_run([*paths, str(CONFIG / 'laws' / f'{law}.yaml'), str(f)]), 'numba')


@pytest.fixture(scope='module')
def sc_dc(tmp_path_factory):
    return run(tmp_path_factory.mktemp('truth'), TAPMP, 'sc_dc', duration=0.2)


@pytest.mark.slow
def test_true_joints_are_the_inverse_kinematics_of_the_true_pose(sc_dc, tmp_path):
    L1 = sc_dc.meta['rig']['L1']
    want = np.array([tapmp_kin.inverse(*x, L1) for x in sc_dc.x_true])
    np.testing.assert_array_equal(sc_dc.q_true, want)
    par4 = run(tmp_path, PAR4, 'spd_tde', duration=0.2)
    geometry = load_run([*PAR4, str(CONFIG / 'laws' / 'spd_tde.yaml')]).plant.params.body.geometry
    for x, q in zip(par4.x_true[::20], par4.q_true[::20]):      # FK(q_true) from a guess 0.1 mm off: x_true
        pose = x + 1e-4
        assert par4_kin.forward(q, geometry, pose, np.zeros(16), np.zeros(4), 50, 1e-14)
        np.testing.assert_allclose(pose, x, rtol=0, atol=1e-12)


def test_the_encoders_read_the_true_joints_quantized_and_noisy(sc_dc, tmp_path):
    """100 nm grating, 20 nm noise: |q − q_true| ≤ LSB/2 + a few σ; noise off: exactly the LSB grid's nearest."""
    lsb = 1e-7
    assert np.abs(sc_dc.q_meas - sc_dc.q_true).max() <= lsb / 2 + 6 * 2e-8
    quiet = run(tmp_path, TAPMP, 'sc_dc', noise_std=0.0)
    np.testing.assert_array_equal(quiet.q_meas, lsb * np.rint(quiet.q_true / lsb))


def test_an_ideal_encoder_makes_both_views_equal_bit_for_bit(tmp_path):
    ideal = run(tmp_path, TAPMP, 'sc_dc', encoder_lsb=0.0, noise_std=0.0)
    np.testing.assert_array_equal(ideal.q_meas, ideal.q_true)
    got = analysis.analyse_timeseries(ideal)
    for group in ('tracking', 'synchronization'):
        assert got['true'][group] == got[group]
    # the task errors: x_d − FK(q) against x_d − x_true, equal to the FK's round-off
    np.testing.assert_allclose(got['true']['task']['mae'], got['task']['mae'], rtol=1e-9)


def test_a_bag_carries_the_truth_and_the_analysis_reports_both_views(sc_dc, tmp_path):
    bag = write_timeseries_bag(sc_dc, tmp_path / 'run.mcap', 'sc_dc')
    back = analysis.load_run(bag)
    np.testing.assert_array_equal(back.q_true, sc_dc.q_true)
    np.testing.assert_array_equal(back.x_true, sc_dc.x_true)
    got = analysis.analyse(bag)
    want = metrics.summary(metrics.error_series(sc_dc.t, sc_dc.q_ref, sc_dc.q_true, sc_dc.x_ref - sc_dc.x_true))
    for group, stats in want.items():
        for stat, values in stats.items():
            np.testing.assert_array_equal(got['true'][group][stat], values)
    assert got['true']['ticks'] == len(sc_dc.t)
    # the grating's quantization is in the encoder view only: the two differ, by less than one LSB
    e_meas, e_true = np.array(got['tracking']['mae']), np.array(got['true']['tracking']['mae'])
    assert not np.array_equal(e_meas, e_true) and np.all(np.abs(e_meas - e_true) < 1e-7)


def test_a_bag_without_the_truth_has_only_the_encoder_view(sc_dc, tmp_path):
    rig_only = dataclasses.replace(sc_dc, q_true=None, x_true=np.full_like(sc_dc.x_true, np.nan))
    got = analysis.analyse(write_timeseries_bag(rig_only, tmp_path / 'rig.mcap', 'sc_dc'))
    assert got['true'] is None and got['tracking'] == analysis.analyse_timeseries(sc_dc)['tracking']


def test_a_bag_missing_some_truth_samples_says_so_and_uses_the_others(sc_dc, tmp_path):
    holes = sc_dc.q_true.copy()
    holes[5:15] = np.nan
    got = analysis.analyse_timeseries(dataclasses.replace(sc_dc, q_true=holes))
    assert got['true']['ticks'] == len(sc_dc.t) - 10
    keep = np.ones(len(sc_dc.t), dtype=bool)
    keep[5:15] = False
    want = metrics.mae(sc_dc.q_ref[keep] - sc_dc.q_true[keep])
    np.testing.assert_array_equal(got['true']['tracking']['mae'], want)


@pytest.mark.slow
def test_tapmp_report_tables_1_to_3_are_true_state_with_the_encoder_tables_after(tmp_path):
    runs = [analysis.analyse_timeseries(run(tmp_path, TAPMP, law), series=True) for law in ('apd_dc', 'sc_dc')]
    out = report.write_report(runs, tmp_path / 'rep', figures=False)
    md = out['report'].read_text(encoding='utf-8')
    assert 'Errors from the true state' in md and '## As the rig sees it: the encoder readings' in md
    first, encoders = md.split('## As the rig sees it')
    row = lambda r, key: ' | '.join(f'{v * 1e6:.2f}' for v in r[key]['tracking']['std'])  # noqa: E731
    assert row(runs[0], 'true') in first.split('**Table 2.')[0]
    enc = ' | '.join(f'{v * 1e6:.2f}' for v in runs[0]['tracking']['std'])
    assert enc in encoders.split('**Table 2.')[0] and 'Table 1. Tracking error of each motor (encoder readings)' \
        in encoders
    summary = json.loads(out['json'].read_text(encoding='utf-8'))
    assert summary['basis'] == 'true'
    (red,) = summary['reductions_percent']
    np.testing.assert_allclose(red['tracking']['mae'], metrics.reduction_percent(
        np.array(runs[0]['true']['tracking']['mae']), np.array(runs[1]['true']['tracking']['mae'])), rtol=1e-12)
    assert summary['runs'][0]['metrics_true_si']['task'] == runs[0]['true']['task']
    kinds = {r['kind'] for r in csv.DictReader(open(out['csv'], encoding='utf-8'))}
    assert {'metric', 'metric_true', 'reduction_percent'} <= kinds


def test_tapmp_report_without_truth_falls_back_to_the_encoders_and_says_so(sc_dc, tmp_path):
    s = analysis.analyse_timeseries(sc_dc)
    out = report.write_report([dict(s, true=None)], tmp_path / 'rep', figures=False)
    md = out['report'].read_text(encoding='utf-8')
    assert 'The true state is not known for every run' in md and '## As the rig sees it' not in md
    assert json.loads(out['json'].read_text(encoding='utf-8'))['basis'] == 'encoders'


def test_par4_report_keeps_the_encoder_tables_and_adds_the_true_state(tmp_path):
    ts = run(tmp_path, PAR4, 'spd_tde', duration=0.5)
    s = analysis.analyse_timeseries(ts)
    out = report.write_report([s], tmp_path / 'rep', figures=False)
    md = out['report'].read_text(encoding='utf-8')
    tables, true = md.split('## The true state (simulation only)')
    assert f"{np.degrees(s['tracking']['rmse'][0]):.4f} [" in tables
    assert f"{np.degrees(s['true']['tracking']['rmse'][0]):.4f} [" in true.split('## Health')[0]
    rows = list(csv.DictReader(open(out['csv'], encoding='utf-8')))
    assert float(rows[0]['true_rmse_rad']) == s['true']['tracking']['rmse'][0]


@pytest.mark.graph
def test_a_graph_without_the_truth_topic_records_what_a_rig_has(tmp_path):
    """``graph.truth: false``: the plant publishes no /parasync/truth, the run completes as usual, and the analysis
    has the encoder view only — the same numbers as with the truth on."""
    import graph_runs as gr
    from parasync_core import topics
    from parasync_record import bag_reader
    cfgs = gr.configs('sc_dc', gr.short_config(tmp_path, 0.05, **{'graph.truth': 'false'}))
    bag = tmp_path / 'rig.mcap'
    done = gr.run(bag, cfgs)
    assert done.returncode == 0, done.stdout
    assert bag_reader.topic_counts(bag).get(topics.TRUTH, 0) == 0
    got = analysis.analyse(bag)
    want = analysis.analyse_timeseries(runner.run_files(cfgs))
    assert got['true'] is None and want['true'] is not None
    for group in ('tracking', 'synchronization', 'task'):
        np.testing.assert_allclose(got[group]['mae'], want[group]['mae'], rtol=1e-12, atol=0)
