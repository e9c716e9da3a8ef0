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

"""Real-time mode of both plants through the graph: the run completes and its servo counts reach the report.

Counts depend on the machine's load, so they are checked for consistency, not for a speed; so does the outcome: on
a starved machine the cabinet may trip on missed commands (exit 4), and then the servo counts must show the misses."""
import pytest

from parasync_record import analysis

import graph_runs as gr
from conftest import CONFIG

RUNS = {
    'tapmp': ([CONFIG / 'tapmp_sim.yaml', CONFIG / 'tapmp_realtime.yaml', CONFIG / 'laws' / 'sc_dc.yaml'], 0.5,
              500),
    'par4': ([CONFIG / 'par4_sim.yaml', CONFIG / 'par4' / 'case1.yaml', CONFIG / 'laws' / 'spd_tde.yaml',
              CONFIG / 'par4_realtime.yaml'], 2.0, 400),
}


@pytest.mark.parametrize('platform, deployment', [('tapmp', 'separate'), ('tapmp', 'composed'),
                                                   ('par4', 'separate')])
def test_realtime_run_completes_with_its_servo_counts_in_the_report(tmp_path, platform, deployment):
    files, duration, ticks = RUNS[platform]
    bag = tmp_path / f'{platform}.mcap'
    over = gr.short_config(tmp_path, duration, **{'graph.deployment': deployment})
    done = gr.run(bag, [*map(str, files), str(over)])
    assert done.returncode in (0, 4), done.stdout
    servo = analysis.load_run(bag).meta['servo']
    if done.returncode == 4:           # a loaded machine starved the wall-clock servo and the cabinet tripped on it
        assert 'cabinet: amplifiers disabled' in done.stdout and servo['missed_commands'] + servo['overruns'] > 0
    assert servo['ticks'] == ticks - 1                     # tick 0 waits for the controller, then the clock runs
    assert 0 <= servo['overruns'] <= servo['ticks'] and servo['missed_commands'] <= servo['ticks']
    assert servo['jitter_mean_us'] >= 0 and servo['busy_max_us'] > 0
    report = (tmp_path / f'{platform}.report' / 'report.md').read_text()
    assert '## Servo loop (real-time runs)' in report and f"| {servo['ticks']} | {servo['overruns']} |" in report
