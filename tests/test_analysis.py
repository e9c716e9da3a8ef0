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

"""Export → bag → load_run / analyse / report / CLI, on synthetic runs with hand-computed errors (no DDS).

The synthetic runs: q_meas = q_ref − e with e_i(t_k) = c_i + a_i (−1)^k (N even), so per motor
MAE = c_i (c_i ≥ a_i) and STD (ddof 1) = a_i √(N / (N − 1)); the synchronization error e_i − e_(i+1) is of the
same form with c_i − c_(i+1), a_i − a_(i+1). X = q2, so the X-axis error is e_2.
"""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from parasync_core import bagpaths, metrics
from parasync_core import topics as tp
from parasync_core.platforms.tapmp import kinematics as kin
from parasync_core.timeseries import TimeSeries
from parasync_record import analysis, analyze, bag_reader, report
from parasync_record.bag_writer import BagWriter
from parasync_record.export import write_timeseries_bag
from parasync_core import wire
from parasync_record.qos import profile_of

N, TS, L1, CHUNK = 200, 1e-3, 0.09, 64
S = math.sqrt(N / (N - 1))  # STD of an alternating ±a sequence, ddof = 1
APD = {'c': [4e-6, 8e-6, 2e-6], 'a': [1e-6, 2e-6, 0.5e-6]}
SC = {'c': [1e-6, 2e-6, 1e-6], 'a': [0.5e-6, 0.5e-6, 0.25e-6]}


def joint_reference(x, xd, xdd, L1):
    """q = IK(x), q̇ = J ẋ, q̈ = J ẍ + J̇ ẋ (000 eq. 2–4) of rows of task motion (the platform's kernel, per row)."""
    q, qd, qdd = (np.zeros_like(x) for _ in range(3))
    geometry, ws = kin.Geometry(L1), np.zeros(9)
    for k in range(len(x)):
        kin.joint_motion(x[k], xd[k], xdd[k], geometry, q[k], qd[k], qdd[k], ws)
    return q, qd, qdd


def forward(q, L1):
    """FK(q) (000 eq. 1) of rows of joint positions."""
    return np.array([kin.forward(q1, q2, q3, L1) for q1, q2, q3 in np.asarray(q).tolist()]).reshape(-1, 3)


def synthetic(c, a, law='sc_dc', seed=0) -> TimeSeries:
    t = np.arange(N) * TS
    w = 2 * np.pi * 0.4
    x = np.stack([0.01 * np.sin(w * t), -0.01 + 0.01 * np.cos(w * t), np.radians(5) * np.sin(w * t)], axis=1)
    xd = np.stack([0.01 * w * np.cos(w * t), -0.01 * w * np.sin(w * t), np.radians(5) * w * np.cos(w * t)], axis=1)
    xdd = -w * w * np.stack([x[:, 0], x[:, 1] + 0.01, x[:, 2]], axis=1)
    q, qd, qdd = joint_reference(x, xd, xdd, L1)
    sign = (-1.0) ** np.arange(N)
    e = np.asarray(c) + np.asarray(a) * sign[:, None]
    rng = np.random.default_rng(seed)
    return TimeSeries(t, q - e, q, qd, qdd, x, xd, xdd, rng.normal(size=(N, 3)), rng.normal(size=(N, 3)),
                      forward(q, L1), meta={'law': law, 'rig': {'L1': L1}, 'servo_period': TS, 'sources': ['syn.yaml']})


@pytest.fixture(scope='module')
def bags(tmp_path_factory):
    d = tmp_path_factory.mktemp('bags')
    runs = {'apd_dc': synthetic(**APD, law='apd_dc', seed=1), 'sc_dc': synthetic(**SC, law='sc_dc', seed=2)}
    paths = {law: write_timeseries_bag(ts, d / f'{law}.mcap', law, sources=['syn.yaml'], chunk_size=CHUNK)
             for law, ts in runs.items()}
    return runs, paths


# ----------------------------------------------------------------------------------------------- export / load

