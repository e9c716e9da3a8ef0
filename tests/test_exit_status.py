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

"""The exit status says how a run ended: 0 only when it completed with the amplifiers enabled throughout, 4 when
it completed but the cabinet disabled them (the first stop printed: tick, time, reason, motor), in-process and
through the graph alike (tests/test_faults_table.py: a tripped graph run, every way a run can be ended); a job counts
such a run as a result, not a failure."""
import subprocess

import graph_runs as gr
from conftest import CONFIG, ROOT, venv_bin
from parasync_core.sim.cabinet import first_stop


def test_the_first_stop_is_described_in_one_line():
    events = [{'event': 'fault_injected', 'tick': 3, 't': 3e-4},
              {'event': 'amplifiers_disabled', 'tick': 7, 't': 7e-4, 'reason': 'soft_limit', 'motors': [1, 3]},
              {'event': 'amplifiers_disabled', 'tick': 9, 't': 9e-4, 'reason': 'estop'}]
    assert first_stop(events) == 'amplifiers disabled at tick 7 (t = 0.0007 s): soft_limit, motors 1, 3'
    assert first_stop(events[:1]) is None and first_stop([]) is None


def test_parasync_sim_exits_0_for_a_run_without_a_stop(tmp_path):   # 4 for a trip: tests/test_faults_table.py
    clean = subprocess.run([venv_bin('parasync-sim'), '--engine', 'numba', str(CONFIG / 'tapmp_sim.yaml'),
                            str(gr.short_config(tmp_path, 0.05))], capture_output=True, text=True, timeout=300)
    assert clean.returncode == 0, clean.stderr
    assert 'cabinet' not in clean.stderr


def test_a_job_counts_a_tripped_run_as_a_result(tmp_path):
    script = (f'set -euo pipefail; root={ROOT}; jobs=1; . "$root/scripts/jobs.sh"\n'
              'job tripped x bash -c "exit 4"; job fine x true; jobs_wait; echo "ended $?"\n'
              'job broken x bash -c "exit 1"; jobs_wait || echo "failed $?"\n')
    done = subprocess.run(['bash', '-c', script], capture_output=True, text=True, timeout=60)
    assert 'the cabinet disabled the amplifiers in: tripped' in done.stdout and 'ended 0' in done.stdout
    assert 'failed 1' in done.stdout and 'broken (status 1)' in done.stderr
