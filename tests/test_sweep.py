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

"""parasync-sweep: designs, overlays, the Parquet table, resuming, and Dask workers giving the serial rows."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
import yaml

from conftest import ROOT
from parasync_core.params.reader import ConfigError
from parasync_core.setups import load_run
from parasync_tune import spec, sweep, sweep_cli
from parasync_tune.design import Dimension, points
from parasync_tune.table import ResultDir, TableError
from parasync_tune.variation import Base, parse_key

BASE = [str(ROOT / 'config' / 'tapmp_sim.yaml'), str(ROOT / 'config' / 'laws' / 'sc_dc.yaml')]


def write_sweep(tmp_path: Path, **over) -> Path:
    doc = {'base': BASE, 'set': {'shared.duration': 0.05}, 'design': 'lhs', 'samples': 6, 'seed': 3,
           'vary': {'plant.body.m2': {'range': [0.95, 1.05], 'scale': True},
                    'plant.viscous': {'range': [0.5, 2.0], 'scale': True, 'log': True},
                    'plant.command_delay': {'values': [1, 2]},
                    'plant.seed': {'range': [1, 1000]}},
           'plots': [{'metric': 'tracking.mae.2', 'x': 'plant.body.m2'}]}
    doc.update(over)
    path = tmp_path / 'sweep.yaml'
    path.write_text(yaml.safe_dump(doc))
    return path


# --- designs -------------------------------------------------------------------------------------------------

def test_grid_is_every_combination_in_order():
    a = Dimension(parse_key('plant.body.m2'), (1.0, 2.0))
    b = Dimension(parse_key('plant.body.mp'), low=1.0, high=4.0, steps=3, log=True)
    pts = points('grid', [a, b], 0, 0)
    assert [p[0] for p in pts] == [1.0, 1.0, 1.0, 2.0, 2.0, 2.0]
    assert [p[1] for p in pts] == pytest.approx([1.0, 2.0, 4.0] * 2, rel=1e-15)


def test_latin_hypercube_puts_one_point_in_every_stratum():
    dims = [Dimension(parse_key('plant.body.m2'), low=0.0, high=1.0),
            Dimension(parse_key('plant.body.mp'), low=10.0, high=20.0)]
    pts = np.array(points('lhs', dims, 50, 7))
    assert sorted(np.floor(pts[:, 0] * 50).astype(int)) == list(range(50))
    assert sorted(np.floor((pts[:, 1] - 10.0) / 10.0 * 50).astype(int)) == list(range(50))
    assert points('lhs', dims, 50, 7) == points('lhs', dims, 50, 7)      # a pure function of its description
    assert points('lhs', dims, 50, 8) != points('lhs', dims, 50, 7)


def test_integer_ranges_include_both_ends():
    d = Dimension(parse_key('plant.seed'), low=1, high=3, integer=True)
    got = {v for (v,) in points('random', [d], 400, 0)}
    assert got == {1, 2, 3} and all(isinstance(v, int) for v in got)


# --- overlays --------------------------------------------------------------------------------------------------

def test_overlay_scales_every_joint_or_one_and_keeps_rcl_types(tmp_path):
    base = Base(BASE)
    ov = base.overlay('t', {parse_key('plant.viscous'): 2.0, parse_key('plant.viscous[2]'): 0.5,
                            parse_key('plant.body.m2'): 1.1, parse_key('plant.command_delay[3]'): 2},
                      {parse_key('plant.viscous'): True, parse_key('plant.viscous[2]'): True,
                       parse_key('plant.body.m2'): True})
    p = ov.doc['plant']['ros__parameters']
    assert p['viscous'] == [0.6, 1.2 * 2.0 * 0.5, 0.7]          # ×2 everywhere, then joint 2 ×0.5
    assert p['body'] == {'m2': 2.03 * 1.1} and p['command_delay'] == [1, 1, 2]
    cfg = load_run(BASE + [ov])
    assert list(cfg.plant.params.viscous) == [0.6, 1.2, 0.7] and list(cfg.plant.params.delay) == [1, 1, 2]
    f = tmp_path / 'overlay.yaml'                                  # the same overlay as a file: the same run
    f.write_text(ov.yaml())
    assert load_run(BASE + [str(f)]).plant.params == cfg.plant.params


def test_shared_and_gain_keys_reach_their_sections():
    base = Base(BASE)
    ov = base.overlay('t', {parse_key('shared.trajectory.radius'): 0.005,
                            parse_key('controller.gains.sc_dc.D'): 2.0},
                      {parse_key('controller.gains.sc_dc.D'): True})
    cfg = load_run(BASE + [ov])
    assert cfg.plant.trajectory.radius == cfg.reference.trajectory.radius == 0.005
    assert list(cfg.controller.values['D']) == [400.0, 400.0, 400.0]


@pytest.mark.parametrize('key, needle', [
    ('plant.nonsense', "plant has no parameter 'nonsense'"),
    ('pump.viscous', 'is not <section>.<parameter>'),
    ('plant.viscous[4]', 'a joint 1 … 3'),
    ('plant.seed[1]', 'needs a per-joint array'),
])
def test_bad_keys_are_refused_naming_file_and_key(tmp_path, key, needle):
    path = write_sweep(tmp_path, vary={key: {'values': [1]}})
    with pytest.raises(ConfigError) as exc:
        spec.load(path)
    assert f'{path}: vary.{key}:' in str(exc.value) and needle in str(exc.value)
    assert '\n' not in str(exc.value)


def test_a_value_a_node_would_refuse_is_refused_before_any_run(tmp_path, capsys):
    path = write_sweep(tmp_path, vary={'plant.viscous': {'values': [-1.0]}}, plots=[])
    assert sweep_cli.main([str(path), '-o', str(tmp_path / 'out'), '--serial']) == 2
    err = capsys.readouterr().err
    assert f'{path}#run0: plant.viscous: expected 3 finite numbers ≥ 0' in err
    assert not (tmp_path / 'out').exists()


def test_scaling_an_integer_is_refused(tmp_path):
    path = write_sweep(tmp_path, vary={'plant.command_delay': {'values': [1, 2], 'scale': True}})
    with pytest.raises(ConfigError, match=r'vary.plant.command_delay.scale: expected a decimal parameter'):
        spec.load(path)


@pytest.mark.parametrize('over, needle', [
    ({'metrics': ['ripple'], 'plots': [{'metric': 'tracking.mae.2', 'x': 'plant.body.m2'}]},
     "plots[0].metric: expected a column the metrics list keeps (ripple), got 'tracking.mae.2'"),
    ({'plots': [{'metric': 'loop.phase_deg.1', 'x': 'plant.body.m2'}]},
     "plots[0].metric: expected a loop column with linear: true, got 'loop.phase_deg.1'"),
])
def test_a_plot_of_a_column_the_table_will_not_have_is_refused_before_any_run(tmp_path, capsys, over, needle):
    path = write_sweep(tmp_path, **over)
    assert sweep_cli.main([str(path), '-o', str(tmp_path / 'out'), '--serial']) == 2
    assert f'{path}: {needle}' in capsys.readouterr().err
    assert not (tmp_path / 'out').exists()


@pytest.mark.parametrize('path', sorted((ROOT / 'config' / 'sweeps').glob('*.yaml')), ids=lambda p: p.name)
def test_every_shipped_sweep_and_each_of_its_runs_validates(path):
    s = spec.load(path)
    assert len(sweep.check(s)) == len(s.points()) > 0


# --- the table, resuming, the cluster -----------------------------------------------------------------------

def test_serial_sweep_writes_one_row_per_run_with_inputs_metrics_and_outcome(tmp_path):
    path = write_sweep(tmp_path)
    assert sweep_cli.main([str(path), '-o', str(tmp_path / 'out'), '--serial']) == 0
    table = pq.read_table(tmp_path / 'out' / 'rows').sort_by('run')
    assert table.column('run').to_pylist() == list(range(6))
    sw = spec.load(path)
    assert [tuple(r[d.key.text] for d in sw.dims) for r in table.to_pylist()] == sw.points()
    for col in ('tracking.mae.3', 'synchronization.rmse.1', 'task.mae.3', 'effort.rms.1', 'effort.peak.2',
                'ripple.rms.3', 'stopped', 'first_stop', 'diverged'):
        assert col in table.column_names
    row = table.to_pylist()[2]                         # the row equals the same run made by hand
    cfg = load_run(sw.base.files + [sw.overlay(2, sw.points()[2])])
    from parasync_core.sim import runner
    ts = runner.run(cfg, 'numba')
    # (to rounding: numpy sums a column of a 2-D array in another order than the same values alone)
    assert row['tracking.mae.1'] == pytest.approx(np.mean(np.abs(ts.q_ref[:, 0] - ts.q_meas[:, 0])), rel=1e-13)
    assert row['effort.peak.3'] == np.max(np.abs(ts.applied[:, 2]))
    assert row['ripple.rms.2'] == pytest.approx(np.sqrt(np.mean(np.diff(ts.applied[:, 1]) ** 2)), rel=1e-13)
    assert (tmp_path / 'out' / 'plots' / 'tracking.mae.2__plant.body.m2.png').stat().st_size > 1000
    record = yaml.safe_load((tmp_path / 'out' / 'sweep.yaml').read_text())
    assert record['digest'] == sw.digest and set(record['base']) == set(BASE)


def test_a_resumed_sweep_computes_only_the_missing_rows(tmp_path):
    path = write_sweep(tmp_path, samples=8)
    sw = spec.load(path)
    out = ResultDir(tmp_path / 'out', spec.dump(sw), sw.digest)
    first = sweep.run(sw, out, progress=lambda s: None)
    assert (first.total, first.skipped, first.computed) == (8, 0, 8)
    full = out.table()
    parts = sorted(out.rows.glob('part-*.parquet'))
    assert [p.name for p in parts] == [f'part-00000{i}.parquet' for i in (0, 2, 4, 6)]   # batches of 2 runs
    for p in parts[1:3]:
        p.unlink()                                     # a sweep killed before these were written
    said = []
    again = sweep.run(spec.load(path), ResultDir(tmp_path / 'out', spec.dump(sw), sw.digest), progress=said.append)
    assert (again.skipped, again.computed) == (4, 4)
    assert said[0] == f'[sweep] resuming: 4 of 8 runs in {out.rows}, 4 to compute'
    assert out.table().equals(full)
    nothing = sweep.run(sw, out, progress=lambda s: None)
    assert nothing.computed == 0 and out.table().equals(full)


def test_another_sweep_or_a_foreign_directory_is_refused(tmp_path, capsys):
    path = write_sweep(tmp_path)
    assert sweep_cli.main([str(path), '-o', str(tmp_path / 'out'), '--serial']) == 0
    (tmp_path / 'other').mkdir()
    other = write_sweep(tmp_path / 'other', seed=4)
    assert sweep_cli.main([str(other), '-o', str(tmp_path / 'out'), '--serial']) == 2
    assert 'holds another sweep' in capsys.readouterr().err
    foreign = tmp_path / 'foreign'
    foreign.mkdir()
    (foreign / 'notes.txt').write_text('mine')
    with pytest.raises(TableError, match='not empty and holds no sweep.yaml'):
        ResultDir(foreign, 'x', 'y')
    assert (foreign / 'notes.txt').read_text() == 'mine' and len(list(foreign.iterdir())) == 1


@pytest.mark.graph
def test_two_dask_workers_give_the_serial_rows_bit_for_bit(tmp_path):
    pytest.importorskip('distributed')
    path = write_sweep(tmp_path, samples=8)
    assert sweep_cli.main([str(path), '-o', str(tmp_path / 'serial'), '--serial']) == 0
    assert sweep_cli.main([str(path), '-o', str(tmp_path / 'dask'), '--workers', '2']) == 0
    a = pq.read_table(tmp_path / 'serial' / 'rows').sort_by('run')
    b = pq.read_table(tmp_path / 'dask' / 'rows').sort_by('run')
    assert a.num_rows == 8 and a.equals(b)
    assert all(math.isfinite(v) for v in a.column('tracking.mae.1').to_pylist())
