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

"""The real multi-process node graph over DDS (localhost only) against the in-process core."""
import importlib
import json
import signal

import numpy as np
import pytest
from mcap.reader import make_reader

from parasync_core import bagpaths, metrics, platforms, topics, wire
from parasync_core.sim import runner
from parasync_core.sim.reference import reading_before
from parasync_record import analysis, bag_reader

import graph_runs as gr

FIELDS = ('t', 'q_meas', 'q_ref', 'qd_ref', 'qdd_ref', 'x_ref', 'xd_ref', 'xdd_ref', 'command', 'x_true', 'q_true')


SEPARATE = {'graph.deployment': 'separate'}   # one process per node (default: plant + controller composed)


@pytest.fixture(scope='module', params=[('apd_dc', 'composed', 'waitset'), ('sc_dc', 'composed', 'waitset'),
                                        ('sc_dc', 'separate', 'waitset'), ('sc_dc', 'composed', 'executor')],
                ids=lambda p: '-'.join(p))
def graph_run(request, tmp_path_factory):
    law, deployment, wait = request.param
    tmp = tmp_path_factory.mktemp(f'{law}-{deployment}-{wait}')
    cfgs = gr.configs(law, gr.short_config(tmp, 0.15, **{'graph.deployment': deployment, 'graph.wait': wait}))
    bag = tmp / law                                    # the run's bag folder
    done = gr.run(bag, cfgs)
    assert done.returncode == 0, done.stdout
    return bag, cfgs, done.stdout


def test_graph_time_series_equal_the_in_process_runner_bit_for_bit(graph_run):
    bag, cfgs, _ = graph_run
    g, r = analysis.load_run(bag), runner.run_files(cfgs)
    assert len(g.t) == len(r.t) == 1500
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(g, f), getattr(r, f), err_msg=f)
    np.testing.assert_array_equal(g.applied, r.applied)   # the graph's final tick N carries applied[N − 1]


def test_recorded_counts_equal_the_published_counts(graph_run):
    bag, _, _ = graph_run
    counts = bag_reader.topic_counts(bag)
    published: dict[str, int] = {}
    for _, _, _, msg in bag_reader.read_messages(bag, topics=[topics.EVENTS]):
        ev = json.loads(msg)
        if ev['event'] == 'published':
            for topic, n in ev['counts'].items():
                published[topic] = published.get(topic, 0) + n
    assert {t: counts[t] for t in published} == published
    assert counts[topics.JOINT_STATES] == counts[topics.TRUTH] == 1501 and counts[topics.JOINT_COMMANDS] == 1500
    assert counts[topics.CLOCK] == 1500 // 100 + 1          # every graph.clock_every = 100 ticks, plus tick N
    assert not bag_reader.inspect(bag).truncated


def test_joint_states_velocity_is_the_backward_difference_and_starts_on_the_motion(graph_run):
    """/joint_states' velocity: (q_k − q_(k−1)) / Ts, and on tick 0 of a flying start the difference to the reading
    the reference's motion implies one period before (sim/reference.py: reading_before), as the controller's."""
    bag, cfgs, _ = graph_run
    r = runner.run_files(cfgs)
    ts = r.meta['servo_period']
    states = [msg for _, _, _, msg in bag_reader.read_messages(bag, topics=[topics.JOINT_STATES])]
    q = np.array([m.position for m in states])
    v = np.array([m.velocity for m in states])
    before = np.array([reading_before(*z, ts) for z in zip(q[0], r.qd_ref[0], r.qdd_ref[0])])
    np.testing.assert_array_equal(v[0], (q[0] - before) / ts)
    np.testing.assert_allclose(v[0], r.qd_ref[0] - 0.5 * ts * r.qdd_ref[0], rtol=0, atol=5e-4)   # 1 LSB / Ts
    np.testing.assert_array_equal(v[1:], (q[1:] - q[:-1]) / ts)


