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

"""A run never overwrites or deletes what it did not create: --overwrite, the bag writer and the output checks.
Every refusal of a command (an existing bag, logs, report or recorder file, a live run's lock, unusable paths,
bad command lines) is a case of tests/test_faults_table.py."""
import pytest

import graph_runs as gr
from conftest import CONFIG, ROOT
from parasync_record import analysis, outputs
from parasync_record.bag_writer import BagWriter

BASE = [str(CONFIG / 'tapmp_sim.yaml')]
OLD = b'the bag of an earlier run\n'


@pytest.fixture
def short(tmp_path):
    return str(gr.short_config(tmp_path, 0.02))


def test_overwrite_replaces_the_old_run_bag_logs_and_report(tmp_path, short):
    runs = tmp_path / 'runs'
    (runs / 'run.report').mkdir(parents=True)
    (runs / 'run.report' / 'stale.md').write_text('from the old run')
    (runs / 'run').mkdir()                                               # the old run's bag folder
    (runs / 'run' / 'run_0.mcap').write_bytes(OLD)
    (runs / 'run' / 'metadata.yaml').write_bytes(OLD)
    done = gr.run(runs / 'run', [*BASE, short], '--overwrite', timeout=180)
    assert done.returncode == 0, done.stdout
    assert analysis.load_run(runs / 'run').t.size == 200
    assert analysis.analyse(runs / 'run')['ended'] == 'complete'      # the recorder's own record
    assert b'rosbag2_bagfile_information' in (runs / 'run' / 'metadata.yaml').read_bytes()
    assert not (runs / 'run.report' / 'stale.md').exists() and (runs / 'run.report' / 'report.md').exists()
    assert not (runs / '.run.lock').exists()


def test_the_bag_writer_never_writes_into_an_existing_folder(tmp_path):
    path = tmp_path / 'run'
    path.mkdir()
    (path / 'run_0.mcap').write_bytes(OLD)
    for given in (path, tmp_path / 'run.mcap'):
        with pytest.raises(FileExistsError):
            BagWriter(given)
    assert [(p.name, p.read_bytes()) for p in path.iterdir()] == [('run_0.mcap', OLD)]


def test_new_file_names_what_is_wrong():
    with pytest.raises(outputs.OutputError, match='is a directory'):
        outputs.new_file(ROOT, '--bag')
    with pytest.raises(outputs.OutputError, match='exists'):
        outputs.new_file(ROOT / 'README.md', '--save')
    assert outputs.new_file(ROOT / 'no' / 'such' / 'dir' / 'x.npz', '--save') == ROOT / 'no/such/dir/x.npz'
