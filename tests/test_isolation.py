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

"""Two experiments at once on one machine: separate DDS domains, no cross-talk, discovery on localhost."""
import json
import os
import re
import subprocess
import sys
from pathlib import Path

from parasync_core import topics
from parasync_record import bag_reader

import graph_runs as gr
from conftest import ROOT


def test_two_simultaneous_runs_do_not_see_each_other(tmp_path):
    short = gr.short_config(tmp_path, 0.1)
    bags = {law: tmp_path / f'{law}.mcap' for law in ('apd_dc', 'sc_dc')}
    procs = {law: gr.start(bag, gr.configs(law, short), '--no-analysis') for law, bag in bags.items()}
    outs = {law: p.communicate(timeout=180)[0] for law, p in procs.items()}
    domains = set()
    for law, p in procs.items():
        assert p.returncode == 0, outs[law]
        domains.add(int(re.search(r'\[run\] domain (\d+)', outs[law]).group(1)))
        counts = bag_reader.topic_counts(bags[law])
        assert counts[topics.JOINT_STATES] == 1001 and counts[topics.JOINT_COMMANDS] == 1000
        events = [json.loads(m) for *_, m in bag_reader.read_messages(bags[law], topics=[topics.EVENTS])]
        laws = {e['law'] for e in events if e['event'] == 'controller_info'}
        assert laws == {law}                       # only its own controller was ever seen
    assert len(domains) == 2


def test_two_namespaced_cabinets_in_one_domain_each_record_their_own_run(tmp_path):
    """``--namespace`` moves a whole cabinet (topics, services, /clock): two lock-step cabinets in ONE domain both
    complete, each bag holds its own cabinet's topics under its namespace and equals its in-process run bit for
    bit, and the rosbags library opens each folder and decodes every message."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    import numpy as np
    from parasync_core.sim import runner
    from parasync_record import analysis
    short = gr.short_config(tmp_path, 0.03)                   # 300 ticks
    cabinets = {'/cab1': 'sc_dc', '/cab2/left': 'apd_dc'}
    bags = {ns: tmp_path / ns.strip('/').replace('/', '_') for ns in cabinets}
    procs = {ns: gr.start(bags[ns], gr.configs(law, short), '--no-analysis', '--namespace', ns, env=gr.shared_domain())
             for ns, law in cabinets.items()}
    outs = {ns: p.communicate(timeout=180)[0] for ns, p in procs.items()}
    store = get_typestore(Stores.ROS2_JAZZY)
    for ns, law in cabinets.items():
        assert procs[ns].returncode == 0, outs[ns]
        assert f'[run] domain {os.environ["ROS_DOMAIN_ID"]},' in outs[ns]
        info = bag_reader.inspect(bags[ns])
        assert info.namespace == ns and set(info.recorded.values()) == {topics.resolve(t, ns) for t in topics.TYPES}
        events = [json.loads(m) for *_, m in bag_reader.read_messages(bags[ns], topics=[topics.EVENTS])]
        assert {e['law'] for e in events if e['event'] == 'controller_info'} == {law}    # its own controller only
        g, r = analysis.load_run(bags[ns]), runner.run_files(gr.configs(law, short))
        assert len(g.t) == len(r.t) == 300
        for f in ('t', 'q_meas', 'q_ref', 'x_ref', 'command', 'applied', 'x_true', 'q_true'):
            np.testing.assert_array_equal(getattr(g, f), getattr(r, f), err_msg=f'{ns} {f}')
        with Reader(bags[ns]) as rb:
            assert {c.topic for c in rb.connections} == set(info.recorded.values())
            n = sum(1 for c, _, raw in rb.messages() if store.deserialize_cdr(raw, c.msgtype) is not None)
            assert n == rb.message_count == info.message_count


def test_every_script_confines_discovery_to_localhost():
    from conftest import ROOT
    env_script = (ROOT / 'scripts' / 'ros_env.sh').read_text()
    assert 'export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST' in env_script
    for script in ('run_experiment.sh', 'test.sh'):
        assert 'ros_env.sh' in (ROOT / 'scripts' / script).read_text()
    assert 'ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST' in (ROOT / '.ci' / 'run').read_text()


# --- one machine-wide domain claim for scripts and tests ------------------------------------------------------------

CLAIM = 'import sys, time; sys.path.insert(0, sys.argv[1]); import domains; print(domains.claim(), flush=True); ' \
        'time.sleep(float(sys.argv[2]))'


def bash_claim(root, env_extra: str = '') -> subprocess.CompletedProcess:
    return subprocess.run(['bash', '-c', f'{env_extra} . {ROOT}/scripts/ros_env.sh; parasync_claim_domain && '
                           'echo "$ROS_DOMAIN_ID" && cat "$PARASYNC_DOMAIN_LOCK/pid"'],
                          env={**os.environ, 'PARASYNC_DOMAIN_ROOT': str(root)}, capture_output=True, text=True,
                          timeout=60)


def test_concurrent_claims_never_share_a_domain(tmp_path, monkeypatch):
    monkeypatch.setenv('PARASYNC_DOMAIN_ROOT', str(tmp_path))
    procs = [subprocess.Popen([sys.executable, '-c', CLAIM, str(Path(__file__).parent), '3'], stdout=subprocess.PIPE,
                              text=True) for _ in range(16)]
    ids = [int(p.stdout.readline()) for p in procs]
    for p in procs:
        p.wait(timeout=60)
    assert len(set(ids)) == 16 and all(1 <= i <= 100 for i in ids)
    assert not list(tmp_path.iterdir()), 'every claim released when its process ended'


def test_scripts_and_tests_share_the_claims_and_take_over_stale_ones(tmp_path, monkeypatch):
    import domains
    monkeypatch.setattr(domains, 'ROOT', tmp_path)
    held = set()
    while len(held) < 90:                       # live claims of this process on 90 of the 100 ids
        held.add(domains.claim())
    done = bash_claim(tmp_path, 'unset PARASYNC_DOMAIN_ID;')
    assert done.returncode == 0, done.stderr
    got, pid = map(int, done.stdout.split())
    assert got not in held and pid != os.getpid()
    dead = subprocess.Popen(['true'])
    dead.wait()
    for i in domains.POOL:                      # every id claimed, by a process that is gone: all stale
        domains.lock(i).mkdir(exist_ok=True)
        (domains.lock(i) / 'pid').write_text(f'{dead.pid}\n')
    again = bash_claim(tmp_path, 'unset PARASYNC_DOMAIN_ID;')
    assert again.returncode == 0, again.stderr
    got, pid = map(int, again.stdout.split())
    assert (domains.lock(got) / 'pid').read_text().strip() == str(pid)
    assert not list(tmp_path.glob('*.stale.*'))
    domains._held.clear()
    for i in domains.POOL:                      # and the tests' own claim takes over the same way
        if i != got:
            domains.lock(i).mkdir(exist_ok=True)
            (domains.lock(i) / 'pid').write_text(f'{dead.pid}\n')
    mine = domains.claim()
    assert mine != got and (domains.lock(mine) / 'pid').read_text().strip() == str(os.getpid())
    domains._held.clear()