def test_load_run_round_trip(bags):
    runs, paths = bags
    for law, ts in runs.items():
        r = analysis.load_run(paths[law])
        np.testing.assert_array_equal(r.t, ts.t)
        for f in ('q_meas', 'q_ref', 'qd_ref', 'qdd_ref', 'x_ref', 'xd_ref', 'xdd_ref', 'command'):
            np.testing.assert_array_equal(getattr(r, f), getattr(ts, f), err_msg=f)
        # applied[k] is the effort of tick k+1; the export has no tick N, so applied[N−1] is unknown
        np.testing.assert_array_equal(r.applied[:-1], ts.applied[:-1])
        assert np.isnan(r.applied[-1]).all()
        assert np.isnan(r.x_true).all() and r.q_true is None
        m = r.meta
        assert (m['law'], m['rig'], m['servo_period'], m['sources'], m['ticks']) == \
            (law, {'L1': L1}, TS, ['syn.yaml'], N)
        assert m['truncated'] is False and m['run_complete'] is True
        assert m['warnings'] == []
        assert m['alignment']['used_ticks'] == N and m['alignment']['ticks_without_applied'] == 1
        assert m['counts']['controller'] == {tp.JOINT_COMMANDS: N}


def test_exported_bag_has_graph_topics_stamps_and_events(bags):
    runs, paths = bags
    ts = runs['apd_dc']
    info = bag_reader.inspect(paths['apd_dc'])
    n_chunks = -(-N // CHUNK)
    assert info.counts == {tp.CLOCK: N, tp.JOINT_STATES: N, tp.JOINT_COMMANDS: N, tp.REFERENCE_JOINT: n_chunks,
                           tp.REFERENCE_TASK: n_chunks, tp.EVENTS: 6}
    # no live status offline, and no /parasync/truth: the synthetic run has no true joint positions (q_true None)
    assert info.types == {t: m for t, m in tp.TYPES.items() if t not in (tp.DIAGNOSTICS, tp.TRUTH)}
    tick = tp.tick_ns(TS)
    js, ref, events = [], [], []
    for topic, _, log_ns, msg in bag_reader.read_messages(paths['apd_dc']):
        if topic == tp.JOINT_STATES:
            js.append(msg)
            assert msg.stamp_ns == log_ns - info.time_origin_ns == (len(js) - 1) * tick   # sim stamp, epoch log time
        elif topic == tp.REFERENCE_TASK:
            ref.append(msg)
        elif topic == tp.EVENTS:
            events.append(json.loads(msg))
    assert js[0].names == ['q1', 'q2', 'q3']
    vel = np.array([m.velocity for m in js])
    eff = np.array([m.effort for m in js])
    np.testing.assert_array_equal(vel[0], 0.0)
    np.testing.assert_allclose(vel[1:], np.diff(ts.q_meas, axis=0) / TS, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(eff[0], 0.0)
    np.testing.assert_array_equal(eff[1:], ts.applied[:-1])
    assert ref[1].names == ['X', 'Z', 'B']
    assert ref[1].stamp_ns == CHUNK * tick
    assert ref[1].time_from_start.tolist() == [j * tick for j in range(CHUNK)]
    assert len(ref[-1].positions) == N - (n_chunks - 1) * CHUNK
    np.testing.assert_array_equal(ref[1].positions[3], ts.x_ref[CHUNK + 3])
    kinds = [e['event'] for e in events]
    assert kinds == ['run_info', 'controller_info', 'published', 'published', 'published', 'run_complete']
    assert events[0] == {'event': 'run_info', 'node': 'plant', 'servo_period': TS, 'ticks': N, 'n_joints': 3,
                         'rig': {'L1': L1}, 'platform': 'tapmp', 'sources': ['syn.yaml']}
    assert events[1] == {'event': 'controller_info', 'node': 'controller', 'law': 'apd_dc'}
    assert events[-1] == {'event': 'run_complete', 'node': 'plant', 'ticks': N}


# ------------------------------------------------------------------------------------------------------ metrics

def test_analyse_equals_metrics_summary(bags):
    runs, paths = bags
    for law, ts in runs.items():
        got = analysis.analyse(paths[law])
        want = metrics.summary(metrics.error_series(ts.t, ts.q_ref, ts.q_meas, ts.x_ref - forward(ts.q_meas, L1)))
        assert set(want) == {'tracking', 'synchronization', 'task'}
        for g in want:
            for s in want[g]:
                np.testing.assert_allclose(got[g][s], want[g][s], rtol=1e-12, atol=1e-18, err_msg=f'{g}.{s}')
        assert (got['law'], got['ticks']) == (law, N)
        assert got['duration'] == pytest.approx(N * TS, rel=1e-12)


def test_analyse_hand_computed_numbers(bags):
    _, paths = bags
    got = analysis.analyse(paths['apd_dc'])
    np.testing.assert_allclose(got['tracking']['mae'], APD['c'], rtol=1e-9)
    np.testing.assert_allclose(got['tracking']['std'], np.array(APD['a']) * S, rtol=1e-9)
    np.testing.assert_allclose(got['synchronization']['mae'], [4e-6, 6e-6, 2e-6], rtol=1e-9)
    np.testing.assert_allclose(got['synchronization']['std'], np.array([1e-6, 1.5e-6, 0.5e-6]) * S, rtol=1e-9)
    assert got['task']['mae'][0] == pytest.approx(8e-6, rel=1e-9)  # X = q2
    assert got['task']['std'][0] == pytest.approx(2e-6 * S, rel=1e-9)


def test_alignment_duplicates_gaps_and_final_tick(bags, tmp_path):
    """A graph-like bag: tick N present (carries applied[N−1]), one reading lost, one delivered twice."""
    runs, paths = bags
    ts = runs['sc_dc']
    out = tmp_path / 'graph_like.mcap'
    lost, twice = 50, 70
    with BagWriter(out) as bag:
        for topic, msgtype in tp.TYPES.items():
            bag.add_topic(topic, msgtype, [profile_of(tp.QOS[topic])])
        k = 0
        for topic, _, log_ns, data in bag_reader.read_messages(paths['sc_dc'], decode=False):
            if topic == tp.JOINT_STATES:
                k = wire.stamp_ns(data) // tp.tick_ns(TS)
                if k == lost:
                    continue
                if k == twice:
                    bag.write_raw(topic, data, log_ns)
            bag.write_raw(topic, data, log_ns)
        ns = N * tp.tick_ns(TS)
        bag.write(tp.JOINT_STATES, wire.JointStateCodec(['q1', 'q2', 'q3']).encode(ns, [0.0] * 3, [0.0] * 3,
                                                                                   ts.applied[-1]), ns)
    r = analysis.load_run(out)
    al = r.meta['alignment']
    assert al['joint_states']['duplicated'] == 1 and al['joint_states']['gaps'] == 1
    assert al['used_ticks'] == N - 1  # tick N is excluded (k < ticks), tick `lost` has no reading
    ticks = np.rint(r.t / TS).astype(int)
    np.testing.assert_array_equal(ticks, np.setdiff1d(np.arange(N), [lost]))
    np.testing.assert_array_equal(r.q_meas, np.delete(ts.q_meas, lost, axis=0))
    np.testing.assert_array_equal(r.applied[-1], ts.applied[-1])       # from the tick-N message
    assert np.isnan(r.applied[ticks == lost - 1]).all()                # its successor reading was lost
    assert any('duplicated' in w for w in r.meta['warnings'])
    assert any('missing' in w for w in r.meta['warnings'])


# ------------------------------------------------------------------------------------------------------- report

def test_report_tables_and_files(bags, tmp_path):
    _, paths = bags
    # proposed first: the APD–DC bag must still be the baseline
    res = report.write_report([analysis.analyse(paths['sc_dc'], series=True),
                               analysis.analyse(paths['apd_dc'], series=True)], tmp_path)
    assert res['baseline'] == 'APD–DC'
    md = (tmp_path / 'report.md').read_text(encoding='utf-8')
    lines = md.splitlines()
    t1 = lines.index(next(x for x in lines if x.startswith('**Table 1.')))
    t2 = lines.index(next(x for x in lines if x.startswith('**Table 2.')))
    t3 = lines.index(next(x for x in lines if x.startswith('**Table 3.')))
    table1, table2 = lines[t1:t2], lines[t2:t3]
    assert '| APD–DC | 1.00 | 2.01 | 0.50 | 4.00 | 8.00 | 2.00 |' in table1
    assert '| Proposed (SC–DC) | 0.50 | 0.50 | 0.25 | 1.00 | 2.00 | 1.00 |' in table1
    red = '| Reduction (%) (Proposed (SC–DC) compared with APD–DC) | '
    assert red + '50.00 | 75.00 | 50.00 | 75.00 | 75.00 | 50.00 |' in table1
    assert '| APD–DC | 1.00 | 1.50 | 0.50 | 4.00 | 6.00 | 2.00 |' in table2
    assert '| Proposed (SC–DC) | 0.00 | 0.25 | 0.25 | 1.00 | 1.00 | 0.25 |' in table2
    assert red + '100.00 | 83.33 | 50.00 | 75.00 | 83.33 | 87.50 |' in table2
    assert 'STD B (µrad)' in lines[t3 + 2] and 'MAE X (µm)' in lines[t3 + 2]
    apd_t3 = next(x for x in lines[t3:] if x.startswith('| APD–DC |')).split('|')
    assert apd_t3[2].strip() == '2.01' and apd_t3[5].strip() == '8.00'  # STD X, MAE X = motor q2

    summary = json.loads((tmp_path / 'summary.json').read_text(encoding='utf-8'))
    assert summary['baseline'] == 'APD–DC'
    apd = next(r for r in summary['runs'] if r['law'] == 'apd_dc')
    np.testing.assert_allclose(apd['metrics_si']['tracking']['mae'], APD['c'], rtol=1e-9)
    np.testing.assert_allclose(apd['metrics_display']['tracking']['mae'], [4.0, 8.0, 2.0], rtol=1e-9)
    assert apd['units']['task']['display'] == ['µm', 'µm', 'µrad']
    (reduction,) = summary['reductions_percent']
    np.testing.assert_allclose(reduction['tracking']['mae'], [75.0, 75.0, 50.0], rtol=1e-9)

    rows = list(csv.DictReader(open(tmp_path / 'summary.csv', encoding='utf-8')))
    row = next(r for r in rows if r['kind'] == 'metric' and r['law'] == 'apd_dc' and r['group'] == 'tracking'
               and r['statistic'] == 'mae' and r['axis'] == 'q2')
    assert float(row['value_si']) == pytest.approx(8e-6, rel=1e-9)
    assert float(row['value_display']) == pytest.approx(8.0, rel=1e-9) and row['display_unit'] == 'µm'
    row = next(r for r in rows if r['kind'] == 'reduction_percent' and r['group'] == 'synchronization'
               and r['statistic'] == 'mae' and r['axis'] == 'q3')
    assert float(row['value_si']) == pytest.approx(87.5, rel=1e-9) and row['baseline'] == 'APD–DC'

    for name in ('fig5_tracking_error.png', 'fig6_synchronization_error.png', 'fig7_task_error.png'):
        assert (tmp_path / name).read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
        assert f']({name})' in md


def test_report_first_run_is_baseline_without_paper_pair(bags, tmp_path):
    runs, _ = bags
    a = dict(analysis.analyse_timeseries(analysis.load_run(bags[1]['sc_dc'])), label='run A')
    b = dict(analysis.analyse_timeseries(analysis.load_run(bags[1]['apd_dc'])), label='run B', law='pd')
    res = report.write_report([a, b], tmp_path, figures=False)
    assert res['baseline'] == 'run A' and res['figures'] == []
    # B's tracking MAE is 4× A's on q1 → reduction 1 − 4 = −300 %
    assert '| Reduction (%) (run B compared with run A) | ' in res['markdown_tables']
    assert '-300.00' in res['markdown_tables']


# ---------------------------------------------------------------------------------------------------------- CLI

def test_cli_success(bags, tmp_path, capsys):
    _, paths = bags
    rc = analyze.main([str(paths['apd_dc']), str(paths['sc_dc']), '-o', str(tmp_path / 'rep'), '--no-figures'])
    out = capsys.readouterr().out
    assert rc == 0
    assert '| APD–DC | 1.00 | 2.01 | 0.50 | 4.00 | 8.00 | 2.00 |' in out
    assert 'Report: ' in out and str(tmp_path / 'rep' / 'report.md') in out
    assert (tmp_path / 'rep' / 'summary.json').exists()


def _cli_error(args, capsys) -> str:
    rc = analyze.main(args)
    err = capsys.readouterr().err
    assert rc != 0
    return err


def test_cli_garbage_missing_empty_and_cut_files(bags, tmp_path, capsys):
    garbage = tmp_path / 'garbage.mcap'
    garbage.write_bytes(b'this is not an mcap file at all' * 10)
    err = _cli_error([str(garbage), '-o', str(tmp_path / 'r')], capsys)
    assert str(garbage) in err and 'error' in err
    missing = tmp_path / 'nope.mcap'
    assert str(missing) in _cli_error([str(missing)], capsys)
    empty = tmp_path / 'empty.mcap'
    empty.write_bytes(b'')
    assert 'empty' in _cli_error([str(empty)], capsys)
    cut = tmp_path / 'cut.mcap'
    # recorder killed before the first chunk closed
    cut.write_bytes(bagpaths.storage(bags[1]['apd_dc']).read_bytes()[:2000])
    assert str(cut) in _cli_error([str(cut)], capsys)
    assert not (tmp_path / 'r').exists()


def test_cli_bag_without_joint_states(bags, tmp_path, capsys):
    path = tmp_path / 'no_js.mcap'
    with BagWriter(path) as bag:
        for topic, msgtype in tp.TYPES.items():
            bag.add_topic(topic, msgtype, [profile_of(tp.QOS[topic])])
        for topic, _, log_ns, data in bag_reader.read_messages(bags[1]['apd_dc'], decode=False):
            if topic != tp.JOINT_STATES:
                bag.write_raw(topic, data, log_ns)
    err = _cli_error([str(path)], capsys)
    assert str(path) in err and tp.JOINT_STATES in err
    with pytest.raises(analysis.AnalysisError, match=tp.JOINT_STATES):
        analysis.load_run(path)


# ----------------------------------------------------------------------------------------- reading paths

def _rewrite(src, dst, chunk_size: int, keep=lambda topic: True, namespace: str = ''):
    with BagWriter(dst, chunk_size=chunk_size) as bag:
        for topic, msgtype in tp.TYPES.items():
            bag.add_topic(topic, msgtype, [profile_of(tp.QOS[topic])], name=tp.resolve(topic, namespace))
        for topic, _, log_ns, data in bag_reader.read_messages(src, decode=False):
            if keep(topic):
                bag.write_raw(topic, data, log_ns)
    return dst


def test_a_namespaced_cabinets_bag_is_analysed_as_its_topics(bags, tmp_path):
    """A bag of a cabinet under /cab1 (/cab1/joint_states, /cab1/clock, …) gives the very run of the same bag
    recorded without a namespace; the reader names its topics by the table and knows the namespace."""
    runs, paths = bags
    moved = _rewrite(paths['sc_dc'], tmp_path / 'ns', 4096, namespace='/cab1/left')
    info = bag_reader.inspect(moved)
    assert (info.recorded[tp.JOINT_STATES], info.recorded[tp.CLOCK]) == ('/cab1/left/joint_states', '/cab1/left/clock')
    assert info.namespace == '/cab1/left' and bag_reader.inspect(paths['sc_dc']).namespace == ''
    assert {t: n for t, n in info.counts.items() if n} == bag_reader.inspect(paths['sc_dc']).counts
    a, b = analysis.load_run(moved), analysis.load_run(paths['sc_dc'])
    for f in ('t', 'q_meas', 'q_ref', 'x_ref', 'command', 'applied'):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)


@pytest.mark.parametrize('chunk_size', [4096, 1 << 20])
def test_fast_chunk_walk_equals_bag_reader(bags, tmp_path, chunk_size):
    path = _rewrite(bags[1]['apd_dc'], tmp_path / 'b.mcap', chunk_size)
    topics = analysis.DATA_TOPICS
    assert bag_reader.raw_by_topic(path, topics, False) == bag_reader.raw_by_topic(path, topics, True)


def test_truncated_bag_is_analysed_up_to_its_last_chunk(bags, tmp_path):
    runs, paths = bags
    ts = runs['apd_dc']
    full = _rewrite(paths['apd_dc'], tmp_path / 'full.mcap', 4096)
    cut = tmp_path / 'cut.mcap'
    data = bagpaths.storage(full).read_bytes()
    cut.write_bytes(data[:int(len(data) * 0.6)])
    r = analysis.load_run(cut)
    used = len(r.t)
    assert r.meta['truncated'] is True and 2 <= used < N
    np.testing.assert_array_equal(r.q_meas, ts.q_meas[:used])
    np.testing.assert_array_equal(r.q_ref, ts.q_ref[:used])
    assert any('truncated' in w for w in r.meta['warnings'])
    assert any('run_complete' in w for w in r.meta['warnings'])
    assert analysis.analyse(cut)['truncated'] is True


# ------------------------------------------------------------------------------- a real in-process run

CONFIG = Path(__file__).resolve().parents[1] / 'config'


@pytest.mark.skipif(not (CONFIG / 'laws' / 'sc_dc.yaml').exists(), reason='no run configuration')
def test_in_process_runs_through_bags(tmp_path):
    from parasync_core.sim.runner import run_files

    short = tmp_path / 'short.yaml'
    short.write_text('/**:\n  ros__parameters:\n    duration: 0.03\n')
    res = {}
    for law in ('apd_dc', 'sc_dc'):
        ts = run_files([str(CONFIG / 'tapmp_sim.yaml'), str(CONFIG / 'laws' / f'{law}.yaml'), str(short)])
        bag = write_timeseries_bag(ts, tmp_path / f'{law}.mcap', ts.meta['law'], ts.meta['sources'])
        got = analysis.analyse(bag)
        task = ts.x_ref - forward(ts.q_meas, ts.meta['rig']['L1'])
        want = metrics.summary(metrics.error_series(ts.t, ts.q_ref, ts.q_meas, task))
        for g in want:
            for s in want[g]:
                np.testing.assert_allclose(got[g][s], want[g][s], rtol=1e-12, atol=1e-18)
        assert got['law'] == law and got['ticks'] == len(ts.t)
        res[law] = got
    out = report.write_report([res['apd_dc'], res['sc_dc']], tmp_path / 'rep', figures=False)
    summary = json.loads(out['json'].read_text(encoding='utf-8'))
    (red,) = summary['reductions_percent']          # Tables 1–3 are the simulation's: from the true state
    assert summary['basis'] == 'true'
    np.testing.assert_allclose(red['tracking']['mae'], metrics.reduction_percent(
        np.array(res['apd_dc']['true']['tracking']['mae']), np.array(res['sc_dc']['true']['tracking']['mae'])),
        rtol=1e-12)


def test_plot_envelope_keeps_every_sample_and_the_extremes():
    from parasync_record.report import MAX_PLOT_POINTS, _envelope
    t = np.arange(25000) * 1e-4                     # the default run: not a multiple of the bin count
    y = np.sin(7 * t) + (t == t[-1]) * 5.0          # a peak on the very last sample
    tt, yy = _envelope(t, y)
    assert len(tt) <= MAX_PLOT_POINTS and tt[-1] > 2.49
    assert yy.max() == y.max() and yy.min() == y.min()


# --- how runs ended, and which runs are compared ------------------------------------------------------------------

def test_how_a_run_ended_comes_from_the_recorders_metadata_and_the_truncation():
    used = np.arange(120)
    rec = {'parasync': {'node': 'recorder', 'completed': 'false', 'stop_reason': 'interrupted'}}
    assert analysis.how_it_ended(rec, False, used, True) == 'stopped: interrupted'
    rec['parasync']['completed'] = 'true'
    assert analysis.how_it_ended(rec, False, used, True) == 'complete'
    assert analysis.how_it_ended(rec, True, used, False) == 'truncated at tick 119'
    assert analysis.how_it_ended({}, False, used, False) == 'no run_complete event'
    assert analysis.timed([{'event': 'parameters_changed', 'tick': 30}], 1e-4) == [
        {'event': 'parameters_changed', 'tick': 30, 't': 30 * 1e-4}]


def test_runs_of_different_length_are_not_compared_unless_asked(tmp_path, capsys):
    from parasync_core.sim.runner import run_files
    bags = []
    for name, seconds in (('long', 0.05), ('short', 0.03)):
        overlay = tmp_path / f'{name}.yaml'
        overlay.write_text(f'/**:\n  ros__parameters:\n    duration: {seconds}\n')
        bags.append(str(tmp_path / f'{name}.mcap'))
        write_timeseries_bag(run_files([str(CONFIG / 'tapmp_sim.yaml'), str(overlay)]), bags[-1], 'sc_dc')
    assert analyze.main([*bags, '-o', str(tmp_path / 'r1'), '--no-figures']) == 2
    err = capsys.readouterr().err
    assert 'runs of different length, servo period or platform are not compared' in err
    assert '500 ticks' in err and '300 ticks' in err and not (tmp_path / 'r1').exists()
    assert analyze.main([*bags, '-o', str(tmp_path / 'r2'), '--no-figures', '--unequal']) == 0
    runs = (tmp_path / 'r2' / 'report.md').read_text().split('## Runs')[1]
    assert '| Ended |' in runs and runs.count('| complete |') == 2


def test_table_cells_never_show_a_negative_zero():
    from parasync_core.reporting import fmt
    assert fmt(-0.001) == '0.00' and fmt(-0.0) == '0.00' and fmt(-0.005001) == '-0.01' and fmt(-0.5) == '-0.50'
    assert fmt(float('nan')) == '—' and fmt(-1e-9, '.3g') == '-1e-09'