def test_bag_opens_in_rosbags_and_every_message_decodes_alike_there_with_rclpy_and_the_wire(graph_run):
    """rosbags (an independent reader and CDR decoder) opens the recorded bag and decodes every message with the
    bag's own schemas; rclpy decodes each the same, and so does parasync_core.wire. Log time = the recorder's
    start on the epoch + the sim stamp of the header; offered QoS as the publishers' endpoints report them."""
    from rclpy.serialization import deserialize_message
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore, get_types_from_msg

    def get_message(name):  # 'sensor_msgs/msg/JointState' → the generated Python class
        pkg, _, cls = name.split('/')
        return getattr(importlib.import_module(f'{pkg}.msg'), cls)
    bag, _, _ = graph_run
    info = bag_reader.inspect(bag)
    origin = info.time_origin_ns
    store = get_typestore(Stores.EMPTY)
    with open(bagpaths.storage(bag), 'rb') as f:
        assert make_reader(f).get_header().profile == 'ros2'
    assert bagpaths.storage(bag) == bagpaths.storage(f'{bag}.mcap') == bag / f'{bag.name}_0.mcap'
    n = 0
    with Reader(bag) as r:
        for c in r.connections:
            store.register(get_types_from_msg(c.msgdef.data, c.msgtype))
            assert c.ext.serialization_format == 'cdr' and c.ext.offered_qos_profiles, c.topic
        for c, log_ns, raw in r.messages():
            theirs = store.deserialize_cdr(raw, c.msgtype)
            ros = deserialize_message(raw, get_message(c.msgtype))
            ours = wire.decode(c.msgtype, raw)
            if c.msgtype in wire.STAMPED_TYPES:
                stamp = theirs.clock if c.topic == topics.CLOCK else theirs.header.stamp
                assert stamp.sec * 10**9 + stamp.nanosec == wire.stamp_ns(raw) == log_ns - origin
            if c.topic == topics.JOINT_STATES:
                assert list(theirs.position) == list(ros.position) == ours.position.tolist()
                assert list(theirs.effort) == list(ros.effort) == ours.effort.tolist()
            elif c.msgtype == 'trajectory_msgs/msg/JointTrajectory':
                assert [list(p.positions) for p in theirs.points] == [list(p.positions) for p in ros.points] \
                    == ours.positions.tolist()
            elif c.topic == topics.EVENTS:
                assert theirs.data == ros.data == ours
            elif c.topic == topics.DIAGNOSTICS:
                assert [(s.level, s.name, s.message) for s in theirs.status] == \
                    [(s.level[0], s.name, s.message) for s in ros.status] == \
                    [(s.level, s.name, s.message) for s in ours.status]
            n += 1
    assert n == info.message_count
    for t in info.rosbag2['topics_with_message_count']:
        md = t['topic_metadata']
        assert md['offered_qos_profiles'], md['name']
        assert {p['history'] for p in md['offered_qos_profiles']} == {'unknown'}    # what endpoints report


def test_analysis_of_the_bag_equals_core_metrics_of_the_same_arrays(graph_run):
    bag, cfgs, out = graph_run
    r = runner.run_files(cfgs)
    task = platforms.get(r.meta['platform']).task_errors(r.x_ref, r.q_meas, r.meta['rig'])
    expected = metrics.summary(metrics.error_series(r.t, r.q_ref, r.q_meas, task))
    true = metrics.summary(metrics.error_series(r.t, r.q_ref, r.q_true, r.x_ref - r.x_true))
    got = analysis.analyse(bag)
    for group, stats in expected.items():
        for stat, values in stats.items():
            np.testing.assert_allclose(got[group][stat], values, rtol=1e-12, atol=0)
            np.testing.assert_allclose(got['true'][group][stat], true[group][stat], rtol=1e-12, atol=0)
    assert got['true']['ticks'] == 1500
    assert 'Table 1' in out and 'report.md' in out


def test_ctrl_c_leaves_a_readable_closed_bag(tmp_path):
    bag = tmp_path / 'interrupted.mcap'
    # 8 s simulated: at ≈ 7,000 ticks/s a shorter run could end before the Ctrl-C lands
    p = gr.start(bag, gr.configs('sc_dc', gr.short_config(tmp_path, 8.0, **{'graph.progress_every': 0.2})),
                 '--no-analysis')
    gr.wait_for_progress(tmp_path / 'interrupted.logs' / 'plant.log')
    gr.ctrl_c(p)
    out, _ = p.communicate(timeout=60)
    assert p.returncode == 130, out
    info = bag_reader.inspect(bag)
    assert not info.truncated
    assert 0 < info.counts[topics.JOINT_STATES] < 80001
    ts = analysis.load_run(bag)
    assert 0 < len(ts.t) < 80000


def test_a_dead_controller_stops_the_run_and_is_named(tmp_path):
    bag = tmp_path / 'dead.mcap'
    p = gr.start(bag, gr.configs('sc_dc', gr.short_config(tmp_path, 2.0, **SEPARATE, **{'graph.progress_every': 0.2})),
                 '--no-analysis')
    gr.wait_for_progress(tmp_path / 'dead.logs' / 'plant.log')
    gr.kill_node(tmp_path / 'dead.logs', 'controller_node')
    out, _ = p.communicate(timeout=60)
    assert p.returncode != 0
    assert 'controller_node died' in out
    assert bag_reader.topic_counts(bag)[topics.JOINT_STATES] > 0   # the partial bag is kept and readable


@pytest.mark.parametrize('deployment, process', [('separate', 'recorder_node'), ('composed', 'cabinet_node')])
def test_sigkill_of_the_recorder_leaves_a_partial_bag_the_analysis_marks_truncated(tmp_path, deployment, process):
    bag = tmp_path / 'killed.mcap'
    over = gr.short_config(tmp_path, 8.0, **{'graph.progress_every': 0.2, 'graph.deployment': deployment})
    p = gr.start(bag, gr.configs('sc_dc', over), '--no-analysis')   # 8 s simulated: the kill lands mid-run
    gr.wait_for_progress(tmp_path / 'killed.logs' / 'plant.log', min_lines=4)
    gr.kill_node(tmp_path / 'killed.logs', process)
    out, _ = p.communicate(timeout=60)
    assert p.returncode != 0 and f'{process} died' in out
    info = bag_reader.inspect(bag)
    assert info.truncated
    ts = analysis.load_run(bag)
    assert ts.meta['truncated'] and 0 < len(ts.t) < 80000
    assert ts.meta['truncated_at'] == ts.t[-1]
    assert any(f'usable data end at t = {ts.t[-1]:.4f} s' in w for w in ts.meta['warnings'])
    summary = analysis.analyse(bag)
    assert summary['truncated'] and all(np.isfinite(summary['tracking']['mae']))
