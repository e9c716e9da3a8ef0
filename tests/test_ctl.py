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

"""parasync-ctl operates a running cabinet found by its bag or its domain: status, get/set a parameter, a fault,
e-stop and re-enable, each answered the way the nodes answer (a refusal exits 1 with the node's reason)."""
import json
import re
import subprocess

from parasync_core import topics
from parasync_record import analysis, bag_reader
from parasync_ros.ctl import domain_of_bag

import graph_runs as gr
from conftest import CONFIG, venv_bin


def ctl(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([venv_bin('parasync-ctl'), '--timeout', '20', *args], capture_output=True, text=True,
                          timeout=120)


def test_refusals_before_any_cabinet_is_asked(tmp_path):
    missing = ctl('--bag', str(tmp_path / 'none.mcap'), 'status')
    assert missing.returncode == 2 and 'no run is writing it' in missing.stderr
    bad = ctl('--domain', '1', 'set', 'controller', 'gains.pd.kp')
    assert bad.returncode == 2 and 'expected KEY=VALUE' in bad.stderr


def test_operating_a_running_par4_cabinet(tmp_path):
    bag = tmp_path / 'op.mcap'
    fault = tmp_path / 'fault.yaml'
    fault.write_text('plant:\n  ros__parameters:\n    faults:\n      names: [slip]\n'
                     '      slip: {kind: efficiency, motors: [1], value: 0.9}\n')
    # the STM32 cabinet's own 200 Hz in wall-clock time: 120 s, long enough on any machine for the calls below
    # (each a fresh DDS participant); ended by Ctrl-C once they are done
    long = gr.short_config(tmp_path, 120.0, **{'graph.progress_every': 0.2})
    cfgs = [str(CONFIG / 'par4_sim.yaml'), str(CONFIG / 'laws' / 'pd.yaml'), str(CONFIG / 'par4_realtime.yaml'),
            str(fault), str(long)]
    p = gr.start(bag, cfgs, '--no-analysis')
    try:
        gr.wait_for_progress(tmp_path / 'op.logs' / 'plant.log', min_lines=2)
        domain = domain_of_bag(str(bag))
        status = ctl('--bag', str(bag), 'status')
        assert status.returncode == 0, status.stderr
        assert 'parasync/plant: servo loop [' in status.stdout and 'parasync/plant: amplifiers [' in status.stdout
        kp = ctl('--domain', str(domain), 'get', 'controller', 'gains.pd.kp')
        assert (kp.returncode, kp.stdout.strip()) == (0, '[55.0, 55.0, 53.5, 40.0]'), kp.stderr
        assert ctl('--bag', str(bag), 'set', 'controller', 'gains.pd.kp=[60.0, 55.0, 53.5, 40.0]').returncode == 0
        assert ctl('--bag', str(bag), 'get', 'controller', 'gains.pd.kp').stdout.strip() == '[60.0, 55.0, 53.5, 40.0]'
        ro = ctl('--bag', str(bag), 'set', 'plant', 'servo_period=0.002')
        assert ro.returncode == 1 and 'servo_period refused' in ro.stderr
        assert ctl('--bag', str(bag), 'fault', 'slip').returncode == 0
        assert ctl('--bag', str(bag), 'estop').returncode == 0
        off = ctl('--bag', str(bag), 'status')
        assert re.search(r'parasync/plant: amplifiers \[ERROR\] disabled', off.stdout), off.stdout
        assert ctl('--bag', str(bag), 'enable').returncode == 0
    finally:
        gr.ctrl_c(p)
        out, _ = p.communicate(timeout=120)
    assert p.returncode == 130, out
    events = [json.loads(m) for *_, m in bag_reader.read_messages(bag, topics=[topics.EVENTS])]
    names = [e['event'] for e in events if e['event'] not in analysis.PROTOCOL_EVENTS]
    assert names.index('fault_injected') < names.index('estop') < names.index('amplifiers_enabled'), names
    changed = [e for e in events if e['event'] == 'parameters_changed']
    assert changed and 'gains.pd.kp' in json.dumps(changed[0]), changed


def test_ctl_reaches_one_of_two_cabinets_in_one_domain_by_its_namespace(tmp_path):
    """Two Par4 cabinets under /left and /right in ONE domain: --namespace sets the gain of the one it names, the
    other keeps its own, a namespace without a cabinet has no service, and each bag records only its own change."""
    long = gr.short_config(tmp_path, 120.0, **{'graph.progress_every': 0.2})
    cfgs = [str(CONFIG / 'par4_sim.yaml'), str(CONFIG / 'laws' / 'pd.yaml'), str(CONFIG / 'par4_realtime.yaml'),
            str(long)]
    domain = gr.shared_domain()['PARASYNC_DOMAIN_ID']
    runs = {ns: gr.start(tmp_path / ns, cfgs, '--no-analysis', '--namespace', f'/{ns}', env=gr.shared_domain())
            for ns in ('left', 'right')}
    try:
        for ns in runs:
            gr.wait_for_progress(tmp_path / f'{ns}.logs' / 'plant.log', min_lines=2)
        on = ('--domain', domain)
        kp = 'gains.pd.kp=[60.0, 55.0, 53.5, 40.0]'
        assert ctl(*on, '--namespace', '/left', 'set', 'controller', kp).returncode == 0
        got = {ns: ctl(*on, '--namespace', f'/{ns}', 'get', 'controller', 'gains.pd.kp') for ns in runs}
        assert {ns: g.stdout.strip() for ns, g in got.items()} == \
            {'left': '[60.0, 55.0, 53.5, 40.0]', 'right': '[55.0, 55.0, 53.5, 40.0]'}, got
        status = ctl(*on, '--namespace', '/right', 'status')
        assert status.returncode == 0 and 'parasync/plant: amplifiers [' in status.stdout, status.stderr
        none = subprocess.run([venv_bin('parasync-ctl'), '--timeout', '3', *on, '--namespace', '/nowhere', 'estop'],
                              capture_output=True, text=True, timeout=120)
        assert none.returncode == 1 and '/nowhere/plant/estop: no such service' in none.stderr, none.stderr
        bad = ctl(*on, '--namespace', 'left', 'estop')
        assert bad.returncode == 2 and 'namespace' in bad.stderr
    finally:
        for p in runs.values():
            gr.ctrl_c(p)
        outs = {ns: p.communicate(timeout=120)[0] for ns, p in runs.items()}
    for ns, p in runs.items():
        assert p.returncode == 130, outs[ns]
        events = [json.loads(m) for *_, m in bag_reader.read_messages(tmp_path / ns, topics=[topics.EVENTS])]
        changed = [e for e in events if e['event'] == 'parameters_changed']
        assert bool(changed) == (ns == 'left'), (ns, changed)
