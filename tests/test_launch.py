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

"""The launch files start what the scripts start: the same processes in the same order per deployment, the same
parameter files, the same recorder file. launch_ros is not installable here, so the launch files are read with
``ast`` and their one implementation (``parasync_plant.launching``) is run without it."""
import ast
import re

import pytest

from parasync_core.control.laws import LAWS
from parasync_plant.launching import NODES, Process, deployment_of, recorder_file, run_files
from parasync_record.outputs import OutputError
from parasync_record.recorder_params import check_run
from parasync_record.supervisor import nodes_of

from conftest import CONFIG, ROOT

LAUNCH = ROOT / 'src' / 'parasync_plant' / 'launch'
SCRIPTS = ROOT / 'scripts'


def script(name: str) -> str:
    """A script's text with its continuation lines joined."""
    return (SCRIPTS / name).read_text(encoding='utf-8').replace('\\\n', ' ')


def launch_file(name: str) -> tuple[str, dict]:
    """CONFIGS and ARGUMENTS of a launch file, checked to be what its generate_launch_description passes on."""
    tree = ast.parse((LAUNCH / name).read_text(encoding='utf-8'))
    consts = {t.id: ast.literal_eval(n.value) for n in tree.body if isinstance(n, ast.Assign) for t in n.targets}
    gen = next(n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == 'generate_launch_description')
    call = gen.body[-1].value
    assert (call.func.id, [a.id for a in call.args]) == ('experiment', ['CONFIGS', 'ARGUMENTS'])
    assert any(isinstance(n, ast.ImportFrom) and n.module == 'parasync_plant.launching' for n in tree.body)
    return consts['CONFIGS'], consts['ARGUMENTS']


def script_files(text: str) -> list[str]:
    """The config files of a job script's runs (``"$root/config/…"``), with ``$law``/``$case`` as ``{law}``/``{case}``."""
    return [re.sub(r'\$(\w+)', r'{\1}', f) for f in re.findall(r'"\$root/config/([^"]+)"', text)]


def test_processes_per_deployment_are_the_run_scripts():
    text = script('run_experiment.sh')      # the script hands the deployment to the supervisor, which starts NODES
    assert '--deployment "$deployment"' in text and 'exec "$venv/bin/parasync-run"' in text
    assert NODES == {'composed': (Process('parasync_traj', 'trajectory_node'),
                                  Process('parasync_plant', 'cabinet_node', recorder=True)),
                     'separate': (Process('parasync_record', 'recorder_node', recorder=True),
                                  Process('parasync_traj', 'trajectory_node'),
                                  Process('parasync_control', 'controller_node'),
                                  Process('parasync_plant', 'plant_node'))}


def test_the_recorder_file_is_the_run_scripts(tmp_path):
    fmt = re.search(r"printf '(recorder:[^']*)' \"\$bag\" > \"\$rec_params\"", script('run_experiment.sh'))[1]
    bag = tmp_path / 'run' / 'sc_dc'                                    # the bag folder
    path = recorder_file(bag)
    assert path == tmp_path / 'run' / 'sc_dc.recorder.yaml'              # "$rundir/$name.recorder.yaml"
    assert path.read_text() == fmt.replace('\\n', '\n') % bag
    with pytest.raises(OutputError, match='exists'):                   # a run never overwrites
        recorder_file(bag)
    bag.mkdir()
    with pytest.raises(OutputError, match='sc_dc: exists'):            # nor writes into a folder it did not make
        recorder_file(tmp_path / 'run' / 'sc_dc.mcap')


def test_a_namespace_moves_every_process_of_the_run():
    """The supervisor's (and the launch files') processes under a namespace: every one gets __ns and its /clock
    below it, so two cabinets in one domain each run on their own plant's clock."""
    for deployment in ('composed', 'separate'):
        assert all(n.ns_args == () for n in nodes_of(deployment, 'rec.yaml'))
        nodes = nodes_of(deployment, 'rec.yaml', '/cab1')
        assert {n.ns_args for n in nodes} == {('-r', '__ns:=/cab1', '-r', '/clock:=/cab1/clock')}
        assert [(n.exe, n.extra) for n in nodes] == [(n.exe, n.extra) for n in nodes_of(deployment, 'rec.yaml')]
    with pytest.raises(ValueError, match='namespace'):
        nodes_of('composed', 'rec.yaml', 'cab1')


def test_tapmp_launch_runs_the_main_jobs_files():
    configs, args = launch_file('tapmp.launch.py')
    assert set(args) == {'law'} and args['law'][0] == 'sc_dc'
    job = re.search(r'job "\$law" .*?run_experiment\.sh[^\n]*', script('main_job.sh'))[0]
    assert configs.split() == script_files(job)
    for law in ('apd_dc', 'sc_dc'):
        files = run_files(CONFIG, configs, {'law': law}, '')
        assert (check_run(files).controller.law.name, deployment_of(files)) == (law, 'composed')


def test_par4_launch_runs_the_par4_jobs_files():
    configs, args = launch_file('par4.launch.py')
    assert {k: v[0] for k, v in args.items()} == {'case': 'case1', 'law': 'spd_tde'}
    runs = re.search(r'runs\+=\(.*?\)\n', script('par4_job.sh'), re.S)[0]
    assert configs.split() == script_files(runs)
    for case in ('case1', 'case2', 'case3'):
        files = run_files(CONFIG, configs, {'case': case, 'law': 'spd_tde'}, '')
        cfg = check_run(files)
        assert (cfg.plant.platform.name, deployment_of(files)) == ('par4', 'composed')


@pytest.mark.parametrize('base', ['tapmp_sim.yaml', 'par4_sim.yaml'])
def test_separate_launch_starts_one_process_per_node(base, tmp_path):
    configs, args = launch_file('separate.launch.py')
    assert {k: v[0] for k, v in args.items()} == {'base': 'tapmp_sim.yaml', 'law': 'sc_dc'}
    overlay = tmp_path / 'short.yaml'
    overlay.write_text('/**:\n  ros__parameters:\n    duration: 0.5\n')
    files = run_files(CONFIG, configs, {'base': base, 'law': 'pd'}, str(overlay))
    assert files[-1] == str(overlay) and files[0] == str(CONFIG / base)
    assert deployment_of(files) == 'separate' and check_run(files).controller.law.name == 'pd'
    assert deployment_of(files[:2]) == 'composed'


def test_every_launch_file_is_listed_and_every_law_has_its_file():
    assert sorted(p.name for p in LAUNCH.glob('*.launch.py')) == ['par4.launch.py', 'separate.launch.py',
                                                                  'tapmp.launch.py']
    assert all((CONFIG / 'laws' / f'{law}.yaml').is_file() for law in LAWS)
