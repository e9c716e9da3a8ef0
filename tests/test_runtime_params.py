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

"""Runtime gain changes go through the same validation, act from the next tick, and are recorded as events."""
import json

import numpy as np

from parasync_core import topics
from parasync_core.sim import runner
from parasync_record import analysis, bag_reader
from parasync_ros.ctl import Operator

import domains
import graph_runs as gr


def set_params(op: Operator, node: str, values: dict) -> list:
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter
    req = SetParameters.Request(parameters=[Parameter(k, value=v).to_parameter_msg() for k, v in values.items()])
    return op.call(SetParameters, f'/{node}/set_parameters', req).results


def call_trigger(op: Operator, name: str):
    from std_srvs.srv import Trigger
    return op.call(Trigger, name, Trigger.Request())


def tune_mid_run(tmp_path, monkeypatch, domain: int, read_only: dict, *overlays) -> tuple:
    """A 6 s SC–DC graph run (long enough, at ≈ 6,000 ticks/s, for a service client to discover it) in which a bad gain, a read-only key and then a good gain are set; returns the bag,
    the configuration files and the tick the good change took effect."""
    monkeypatch.setenv('PARASYNC_DOMAIN_ID', str(domain))
    bag = tmp_path / 'tuned.mcap'
    cfgs = gr.configs('sc_dc', gr.short_config(tmp_path, 6.0, **{'graph.progress_every': 0.2}), *overlays)
    op = Operator(domain)
    p = gr.start(bag, cfgs, '--no-analysis')
    try:
        gr.wait_for_progress(tmp_path / 'tuned.logs' / 'plant.log')
        bad = set_params(op, 'controller', {'gains.sc_dc.D': [200.0, -1.0, 200.0]})
        assert not bad[0].successful and \
            'gains.sc_dc.D: expected 3 finite numbers > 0 [1/s] (one per joint), got [200.0, -1.0, 200.0]' in bad[0].reason
        ro = set_params(op, 'controller', read_only)
        assert not ro[0].successful and 'read-only' in ro[0].reason
        ok = set_params(op, 'controller', {'gains.sc_dc.lambda_v': [300.0, 300.0, 200.0]})
        assert ok[0].successful, ok[0].reason
    finally:
        out, _ = p.communicate(timeout=120)
        op.close()
    assert p.returncode == 0, out
    events = [json.loads(m) for *_, m in bag_reader.read_messages(bag, topics=[topics.EVENTS])]
    changed = [e for e in events if e['event'] == 'parameters_changed']
    assert len(changed) == 1 and changed[0]['changes'] == {'gains.sc_dc.lambda_v': [300.0, 300.0, 200.0]}
    return bag, cfgs, changed[0]['tick']


def test_gain_change_mid_run_is_validated_applied_and_recorded(tmp_path, monkeypatch):
    bag, cfgs, k = tune_mid_run(tmp_path, monkeypatch, domains.claim(), {'law': 'apd_dc'})
    g, r = analysis.load_run(bag), runner.run_files(cfgs)
    assert 0 < k < len(r.t)
    np.testing.assert_array_equal(g.command[:k], r.command[:k])      # identical up to the change …
    assert not np.array_equal(g.command[k], r.command[k])            # … and the new gains act from tick k


def test_descriptors_carry_meaning_unit_range_and_read_only():
    import rclpy
    from rclpy.node import Node
    from parasync_core.params.reader import load_param_files
    from parasync_core.setups import declarations, platform_of
    from parasync_ros.params import redeclare_described
    from conftest import CONFIG
    flat = load_param_files([str(CONFIG / 'tapmp_sim.yaml')])['plant']
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domains.claim())
    try:
        node = Node('plant', context=ctx, parameter_overrides=[
            rclpy.parameter.Parameter(k, value=v) for k, v in flat.values.items()],
            automatically_declare_parameters_from_overrides=True)
        redeclare_described(node, flat, declarations('plant', platform_of(flat)), lambda key: False)
        d = node.describe_parameter('substeps')
        assert d.read_only and d.integer_range[0].from_value == 1 and 'RK4' in d.description
        d = node.describe_parameter('viscous')
        assert 'N·s/m' in d.description and d.read_only
        r = node.set_parameters([rclpy.parameter.Parameter('seed', value=3)])
        assert not r[0].successful                                 # read-only during a run
    finally:
        rclpy.try_shutdown(context=ctx)
