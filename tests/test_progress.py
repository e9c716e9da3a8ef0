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

"""Long jobs say where they are: "run i of N" at each start, and at each end how many are done, the elapsed time
and the estimated finish (scripts/jobs.sh, used by the main, Par4, matrix and fair jobs)."""
import re
import subprocess

import pytest

from conftest import ROOT


def jobs_sh(body: str, jobs: int) -> str:
    script = f'set -euo pipefail; root={ROOT}; jobs={jobs}; . "$root/scripts/jobs.sh"\n{body}'
    done = subprocess.run(['bash', '-c', script], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    return done.stdout


@pytest.mark.parametrize('jobs', [1, 2])
def test_every_run_is_numbered_and_every_end_counted(jobs):
    out = jobs_sh('progress_start 3; job a /dev/null true; job b /dev/null true; job c /dev/null bash -c "exit 4"\n'
                  'jobs_wait', jobs)
    started = re.findall(r'=== (\w) (?:started )?\(run (\d) of 3\) ===', out)
    assert started == [('a', '1'), ('b', '2'), ('c', '3')]
    done = re.findall(r'\[progress\] (\d) of 3 done, \d+ s elapsed(, estimated finish \d\d:\d\d:\d\d \(in \d+ s\))?',
                      out)
    assert [(n, bool(eta)) for n, eta in done] == [('1', True), ('2', True), ('3', False)]


def test_runs_ending_together_are_each_counted_once():
    # bash may have collected a finished job before ``wait -n`` asks: it is then found by its pid, not lost
    out = jobs_sh('progress_start 12; for i in $(seq 12); do job r$i /dev/null bash -c "exit $((i % 5 == 0 ? 4 : 0))"'
                  '; done; jobs_wait', 3)
    assert re.findall(r'\[progress\] (\d+) of 12 done', out) == [str(i) for i in range(1, 13)]
    stopped = out.splitlines()[-1].split('[job] the cabinet disabled the amplifiers in: ')
    assert stopped[0] == '' and sorted(stopped[1].split()) == ['r10', 'r5']


def test_the_finish_is_estimated_from_the_mean_run_so_far():
    out = jobs_sh('progress_start 4; _progress_t0=$((SECONDS - 120)); progress_done; progress_done', 1)
    first, second = out.splitlines()
    assert re.fullmatch(r'\[progress\] 1 of 4 done, 2 min \d s elapsed, estimated finish \d\d:\d\d:\d\d '
                        r'\(in 6 min \d s\)', first), first          # 120 s × 3 left / 1 done
    assert re.fullmatch(r'\[progress\] 2 of 4 done, 2 min \d s elapsed, estimated finish \d\d:\d\d:\d\d '
                        r'\(in 2 min \d s\)', second), second        # 120 s × 2 left / 2 done


def test_no_total_no_progress_lines():
    out = jobs_sh("job a /dev/null true; jobs_wait", 1)
    assert out == '=== a ===\n'


@pytest.mark.parametrize('script, total', [('main_job.sh', 'progress_start 2'),
                                           ('par4_job.sh', 'progress_start ${#runs[@]}'),
                                           ('matrix_job.sh', 'progress_start ${#cells[@]}'),
                                           ('fair_job.sh', 'progress_start ${#laws[@]}')])
def test_every_job_script_announces_its_run_count(script, total):
    text = (ROOT / 'scripts' / script).read_text(encoding='utf-8')
    assert total in text and '. "$root/scripts/jobs.sh"' in text
