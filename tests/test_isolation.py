"""Two experiments at once on one machine: separate DDS domains, no cross-talk, discovery on localhost."""
import json
import re

from parasync_core import topics
from parasync_record import bag_reader

import graph_runs as gr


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
        events = [json.loads(m.data) for *_, m in bag_reader.read_messages(bags[law], topics=[topics.EVENTS])]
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
