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

"""The recorder node over real DDS: subprocesses on a private localhost-only domain.

A fake graph node (tests/fake_publisher.py) publishes JointState + Clock with stamps k · 1e-4 s and
then the stop-protocol event; the recorder must stop by itself, close cleanly on SIGINT / SIGTERM, and leave
the complete chunks readable after SIGKILL.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import pytest
import yaml

pytest.importorskip('rclpy')

from parasync_core import bagpaths  # noqa: E402
from parasync_core import topics as tp  # noqa: E402
from parasync_record import bag_reader as br  # noqa: E402
from parasync_record.qos import offered_profile  # noqa: E402

import domains  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
FAKE = Path(__file__).with_name('fake_publisher.py')   # the test stand-in of a graph node
TICK = 100_000  # ns, 1e-4 s
N = 500
#: Wall seconds any wait here may last — the recorder's no-message timeout, the publisher's wait for the recorder,
#: the test's for either process: start-up alone takes 1–3 s idle and several times that on a loaded machine,
#: and a passing test never waits this long.
PATIENCE = 120.0


def ros_env() -> dict[str, str]:
    """Localhost-only discovery on a domain of its own per call (tests/domains.py); the work tree's packages first."""
    env = dict(os.environ)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['ROS_DOMAIN_ID'] = str(domains.claim())
    src = [str(ROOT / 'src' / p) for p in ('parasync_record', 'parasync_ros', 'parasync_core')]
    env['PYTHONPATH'] = os.pathsep.join(src + [env.get('PYTHONPATH', '')]).rstrip(os.pathsep)
    env['PYTHONUNBUFFERED'] = '1'
    return env


