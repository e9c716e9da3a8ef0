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

"""parasync-tune: a tiny robust tuning improves on its start and meets its constraints, Dask workers give the
serial trials, and the tuned overlay runs through the node graph to the in-process numbers."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
import yaml

import graph_runs as gr
from conftest import CONFIG
from parasync_core.params.reader import ConfigError
from parasync_core.params.reader import Overlay
from parasync_core.setups import RunConfig, load_run
from parasync_core.sim import runner
from parasync_record import analysis, sim_cli
from parasync_core import loop, setups
from parasync_tune import sweep, tune_cli, tune_spec, tuner
from parasync_tune.evaluate import row_of

DURATION = 0.05
BASE = [str(CONFIG / 'tapmp_sim.yaml'), str(CONFIG / 'laws' / 'apd_dc.yaml')]
CONSTRAINTS = {'ripple_rms': {'relative': 2.0}, 'gain_margin_db': 6.0, 'phase_margin_deg': 25.0, 'no_trip': True}
FILTER = 'controller.output_filter.cutoff'
WITH_FILTER = {'settings': {FILTER: [500.0, 4000.0]},    # tuned in Hz beside the gains; the base has no filter
               'per_joint': False, 'budget': {'trials': 12, 'batch': 4, 'seed': 2}}


def write_tuning(path: Path, **over) -> Path:
    doc = {'base': BASE, 'set': {'shared.duration': DURATION},
           'gains': {'apd_dc': {'kp': [0.25, 4.0], 'kv': [0.25, 4.0]}},
           'plants': {'design': 'lhs', 'samples': 3, 'seed': 3,
                      'vary': {'plant.body.m2': {'range': [0.95, 1.05], 'scale': True},
                               'plant.command_delay': {'values': [1, 2]}}},
           'constraints': CONSTRAINTS, 'budget': {'trials': 8, 'batch': 4, 'seed': 2}}
    doc.update(over)
    path.write_text(yaml.safe_dump(doc))
    return path


@pytest.fixture(scope='module')
def tuned(tmp_path_factory) -> Path:
    tmp = tmp_path_factory.mktemp('tune')
    assert tune_cli.main([str(write_tuning(tmp / 'tune.yaml', **WITH_FILTER)), '-o', str(tmp / 'out'),
                          '--serial']) == 0
    return tmp / 'out'


def test_a_tiny_tuning_improves_on_its_start_and_meets_every_constraint(tuned):
    trials = pq.read_table(tuned / 'trials.parquet').to_pylist()
    base = trials[0]
    assert [t['trial'] for t in trials] == list(range(12))
    assert base['factor.kp'] == base['factor.kv'] == 1.0                                   # the starting point
    assert base[f'setting.{FILTER}'] is None                 # … with the base files' filter (none), judged alone
    assert all(500.0 <= t[f'setting.{FILTER}'] <= 4000.0 for t in trials[1:])
    record = yaml.safe_load((tuned / 'tuning.yaml').read_text())
    best = trials[record['best_trial']]
    assert best['feasible'] and best['objective'] < base['objective']
    assert best['objective'] == min(t['objective'] for t in trials if t['feasible'])
    # the constraints, from the tuned gains' own rows on every plant
    rows = [r for r in pq.read_table(tuned / 'plants.parquet').to_pylist() if r['gains'] == 'tuned']
    assert len(rows) == 3
    assert min(r[f'loop.gain_db.{j}'] for r in rows for j in (1, 2, 3)) >= 6.0
    assert min(r[f'loop.phase_deg.{j}'] for r in rows for j in (1, 2, 3)) >= 25.0
    assert max(r['loop.spectral_radius'] for r in rows) < 1.0
    assert not any(r['stopped'] or r['diverged'] for r in rows)
    ripple = np.mean([max(r[f'ripple.rms.{j}'] for j in (1, 2, 3)) for r in rows])
    assert ripple == pytest.approx(best['ripple'], rel=1e-15) and ripple <= record['ripple_limit']
    assert record['ripple_limit'] == pytest.approx(2.0 * base['ripple'], rel=1e-15)
    overlay = yaml.safe_load((tuned / 'tuned.yaml').read_text())['controller']['ros__parameters']
    assert overlay['law'] == 'apd_dc'
    assert overlay['gains']['apd_dc']['kp'] == [best[f'gain.kp.{j}'] for j in (1, 2, 3)]
    assert overlay['output_filter']['cutoff'] == best[f'setting.{FILTER}']
    report = (tuned / 'report.md').read_text()
    assert '## Gains' in report and '| tuned |' in report
    for png in ('convergence.png', 'pareto.png', 'robustness.png'):
        assert (tuned / png).stat().st_size > 1000


def test_two_dask_workers_give_the_serial_trials_bit_for_bit(tuned, tmp_path):
    pytest.importorskip('distributed')
    spec = write_tuning(tmp_path / 'tune.yaml', **WITH_FILTER)
    assert tune_cli.main([str(spec), '-o', str(tmp_path / 'out'), '--workers', '2']) == 0
    a = pq.read_table(tuned / 'trials.parquet')
    b = pq.read_table(tmp_path / 'out' / 'trials.parquet')
    assert a.equals(b)
    assert (tuned / 'tuned.yaml').read_text() != '' and \
        (tmp_path / 'out' / 'tuned.yaml').read_text().split('\n', 3)[3] == \
        (tuned / 'tuned.yaml').read_text().split('\n', 3)[3]          # the same gains (the header names the file)


def test_the_tuned_overlay_checks_and_its_graph_run_is_the_in_process_run(tuned, tmp_path, capsys):
    short = gr.short_config(tmp_path, DURATION)
    cfgs = BASE + [str(short), str(tuned / 'tuned.yaml')]
    assert sim_cli.main(['--check', *cfgs]) == 0
    assert 'law apd_dc, 500 ticks' in capsys.readouterr().out
    done = gr.run(tmp_path / 'tuned.mcap', cfgs)
    assert done.returncode == 0, done.stdout
    g = analysis.load_run(tmp_path / 'tuned.mcap')
    cfg = load_run(cfgs)
    r = runner.run(cfg, 'numba')
    for f in ('q_meas', 'q_ref', 'command', 'applied'):
        np.testing.assert_array_equal(getattr(g, f), getattr(r, f), err_msg=f)
    # and the in-process number is the tuning's own nominal evaluation of those gains
    nominal = row_of(cfg, r)
    report = (tuned / 'report.md').read_text()
    want = ', '.join(f'{nominal[f"tracking.mae.{j}"]:.4g}' for j in (1, 2, 3))
    assert '| tracking.mae | ' in report and want in report


@pytest.mark.parametrize('change, needle', [
    ({'gains': {'sc_dc': {'lambda_p': [0.5, 2.0]}}}, 'gains: expected a search space for apd_dc'),
    ({'gains': {'apd_dc': {'kq': [0.5, 2.0]}}}, 'gains.apd_dc.kq: expected a gain of the law (kp, kv, K_T1)'),
    ({'gains': {'apd_dc': {'kp': [2.0, 0.5]}}}, 'gains.apd_dc.kp: expected [low, high] factors'),
    ({'constraints': {'phase_margin': 45}}, 'constraints.phase_margin: expected one of'),
    ({'objective': {'statistic': 'median'}}, 'objective.statistic: expected one of mean, quantile'),
    ({'objective': {'weights': {'tracking.maxe': 1.0}}}, 'stat one of std, mae, rmse'),
    ({'set': {'controller.gains.apd_dc.kp': [1.0, 1.0, 1.0]}}, 'set.controller.gains.apd_dc.kp: expected no gain'),
    ({'plants': {'vary': {'controller.gains.apd_dc.kv': {'range': [0.5, 2.0], 'scale': True}}}},
     'plants.vary.controller.gains.apd_dc.kv: expected no gain'),
    ({'budget': {'trials': 0}}, 'budget.trials: expected an integer ≥ 1'),
    ({'settings': {'controller.output_filter.cutof': [1.0, 2.0]}},
     "settings.controller.output_filter.cutof: controller has no parameter 'output_filter.cutof'"),
    ({'settings': {'plant.viscous': [1.0, 2.0]}}, 'settings.plant.viscous: expected a decimal controller key'),
    ({'settings': {FILTER: [2.0, 1.0]}}, f'settings.{FILTER}: expected [low, high] with 0 < low < high'),
    ({'plants': {'vary': {'plant.mass': {'values': [1.0]}}}},
     "plants.vary.plant.mass: plant has no parameter 'mass' on tapmp"),
])
def test_bad_tunings_are_refused_in_one_line(tmp_path, change, needle):
    path = write_tuning(tmp_path / 't.yaml', **change)
    with pytest.raises(ConfigError) as exc:
        tune_spec.load(path)
    assert str(path) in str(exc.value) and needle in str(exc.value) and '\n' not in str(exc.value)


def test_an_existing_output_is_refused_before_any_run(tuned, tmp_path, capsys):
    spec = write_tuning(tmp_path / 'tune.yaml')
    assert tune_cli.main([str(spec), '-o', str(tuned), '--serial']) == 2
    assert 'exists (a tuning never overwrites' in capsys.readouterr().err


def test_the_fair_report_compares_the_laws_at_the_same_ripple(tuned, tmp_path):
    from parasync_tune import fair
    run = tmp_path / 'run'
    run.mkdir()
    (run / 'tune_apd_dc').symlink_to(tuned)
    spec = write_tuning(tmp_path / 'tune.yaml', gains={'pd': {'kp': [0.25, 4.0], 'kd': [0.25, 4.0]}})
    status = tune_cli.main([str(spec), '--law', 'pd', '-o', str(run / 'tune_pd'), '--serial'])
    assert status in (0, tune_cli.EXIT_NONE_FEASIBLE)      # a law none of whose candidates qualifies is reported
    files = fair.run_files(str(spec), 'pd', run / 'pd.yaml')
    assert sim_cli.main(['--check', *files]) == 0                     # the graph run's files: law pd, 500 ticks
    assert fair.main(['report', str(run), 'apd_dc', 'pd']) == 0
    text = (run / 'fair.md').read_text()
    apd, pd = (pq.read_table(run / f'tune_{law}' / 'trials.parquet').to_pylist() for law in ('apd_dc', 'pd'))
    r = apd[0]['ripple']                                               # the first law's paper ripple
    for rows, law in ((apd, 'apd_dc'), (pd, 'pd')):
        best = fair.best_within(rows, r)
        assert best is None or (best['feasible'] and best['ripple'] <= r)
        cell = f'| 1R | {law} | {best["trial"]} |' if best else f'| 1R | {law} | — |'
        assert cell in text
        if best:                                   # its per-joint means over the plants, in the objective's statistic
            line = next(s for s in text.splitlines() if s.startswith(cell))
            assert line.split(' | ')[4] == fair._vec(fair.per_joint(best, 'tracking', 'mae'), 1e6)
            assert len(fair.per_joint(best, 'tracking', 'mae')) == 3
    assert ('| pd | tuned | no feasible candidate of 8: ' in text) == (status == tune_cli.EXIT_NONE_FEASIBLE)
    assert fair.main(['report', str(run), 'apd_dc', 'pd']) == 2        # never overwritten


def test_a_law_without_a_feasible_candidate_is_told_what_kept_them_out():
    from parasync_tune import fair
    met, trip, margin = ({'no_trip': 0.0, 'phase_margin_deg': 0.0}, {'no_trip': 3.0, 'phase_margin_deg': -1.0},
                         {'no_trip': 0.0, 'phase_margin_deg': 5.0})
    rows = [{f'violation.{k}': v for k, v in r.items()} for r in (trip, trip, margin, met | {'no_trip': 1.0})]
    assert fair.shortfall(rows) == ('no feasible candidate of 4: no_trip met by 1 (3 met every other); '
                                    'phase_margin_deg met by 3 (1 met every other)')


def test_the_trials_keep_the_per_joint_means_of_every_statistic_an_objective_may_weigh():
    rows = [{f'{g}.{s}.{j}': 10.0 * p + j for g in ('tracking', 'synchronization') for s in ('mae', 'rmse', 'std')
             for j in (1, 2)} | {'loop.gain_db.1': 9.0} for p in (1, 2)]
    means = tuner.plant_means_of(rows)
    for s in ('mae', 'rmse', 'std'):                       # 000 weighs MAE, 001 (config/tuning/par4.yaml) RMSE
        assert [means[f'mean.tracking.{s}.{j}'] for j in (1, 2)] == [16.0, 17.0]
    assert not any('loop' in k for k in means)


def test_the_par4_description_delays_only_the_can_joints_as_the_rig_does(tmp_path):
    """The Par4's command delay is the CAN hop to the slave board's joints 3–4: every perturbed plant delays
    joints 1–2 by 0 ticks and joints 3–4 alike by 1 or 2 (half the plants each); the fair job's graph runs get
    the nominal rig, [0, 0, 1, 1]."""
    from parasync_tune import fair
    path = CONFIG / 'tuning' / 'par4.yaml'
    t = tune_spec.load(path, 'pd')
    plants = t.candidate(t.base_gains)
    delays = [list(load_run([*plants.base.files, plants.overlay(i, p)]).plant.params.delay)
              for i, p in enumerate(plants.points())]
    assert len(delays) == 64
    assert sorted(map(tuple, delays)) == [(0, 0, 1, 1)] * 32 + [(0, 0, 2, 2)] * 32
    files = fair.run_files(str(path), 'pd', tmp_path / 'pd.yaml')
    assert list(load_run(files).plant.params.delay) == [0, 0, 1, 1]


def par4_loop(law: str, factors: dict, ticks: int) -> RunConfig:
    """config/par4_sim.yaml with ``law``'s Table 2 gains (as configured) scaled and the CAN hop's delay."""
    table2 = yaml.safe_load((CONFIG / 'par4_sim.yaml').read_text())['controller']['ros__parameters']['gains'][law]
    gains = {k: [g * factors.get(k, 1.0) for g in v] for k, v in table2.items()}
    doc = {'plant': {'ros__parameters': {'command_delay': [0, 0, ticks, ticks]}},
           'controller': {'ros__parameters': {'law': law, 'gains': {law: gains}}}}
    return load_run([str(CONFIG / 'par4_sim.yaml'), Overlay('par4', doc)])


def test_the_par4_ranges_hold_the_45_degree_loops_where_pd_sags_past_its_limit_and_tde_holds():
    """Why config/tuning/par4.yaml reaches ×0.005 of Table 2's stiffness: with the CAN hop's 2 ticks, PD meets
    6 dB / 45° near ×0.02 of its K_P and nowhere at ×0.25 (K_D ×0.25–2); a PD that soft lets gravity and Coulomb
    friction pull the arms past the 5° following limit, while SPD–TDE's delayed estimate holds them."""
    def margins(law, factors, ticks):
        lp = loop.linearize(par4_loop(law, factors, ticks))
        m = lp.margins()
        return lp.spectral_radius, min(x.gain_db for x in m), min(x.phase_deg for x in m)
    for ticks in (1, 2):
        rho, gm, pm = margins('pd', {'kp': 0.02, 'kd': 0.5}, ticks)
        assert rho < 1.0 and gm >= 6.0 and pm >= 45.0
    assert all(margins('pd', {'kp': 0.25, 'kd': kd}, 2)[2] < 45.0 for kd in (0.25, 0.5, 1.0, 2.0))
    soft = runner.run(par4_loop('pd', {'kp': 0.02, 'kd': 0.5}, 2), 'numba')
    assert soft.meta['cabinet']['trip'] == 'fatal_following_error'
    tde = {'kp_star': 0.05, 'kd_star': 0.1, 'M_bar': 0.25}
    rho, gm, pm = margins('spd_tde', tde, 2)
    assert rho < 1.0 and gm >= 6.0 and pm >= 45.0
    held = runner.run(par4_loop('spd_tde', tde, 2), 'numba')
    assert held.meta['cabinet']['trip'] is None
    assert np.max(np.abs(held.q_ref - held.q_meas)) < np.radians(5.0)


