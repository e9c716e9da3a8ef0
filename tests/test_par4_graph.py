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

"""The Par4 through the real node graph: one short SPD–TDE run of case 3 equals the in-process runner bit for bit."""
import numpy as np

from parasync_core.sim import runner
from parasync_record import analysis

import graph_runs as gr
from conftest import CONFIG

FIELDS = ('t', 'q_meas', 'q_ref', 'qd_ref', 'qdd_ref', 'x_ref', 'xd_ref', 'xdd_ref', 'command', 'applied', 'x_true',
          'q_true')


def test_par4_graph_run_equals_the_in_process_runner(tmp_path):
    faults = tmp_path / 'faults.yaml'     # case 3's schedule (10, 15, 30 of 40 s) compressed into the 1 s run
    faults.write_text('plant: {ros__parameters: {faults: {motor1_85: {start: 0.25}, motor2_75: {start: 0.375}, '
                      'motor3_80: {start: 0.375}, motor4_75: {start: 0.75}}}}\n')
    cfgs = [str(CONFIG / 'par4_sim.yaml'), str(CONFIG / 'par4' / 'case3.yaml'), str(CONFIG / 'laws' / 'spd_tde.yaml'),
            str(gr.short_config(tmp_path, 1.0)), str(faults)]
    bag = tmp_path / 'par4.mcap'
    done = gr.run(bag, cfgs)
    assert done.returncode == 0, done.stdout
    g, r = analysis.load_run(bag), runner.run_files(cfgs)
    assert len(g.t) == len(r.t) == 200 and g.q_meas.shape == (200, 4)
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(g, f), getattr(r, f), err_msg=f)
    assert (g.meta['platform'], g.meta['scenario'], g.meta['rig']['L1']) == ('par4', 'case3', 0.181)
    assert g.meta['command_limit'] == [8.0] * 4
    faults_seen = [(e['tick'], e['fault']) for e in g.meta['cabinet_events'] if e['event'] == 'fault_injected']
    assert faults_seen == [(e['tick'], e['fault']) for e in r.meta['events'] if e['event'] == 'fault_injected']
    assert faults_seen == [(50, 'motor1_85'), (75, 'motor2_75'), (75, 'motor3_80'), (150, 'motor4_75')]
    assert 'Table 7. Root-mean-square error of the tracking error' in done.stdout