def start_recorder(env, output: Path, *params: str, timeout: float = PATIENCE) -> subprocess.Popen:
    args = [sys.executable, '-m', 'parasync_record.recorder_node', '--ros-args', '-p', f'output:={output}',
            '-p', 'expect_nodes:=[fake]', '-p', f'timeout:={timeout}']
    for p in params:
        args += ['-p', p]
    return subprocess.Popen(args, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def start_publisher(env, count: int, rate: float = 0.0) -> subprocess.Popen:
    args = [sys.executable, str(FAKE), '--count', str(count), '--rate', str(rate),
            '--node', 'fake', '--wait', str(PATIENCE)]
    return subprocess.Popen(args, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def stop(proc: subprocess.Popen) -> str:
    """Make sure a process is gone (SIGINT, then SIGKILL); returns its output (idempotent)."""
    if not hasattr(proc, 'output'):
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(5)
            except subprocess.TimeoutExpired:
                proc.kill()
        proc.output = proc.communicate()[0] or ''
    return proc.output


def wait_for_messages(path: Path, n: int, timeout: float = PATIENCE) -> br.BagInfo:
    """Poll the growing bag (read as a truncated file) until it holds ≥ n /clock messages."""
    end = time.monotonic() + timeout
    info = None
    while time.monotonic() < end:
        if (file := bagpaths.storage(path)).is_file() and file.stat().st_size > 0:
            info = br.inspect(path)
            if info.counts.get(tp.CLOCK, 0) >= n:
                return info
        time.sleep(0.1)
    raise AssertionError(f'bag never reached {n} /clock messages: {info}')


def assert_consecutive(path: Path, topic: str, n: int, origin: int, truncated: bool = False) -> None:
    """Messages 0 … n−1 of ``topic``, in order, stamp = k · TICK, log time = ``origin`` + stamp; decodable by
    rclpy too."""
    from rclpy.serialization import deserialize_message
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState

    with warnings.catch_warnings():
        warnings.simplefilter('ignore' if truncated else 'error', br.BagTruncatedWarning)
        decoded = list(br.read_messages(path, topics=[topic]))
        raw = list(br.read_messages(path, topics=[topic], decode=False))
    assert len(decoded) == len(raw) == n
    cls = Clock if topic == tp.CLOCK else JointState
    for k, (m, r) in enumerate(zip(decoded, raw)):
        assert m.log_time_ns == origin + k * TICK
        rmsg = deserialize_message(r.data, cls)
        if topic == tp.CLOCK:
            stamp, rstamp = m.data, rmsg.clock
        else:
            stamp, rstamp = m.data.stamp_ns, rmsg.header.stamp
            assert m.data.position.tolist() == list(rmsg.position) == [float(k + i) for i in range(6)]
            assert m.data.names == tp.joint_names(6)
        assert stamp == rstamp.sec * 10**9 + rstamp.nanosec == k * TICK


def origin_of(path: Path, since: int) -> int:
    """The wall time of sim time 0 in a (possibly truncated) bag: log time − stamp of its first /clock, checked to
    be a real epoch time between ``since`` and now."""
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', br.BagTruncatedWarning)
        first = next(br.read_messages(path, topics=[tp.CLOCK]))
    origin = first.log_time_ns - first.data
    assert since <= origin <= time.time_ns()
    return origin


def test_recorder_stops_by_itself_with_every_message(tmp_path):
    """Reliable stream readers (the default): an unpaced burst arrives whole, whatever the load."""
    env = ros_env()
    out = tmp_path / 'nested' / 'run.mcap'
    since = time.time_ns()
    rec = start_recorder(env, out)
    pub = start_publisher(env, N)
    try:
        assert pub.wait(PATIENCE) == 0, stop(pub) + stop(rec)
        assert rec.wait(PATIENCE) == 0, stop(rec)  # exits 0 by itself once the published counts are in
    finally:
        rec_out, pub_out = stop(rec), stop(pub)
    info = br.inspect(out)
    assert not info.truncated, rec_out
    assert info.counts[tp.CLOCK] == N and info.counts[tp.JOINT_STATES] == N, rec_out
    origin = info.time_origin_ns               # the recorder's start, on the epoch; the sim stamps in the headers
    assert origin_of(out, since) == origin and (info.start_ns, info.end_ns) == (origin, origin + (N - 1) * TICK)
    assert_consecutive(out, tp.CLOCK, N, origin)
    assert_consecutive(out, tp.JOINT_STATES, N, origin)
    events = [(m.log_time_ns - origin, json.loads(m.data)) for m in br.read_messages(out, topics=[tp.EVENTS])]
    assert info.counts[tp.EVENTS] == len(events)
    names = [e['event'] for _, e in events]
    # the recorder's own start-up events, then fake's published; recorder_matched repeats as writers match, and
    # once more where fake's writers leave before the recorder has taken their last samples (acknowledged is
    # not taken: the reader's history holds them)
    end = names.index('published')
    assert names[0] == 'recorder_ready' and set(names[1:end] + names[end + 1:]) == {'recorder_matched'}, names
    stamp, published = events[end]
    assert published == {'event': 'published', 'node': 'fake', 'counts': {tp.JOINT_STATES: N, tp.CLOCK: N}}
    # stamped with the latest /clock taken before it (the last ticks may be taken just after it)
    assert 0 < stamp <= (N - 1) * TICK and stamp % TICK == 0
    assert events[end - 1][1]['publishers'][tp.CLOCK] == 1 and events[0][0] == 0
    meta = info.metadata['parasync']
    assert json.loads(meta['completed']) is True and meta['stop_reason'] == 'complete'
    assert json.loads(meta['counts'])[tp.CLOCK] == N
    rb = info.rosbag2
    assert rb['message_count'] == 2 * N + len(events)
    assert {tp.table_name(t['topic_metadata']['name']): t['message_count'] for t in rb['topics_with_message_count']} \
        == info.counts
    # metadata.yaml beside the .mcap: the same BagMetadata
    meta_yaml = (bagpaths.folder(out) / 'metadata.yaml').read_text()
    assert yaml.safe_load(meta_yaml) == {'rosbag2_bagfile_information': rb}
    # offered QoS as the publishers' endpoints report it (discovery carries no history or depth; the project's
    # table would say keep_last 1000), every topic with a publisher, the recorder's own events writer included
    offered = {tp.table_name(t['topic_metadata']['name']): t['topic_metadata']['offered_qos_profiles']
               for t in rb['topics_with_message_count']}
    assert offered[tp.JOINT_STATES] == offered[tp.CLOCK] == [offered_profile('unknown', 0, 'reliable', 'volatile')]
    assert offered[tp.EVENTS] == [offered_profile('unknown', 0, 'reliable', 'transient_local')]
    assert offered[tp.JOINT_COMMANDS] == offered[tp.DIAGNOSTICS] == []             # nobody published those
    assert json.loads(pub_out.strip().splitlines()[-1])['count'] == N
    assert json.loads(pub_out.strip().splitlines()[-1])['readers'] == {tp.JOINT_STATES: ['reliable'],
                                                                      tp.CLOCK: ['reliable']}


def test_best_effort_stream_readers_record_what_arrives_and_say_whether_it_is_all(tmp_path):
    """Best-effort readers are resent nothing: a recorder the machine does not let keep up loses samples in
    transport (an unpaced burst beside two busy processes lost samples in 7 of 40 runs with the graph's wait loop
    and 6 of 40 with the old one, interleaved: Fast DDS's shared-memory port queue of 512 messages overflows while
    the recorder's receive thread waits for a CPU, so one tick and then a block 256 ticks later go missing from both
    streams), never reaches the announced counts and stops on its no-message timeout instead. Either way it records in order, never twice, closes a clean bag and says which it was — exit 0 and
    completed, or exit 3 and not. Paced, as the lock-step graph paces its streams, a loss is rare."""
    env = ros_env()
    out = tmp_path / 'be.mcap'
    rec = start_recorder(env, out, 'stream_reliability:=best_effort', timeout=30.0)
    pub = start_publisher(env, N, rate=2000)
    try:
        assert pub.wait(PATIENCE) == 0, stop(pub) + stop(rec)
        code = rec.wait(PATIENCE)
    finally:
        rec_out, pub_out = stop(rec), stop(pub)
    assert json.loads(pub_out.strip().splitlines()[-1])['readers'] == {tp.JOINT_STATES: ['best_effort'],
                                                                      tp.CLOCK: ['best_effort']}
    info = br.inspect(out)
    meta = info.metadata['parasync']
    assert not info.truncated and json.loads(meta['counts']) == info.counts, rec_out
    complete = info.counts[tp.CLOCK] == info.counts[tp.JOINT_STATES] == N
    assert (code, json.loads(meta['completed']), meta['stop_reason']) == \
        ((0, True, 'complete') if complete else (3, False, 'timeout')), rec_out
    for topic in (tp.CLOCK, tp.JOINT_STATES):
        stamps = [m.log_time_ns - info.time_origin_ns for m in br.read_messages(out, topics=[topic], decode=False)]
        assert stamps == sorted(set(stamps)) and all(t % TICK == 0 for t in stamps)
        assert 0 <= stamps[0] and stamps[-1] < N * TICK


def test_a_reader_history_is_as_deep_as_its_qos_asks():
    """config/fastdds.xml lifts Fast DDS's max_samples = 5000 on every history: a reader as deep as the recorder's
    (queue_depth) that takes nothing keeps the newest queue_depth of queue_depth + 2000 samples, keep-last. At
    Fast DDS's defaults it held the first 5000 and refused the rest (a best-effort reader loses them, late in a
    burst); reliable here on both sides, so nothing is lost in transport and no timing matters."""
    import rclpy
    from rclpy.duration import Duration
    from rosgraph_msgs.msg import Clock

    from parasync_core import wire
    from parasync_record.recorder_params import DEFAULT_QUEUE_DEPTH
    from parasync_ros.qos import to_rclpy

    depth, n, topic = DEFAULT_QUEUE_DEPTH, DEFAULT_QUEUE_DEPTH + 2000, '/history_depth'
    assert os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'] == str(ROOT / 'config' / 'fastdds.xml')
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    try:
        writer, reader = (rclpy.create_node(name, context=ctx) for name in ('history_writer', 'history_reader'))
        pub = writer.create_publisher(Clock, topic, to_rclpy(tp.Qos(n)))
        sub = reader.create_subscription(Clock, topic, lambda m: None, to_rclpy(tp.Qos(depth)), raw=True)
        deadline = time.monotonic() + PATIENCE
        while (pub.get_subscription_count() < 1 or sub.get_publisher_count() < 1) and time.monotonic() < deadline:
            time.sleep(0.02)
        for k in range(n):
            pub.publish(wire.encode_clock(k))
        assert pub.wait_for_all_acked(Duration(seconds=PATIENCE))
        got = []
        with sub.handle:
            while (m := sub.handle.take_message(Clock, True)) is not None:
                got.append(wire.stamp_ns(m[0]))
        assert got == list(range(n - depth, n))
    finally:
        rclpy.try_shutdown(context=ctx)


def test_an_unknown_stream_reliability_stops_the_recorder_naming_the_parameter(tmp_path):
    rec = start_recorder(ros_env(), tmp_path / 'x.mcap', 'stream_reliability:=sometimes')
    out = rec.communicate(timeout=PATIENCE)[0]
    assert rec.returncode != 0 and 'stream_reliability' in out and 'sometimes' in out, out


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
def test_signal_mid_run_closes_a_clean_bag(tmp_path, sig):
    env = ros_env()
    out = tmp_path / 'sig.mcap'
    since = time.time_ns()
    total = 40_000  # 20 s at 2000 ticks/s: still running when signalled
    rec = start_recorder(env, out, 'chunk_size:=16384')
    pub = start_publisher(env, total, rate=2000)
    try:
        wait_for_messages(out, 1000)
        rec.send_signal(sig)
        assert rec.wait(PATIENCE) == 0
    finally:
        rec_out, _ = stop(rec), stop(pub)
    info = br.inspect(out)
    assert not info.truncated, rec_out
    n = info.counts[tp.CLOCK]
    assert 1000 <= n < total
    assert abs(info.counts[tp.JOINT_STATES] - n) <= 5
    assert_consecutive(out, tp.CLOCK, n, origin_of(out, since))
    meta = info.metadata['parasync']
    assert json.loads(meta['completed']) is False and meta['stop_reason'] == sig.name
    assert json.loads(meta['counts']) == info.counts
    assert info.rosbag2['message_count'] == info.message_count


def test_sigkill_leaves_complete_chunks_readable(tmp_path):
    env = ros_env()
    out = tmp_path / 'killed.mcap'
    since = time.time_ns()
    rec = start_recorder(env, out, 'chunk_size:=4096')
    pub = start_publisher(env, 40_000, rate=2000)
    try:
        before = wait_for_messages(out, 2000)
        rec.kill()
        rec.wait(5)
    finally:
        stop(rec), stop(pub)
    info = br.inspect(out)
    assert info.truncated and info.reason
    assert info.metadata == {}  # closing records never written
    assert info.chunk_count >= 20 and info.chunk_count >= before.chunk_count
    n = info.counts[tp.CLOCK]
    assert n >= before.counts[tp.CLOCK] >= 2000
    origin = origin_of(out, since)
    assert_consecutive(out, tp.CLOCK, n, origin, truncated=True)
    assert_consecutive(out, tp.JOINT_STATES, info.counts[tp.JOINT_STATES], origin, truncated=True)
    with pytest.raises(br.BagError, match='truncated'):
        list(br.read_messages(out, strict=True))
