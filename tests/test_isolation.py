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
