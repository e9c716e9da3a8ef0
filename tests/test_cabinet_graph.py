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

"""The cabinet's trips through the real node graph: watchdog after the controller dies, e-stop and re-enable."""
import json

import numpy as np

from parasync_core import topics
from parasync_core.sim.cabinet import EXIT_CABINET_STOPPED
from parasync_record import analysis, bag_reader

import domains
import graph_runs as gr
from parasync_ros.ctl import Operator
from test_runtime_params import call_trigger


def cabinet_events(bag):
    return [json.loads(m) for *_, m in bag_reader.read_messages(bag, topics=[topics.EVENTS])
            if json.loads(m)['event'] not in analysis.PROTOCOL_EVENTS]


def test_watchdog_disables_the_amplifiers_n_periods_after_the_controller_is_killed(tmp_path):
    bag = tmp_path / 'watchdog.mcap'
    rec = tmp_path / 'rec.yaml'
    rec.write_text('recorder: {ros__parameters: {timeout: 10.0}}\n'     # the dead controller never says goodbye
                   'plant: {ros__parameters: {safety: {command_wait: 1.0}}}\n')  # the plant gives it 1 s, not 60
    p = gr.start(bag, gr.configs('sc_dc', gr.short_config(tmp_path, 1.0, **{'graph.progress_every': 0.2,
                                                                  'graph.deployment': 'separate'}), rec),
                 '--no-analysis', '--keep-going')
    gr.wait_for_progress(tmp_path / 'watchdog.logs' / 'plant.log')
    gr.kill_node(tmp_path / 'watchdog.logs', 'controller_node')
    out, _ = p.communicate(timeout=120)
    assert p.returncode != 0 and 'controller_node exited' in out
    ev = cabinet_events(bag)
    missing = next(e for e in ev if e['event'] == 'command_missing')
    trip = next(e for e in ev if e['event'] == 'amplifiers_disabled')
    assert trip['reason'] == 'watchdog' and trip['tick'] == missing['tick'] + 9     # watchdog_ticks = 10
    assert trip['mode'] == 'brake'
    ts = analysis.load_run(bag)
    k = trip['tick']
    assert not ts.applied[k + 1:].any()                 # no amplifier force after the trip (braking, not driving)
    assert len(ts.t) == 10000                           # the plant ran to the end: the bag is complete and readable


def test_estop_and_reenable_through_the_plant_services(tmp_path, monkeypatch):
    domain = domains.claim()
    monkeypatch.setenv('PARASYNC_DOMAIN_ID', str(domain))
    bag = tmp_path / 'estop.mcap'
    faults = gr.CONFIG / 'tapmp_faults.yaml'
    op = Operator(domain)
    p = gr.start(bag, gr.configs('sc_dc', faults, gr.short_config(tmp_path, 6.0, **{'graph.progress_every': 0.2})),
                 '--no-analysis')
    try:
        gr.wait_for_progress(tmp_path / 'estop.logs' / 'plant.log')
        assert call_trigger(op, '/plant/fault/glitch').success
        assert call_trigger(op, '/plant/estop').success
        assert call_trigger(op, '/plant/enable').success
    finally:
        out, _ = p.communicate(timeout=120)
        op.close()
    assert p.returncode == EXIT_CABINET_STOPPED, out                    # completed, but e-stopped on the way
    assert '[run] cabinet: amplifiers disabled at tick' in out and ': estop' in out
    glitch = [e for e in cabinet_events(bag) if e.get('fault') == 'glitch']
    assert [e['event'] for e in glitch] == ['fault_injected', 'fault_cleared']
    assert glitch[1]['tick'] - glitch[0]['tick'] == 50                 # duration 5 ms at 10 kHz
    ev = [e for e in cabinet_events(bag) if e['event'] in ('estop', 'amplifiers_disabled', 'amplifiers_enabled')]
    assert [e['event'] for e in ev[:3]] == ['estop', 'amplifiers_disabled', 'amplifiers_enabled'], ev
    assert ev[1]['reason'] == 'estop' and ev[0]['tick'] == ev[1]['tick']
    off, on = ev[1]['tick'], ev[2]['tick']
    ts = analysis.load_run(bag)
    assert off < on and not ts.applied[off + 1:on + 1].any()       # braking, no amplifier force while off
    # the platform sagged while braking: re-enabling with a following error above the fatal level trips again
    # in the same tick, as a motion controller does (the event says why); otherwise the motors drive again
    if len(ev) > 3 and ev[3]['tick'] == on:
        assert ev[3]['reason'] == 'fatal_following_error'
    else:
        assert np.abs(ts.applied[on + 1]).max() > 0