def test_a_constraint_given_on_the_command_line_overrides_the_file(tmp_path):
    t = tune_spec.with_constraints(tune_spec.load(write_tuning(tmp_path / 't.yaml')), ['phase_margin_deg=30'])
    assert t.constraints['phase_margin_deg'] == 30 and t.constraints['gain_margin_db'] == 6.0
    with pytest.raises(ConfigError, match=r'--constraint: constraints.phase_margn_deg: expected one of'):
        tune_spec.with_constraints(t, ['phase_margn_deg=30'])
    with pytest.raises(ConfigError, match=r'--constraint: constraints.gain_margin_db: expected a number'):
        tune_spec.with_constraints(t, ['gain_margin_db=high'])


def test_a_candidate_a_node_would_refuse_is_judged_infeasible_and_the_tuning_goes_on(tmp_path):
    """001 eq. 25 (‖I − M⁻¹M̄‖ < 1, checked when the controller is built) refuses an M̄ above about twice the
    robot's inertia: such a candidate is not run, it is infeasible with its reason, and the study completes."""
    par4 = [str(CONFIG / 'par4_sim.yaml'), str(CONFIG / 'par4' / 'case1.yaml'), str(CONFIG / 'laws' / 'spd_tde.yaml')]
    spec = write_tuning(tmp_path / 't.yaml', base=par4, gains={'spd_tde': {'M_bar': [0.5, 4.0]}}, per_joint=False,
                        plants={'design': 'grid', 'vary': {'plant.seed': {'values': [1, 2]}}},
                        constraints={'ripple_rms': {'relative': 100.0}, 'gain_margin_db': 0.0,
                                     'phase_margin_deg': 0.0, 'no_trip': False},
                        budget={'trials': 8, 'batch': 4, 'seed': 1})
    status = tune_cli.main([str(spec), '--law', 'spd_tde', '-o', str(tmp_path / 'out'), '--serial'])
    assert status in (0, tune_cli.EXIT_NONE_FEASIBLE)
    trials = pq.read_table(tmp_path / 'out' / 'trials.parquet').to_pylist()
    assert len(trials) == 8 and trials[0]['refused'] == ''
    refused = [t for t in trials if t['refused']]
    assert refused, 'no candidate crossed eq. 25: widen the M̄ range'
    for t in refused:
        assert not t['feasible'] and t['violation.configuration'] > 0 and 'M_bar' in t['refused']
        assert t['factor.M_bar'] > 1.5                       # configured M̄ = 0.0048 ≈ 1.3× the inertia
    assert all(t['factor.M_bar'] < 2.5 for t in trials if not t['refused'])


def test_each_plant_of_a_candidate_is_loaded_once_and_its_checked_configurations_give_the_rows(tmp_path, monkeypatch):
    """The refusal check's configurations are the ones evaluated (in process): one load per plant and candidate,
    and the rows those configurations give are the rows of configurations loaded again, bit for bit."""
    t = tune_spec.load(write_tuning(tmp_path / 't.yaml', budget={'trials': 4, 'batch': 4, 'seed': 2}))
    c = t.candidate(t.base_gains)
    pts = c.points()
    cfgs, why = tuner.validated(c)
    assert why == '' and len(cfgs) == len(pts) == 3
    assert sweep.evaluate(c, range(3), pts, cfgs) == sweep.evaluate(c, range(3), pts)
    loads = []
    real = setups.load_run
    monkeypatch.setattr(setups, 'load_run', lambda files: loads.append(1) or real(files))
    study = tuner.tune(t, tuner.Evaluator(), progress=lambda line: None)
    assert len(study.trials) == 4 and all(not j.refused for j in study.trials)
    assert len(loads) == 4 * 3
