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

"""The three case studies of 001 (in-process, short runs): SPD–TDE ≪ SPD < PD, and SPD–TDE as printed is unstable
on the plausible drive train — flagged by the analysis, never silent.

Short runs (6 s) keep the suite fast; case 3's fault times (10, 15, 30 of 40 s) are compressed by the same
factor into the run (1.5, 2.25, 4.5 s). The full 40 s runs are ``scripts/par4_job.sh`` (README).
"""
import numpy as np
import pytest

from parasync_core.setups import load_run
from parasync_core.sim import runner
from parasync_record import analysis, report
from parasync_record.export import write_timeseries_bag

from conftest import CONFIG

DURATION = 6.0
LAWS = ('pd', 'spd', 'spd_tde')
CASES = ('case1', 'case2', 'case3')


def files(case: str, law: str, overlay) -> list[str]:
    short = [str(overlay / 'short.yaml')] + ([str(overlay / 'faults.yaml')] if case == 'case3' else [])
    return [str(CONFIG / 'par4_sim.yaml'), str(CONFIG / 'par4' / f'{case}.yaml'), str(CONFIG / 'laws' / f'{law}.yaml'),
            *short]


@pytest.fixture(scope='module')
def overlay(tmp_path_factory):
    """A directory with short.yaml (the run length) and faults.yaml (case 3's schedule, compressed alike)."""
    path = tmp_path_factory.mktemp('par4')
    (path / 'short.yaml').write_text(f'/**: {{ros__parameters: {{duration: {DURATION}}}}}\n')
    s = DURATION / 40.0
    starts = {'motor1_85': 10.0, 'motor2_75': 15.0, 'motor3_80': 15.0, 'motor4_75': 30.0}
    (path / 'faults.yaml').write_text('plant: {ros__parameters: {faults: {'
                                      + ', '.join(f'{k}: {{start: {v * s}}}' for k, v in starts.items()) + '}}}\n')
    return path


@pytest.fixture(scope='module')
def runs(overlay):
    return {(c, law): analysis.analyse_timeseries(runner.run_files(files(c, law, overlay), 'numba'), series=True)
            for c in CASES for law in LAWS}


def rmse(runs, case, law, group):
    return np.degrees(runs[case, law][group]['rmse'])


@pytest.mark.parametrize('case', CASES)
@pytest.mark.parametrize('group', ['tracking', 'synchronization'])
def test_spd_tde_far_below_spd_below_pd(runs, case, group):
    """Every pair synchronizes better with SPD than with PD, and the joints track better on average; the coupling
    shares the errors out, so the joint PD tracks best (joint 1) may track up to 6 % worse with SPD."""
    pd, spd, tde = (rmse(runs, case, law, group) for law in LAWS)
    if group == 'synchronization':
        assert np.all(spd < pd), (pd, spd)
    assert spd.mean() < pd.mean() and np.all(spd < 1.06 * pd), (pd, spd)
    assert np.all(tde < 0.25 * spd), (spd, tde)


def test_pd_errors_are_tenths_of_a_degree_and_grow_with_load_and_faults(runs):
    pd = {c: rmse(runs, c, 'pd', 'tracking').mean() for c in CASES}
    assert 0.1 < pd['case1'] < 0.5
    assert pd['case2'] > pd['case1'] and pd['case3'] > pd['case1']    # 001: Tables 5, 7 above Table 3


@pytest.mark.parametrize('group', ['tracking', 'synchronization'])
def test_spd_tde_rides_through_the_loss_of_efficiency(runs, group):
    c1, c3 = rmse(runs, 'case1', 'spd_tde', group).mean(), rmse(runs, 'case3', 'spd_tde', group).mean()
    assert abs(c3 / c1 - 1.0) < 0.25, (c1, c3)
    assert [e['fault'] for e in runs['case3', 'spd_tde']['cabinet_events']] == [
        'motor1_85', 'motor2_75', 'motor3_80', 'motor4_75']


def test_healthy_runs_neither_diverge_nor_saturate_nor_trip(runs):
    for key, run in runs.items():
        h = run['health']
        assert not h['diverged'] and h['saturation_total'] == 0.0 and h['trips'] == [], (key, h)


