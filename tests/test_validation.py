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

"""Bad input gets a clear error before anything starts; property-based checks of validation and analysis."""
import io
import subprocess

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from parasync_core.params.reader import ConfigError
from parasync_core.setups import load_run
from parasync_record import analysis, bag_reader

import graph_runs as gr
from conftest import CONFIG

BASE = str(CONFIG / 'tapmp_sim.yaml')


KEYS = ['plant.viscous', 'plant.seed', 'plant.encoder_lsb', 'plant.substeps', 'controller.command_limit',
        'controller.gains.sc_dc.D', 'controller.law', 'trajectory.chunk_points', '/**.servo_period']
VALUES = st.one_of(st.none(), st.booleans(), st.integers(-5, 5), st.floats(allow_nan=True, allow_infinity=True),
                   st.text(max_size=5), st.lists(st.floats(-1e3, 1e3), max_size=4))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(key=st.sampled_from(KEYS), value=VALUES)
def test_any_single_mangled_value_loads_or_is_refused_with_its_key(tmp_path, key, value):
    node, _, name = key.partition('.') if not key.startswith('/**') else ('/**', '', key[4:])
    tree: dict = {}
    cur = tree
    *parents, leaf = name.split('.')
    for p in parents:
        cur = cur.setdefault(p, {})
    cur[leaf] = value
    f = tmp_path / 'mangled.yaml'
    f.write_text(yaml.safe_dump({node: {'ros__parameters': tree}}))
    try:
        cfg = load_run([BASE, str(f)])
    except ConfigError as exc:
        assert 'mangled.yaml' in str(exc) or 'differs' in str(exc)
        assert leaf in str(exc) or 'differs' in str(exc) or 'required' in str(exc)
    else:   # accepted values are usable numbers
        assert cfg.plant.params.servo_period > 0 and cfg.reference.chunk_points >= 1


@pytest.fixture(scope='module')
def small_bag(tmp_path_factory):
    from parasync_core.sim import runner
    from parasync_record.export import write_timeseries_bag
    tmp = tmp_path_factory.mktemp('bag')
    cfgs = gr.configs('sc_dc', gr.short_config(tmp, 0.02))
    folder = write_timeseries_bag(runner.run_files(cfgs), tmp / 'small', 'sc_dc', cfgs)
    return (folder / 'small_0.mcap').read_bytes()


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_analysis_of_a_mangled_bag_reports_or_refuses_never_crashes(tmp_path, small_bag, data):
    raw = bytearray(small_bag)
    kind = data.draw(st.sampled_from(['cut', 'flip', 'zero']))
    if kind == 'cut':
        raw = raw[:data.draw(st.integers(0, len(raw) - 1))]
    else:
        for _ in range(data.draw(st.integers(1, 8))):
            i = data.draw(st.integers(0, len(raw) - 1))
            raw[i] = (raw[i] ^ 0xFF) if kind == 'flip' else 0
    f = tmp_path / 'mangled.mcap'
    f.write_bytes(bytes(raw))
    try:
        ts = analysis.load_run(f)
    except (bag_reader.BagError, analysis.AnalysisError) as exc:
        assert str(exc)                                  # a message, not a traceback
    else:
        assert np.all(np.isfinite(ts.q_meas)) or ts.meta.get('warnings')
        if kind == 'cut':
            assert ts.meta['truncated'] or len(raw) == len(small_bag)