def test_report_has_tables_3_to_8_in_degrees(runs, tmp_path):
    out = report.write_report(list(runs.values()), tmp_path)
    md = out['report'].read_text(encoding='utf-8')
    for n in range(3, 9):
        assert f'**Table {n}. Root-mean-square error' in md
    assert '| Controllers | Joints 1 and 2 | Joints 2 and 3 | Joints 3 and 4 | Joints 4 and 1 |' in md
    got = rmse(runs, 'case1', 'pd', 'tracking')
    assert f'| PD | {got[0]:.4f} [0.2493] | {got[1]:.4f} [0.2590] |' in md
    names = {p.name for p in out['figures']}
    assert {'fig7_joint_angles_case1.png', 'fig8_tracking_case1.png', 'fig9_synchronization_case1.png',
            'fig10_control_case1.png', 'fig11_tracking_case2.png', 'fig12_synchronization_case2.png',
            'fig13_tracking_case3.png', 'fig14_synchronization_case3.png'} <= names


def test_a_law_twice_in_one_case_is_told_apart_by_its_bag_and_alone_keeps_its_name(runs, tmp_path):
    paper, tuned = ({**runs['case1', 'pd'], 'path': str(tmp_path / f'pd_{name}.mcap')} for name in ('paper', 'tuned'))
    md = report.write_report([paper, tuned, runs['case2', 'pd']], tmp_path, figures=False)['report'].read_text()
    got = rmse(runs, 'case1', 'pd', 'tracking')
    for name in ('paper', 'tuned'):                              # a fair job's paper and tuned gains, one case
        assert f'| PD [pd_{name}] | {got[0]:.4f} [0.2493] |' in md
    assert f"| PD | {rmse(runs, 'case2', 'pd', 'tracking')[0]:.4f} [" in md


def test_printed_spd_tde_diverges_with_the_payload_and_the_report_says_so(overlay, tmp_path):
    """Table 2's SPD–TDE as printed (M̄ = 0.0006) on the plausible drive train, case 2: eq. 25 holds, yet it
    diverges (test_tde_stability: ρ > 1)."""
    cfg = load_run(files('case2', 'spd_tde', overlay) + [str(CONFIG / 'par4' / 'spd_tde_printed.yaml')])
    assert cfg.controller.tde_condition < 1.0                            # eq. 25 holds …
    ts = runner.run(cfg, 'numba')
    bag = write_timeseries_bag(ts, tmp_path / 'unstable.mcap', 'spd_tde')
    h = analysis.analyse(bag)['health']                                  # … and yet it diverges
    assert h['diverged'] and h['saturation_total'] > 0.1 and 'fatal_following_error' in h['trips']
    md = report.write_report([bag], tmp_path / 'rep', figures=False)['report'].read_text(encoding='utf-8')
    assert '| case2 | SPD–TDE | **YES** |' in md and 'fatal_following_error' in md


def test_drive_usage_is_the_motor_torque_against_its_ratings(runs, tmp_path):
    """RMS motor torque τ / (η n) against the HG-KN43's rated 1.3 N·m, motor speed against 3000 r/min, recomputed
    here from the run; the report's drive table has every run."""
    for key, run in runs.items():
        d, ts = run['drive'], run['timeseries']
        tau_m = ts.applied / (0.94 * 25)
        np.testing.assert_allclose(d['rms_of_rated'], np.sqrt(np.mean(tau_m ** 2, axis=0)) / 1.3, rtol=1e-12)
        speed = np.abs(np.diff(ts.q_meas, axis=0)).max(axis=0) / 0.005 * 25 * 60 / (2 * np.pi)
        np.testing.assert_allclose(d['peak_speed'], speed, rtol=1e-12)
        assert 0.01 < max(d['rms_of_rated']) < 0.5 and max(d['peak_speed']) < 3000.0, (key, d)
        assert max(d['peak_torque']) < 3.8
    md = report.write_report(list(runs.values()), tmp_path, figures=False)['report'].read_text(encoding='utf-8')
    assert '## Drive usage' in md and md.count('| case') >= 2 * len(runs)
