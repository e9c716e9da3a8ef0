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

"""Bag I/O without DDS: BagWriter → bag_reader, plain mcap and rosbags (an independent reader and decoder); schemas,
QoS, times on a real epoch, cuts."""
from __future__ import annotations

import io
import json
import time
import warnings

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader

from parasync_core import bagpaths
from parasync_core import topics as tp
from parasync_core import wire
from parasync_record import bag_reader as br
from parasync_record.bag_writer import BagWriter
from parasync_record.msgdefs import DELIMITER, full_definition, type_hash
from parasync_record.qos import INFINITE_NS, offered_profile, profile_of

TICK = 100_000  # 1e-4 s
N = 300
ORIGIN = 1_765_000_000_123_456_789   # wall time of sim time 0 [ns since the epoch]
STATES = wire.JointStateCodec(['q1', 'q2', 'q3'], 'base')


def joint_state(k: int) -> bytes:
    return STATES.encode(k * TICK, [0.1 * k, -0.2 * k, 1e-3], [1.0, 2.0, 3.0], [float(k), 0.5, -7.25])


def clock(k: int) -> bytes:
    return wire.encode_clock(k * TICK)


def trajectory(k: int, npts: int = 4) -> bytes:
    pos = np.array([[j * 1.0, 2.0, 3.0] for j in range(npts)])
    return wire.encode_joint_trajectory(k * TICK, ['X', 'Z', 'B'], pos, np.tile([0.0, 0.1, 0.2], (npts, 1)),
                                        np.ones((npts, 3)), np.arange(npts) * TICK)


def event(**kw) -> bytes:
    return wire.encode_string(json.dumps(kw))


def write_bag(out, chunk_size: int = 4096) -> dict[str, int]:
    """N clock + N joint_states, N//50 trajectories, 2 events; returns expected counts."""
    with BagWriter(out, chunk_size=chunk_size, time_origin_ns=ORIGIN) as bag:
        for topic, msgtype in tp.TYPES.items():
            bag.add_topic(topic, msgtype, [profile_of(tp.QOS[topic])])
        bag.write(tp.EVENTS, event(event='run_info', node='plant'), 0)
        for k in range(N):
            if k % 50 == 0:
                bag.write(tp.REFERENCE_TASK, trajectory(k), k * TICK)
            bag.write(tp.CLOCK, clock(k), k * TICK)
            bag.write(tp.JOINT_STATES, joint_state(k), k * TICK)
        bag.write(tp.EVENTS, event(event='published', node='plant'), (N - 1) * TICK)
        counts = bag.counts()
        bag.close(extra_metadata={'completed': 'true', 'counts': json.dumps(counts)})
    return counts


EXPECTED = {tp.CLOCK: N, tp.JOINT_STATES: N, tp.JOINT_COMMANDS: 0, tp.REFERENCE_JOINT: 0,
            tp.REFERENCE_TASK: N // 50, tp.TRUTH: 0, tp.EVENTS: 2, tp.DIAGNOSTICS: 0}


@pytest.fixture
def bag_path(tmp_path):
    path = tmp_path / 'sub' / 'run'  # the bag folder; its parent directory created by the writer
    assert write_bag(path) == EXPECTED
    return path


def test_counts_values_and_times_with_bag_reader(bag_path):
    info = br.inspect(bag_path)
    assert not info.truncated
    assert info.counts == EXPECTED
    assert info.types == tp.TYPES
    assert (info.start_ns, info.end_ns) == (ORIGIN, ORIGIN + (N - 1) * TICK)   # log time: origin + sim time
    assert info.time_origin_ns == ORIGIN
    assert info.profile == 'ros2' and 'parasync' in info.library
    assert br.topic_counts(bag_path) == EXPECTED

    js = list(br.read_messages(bag_path, topics=[tp.JOINT_STATES]))
    assert len(js) == N
    for k, m in enumerate(js):
        assert m.topic == tp.JOINT_STATES and m.msgtype == 'sensor_msgs/msg/JointState'
        assert m.log_time_ns == ORIGIN + k * TICK and m.data.stamp_ns == k * TICK   # the sim stamp in the header
        assert m.data.names == ['q1', 'q2', 'q3']
        assert m.data.position.tolist() == [0.1 * k, -0.2 * k, 1e-3]
        assert m.data.effort.tolist() == [float(k), 0.5, -7.25]
    traj = [m.data for m in br.read_messages(bag_path, topics=[tp.REFERENCE_TASK])]
    assert len(traj) == N // 50 and traj[1].positions.shape == (4, 3)
    assert traj[1].time_from_start[3] == 3 * TICK and traj[1].stamp_ns == 50 * TICK
    assert traj[1].positions[2].tolist() == [2.0, 2.0, 3.0]
    events = [json.loads(m.data) for m in br.read_messages(bag_path, topics=[tp.EVENTS])]
    assert [e['event'] for e in events] == ['run_info', 'published']
    raw = list(br.read_messages(bag_path, decode=False))
    assert len(raw) == sum(EXPECTED.values()) and all(isinstance(m.data, bytes) for m in raw)


def test_plain_mcap_and_rosbags_read_the_same(bag_path):
    """Times, sequences and QoS with mcap's own reader; every message decoded by rosbags (its own CDR decoder and
    Jazzy's types) equal to what the wire decodes."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    with open(bagpaths.storage(bag_path), 'rb') as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        by_topic: dict[str, list] = {}
        for schema, channel, message in reader.iter_messages():
            by_topic.setdefault(channel.topic, []).append((message.log_time, message.publish_time, message.sequence))
            assert schema.encoding == 'ros2msg' and channel.message_encoding == 'cdr'
    assert {t: len(v) for t, v in by_topic.items()} == {tp.resolve(t): n for t, n in EXPECTED.items() if n}
    clocks = by_topic[tp.CLOCK]
    assert [c[0] for c in clocks] == [c[1] for c in clocks] == [ORIGIN + k * TICK for k in range(N)]
    assert [c[2] for c in clocks] == list(range(N))  # sequence per channel
    assert summary.statistics.message_count == sum(EXPECTED.values())
    for channel in summary.channels.values():
        offered = yaml.safe_load(channel.metadata['offered_qos_profiles'])
        assert offered == [profile_of(tp.QOS[tp.table_name(channel.topic)])]
        assert channel.metadata['topic_type_hash'].startswith('RIHS01_')
    store = get_typestore(Stores.ROS2_JAZZY)
    with Reader(bag_path) as r:
        assert r.message_count == sum(EXPECTED.values()) and r.start_time == ORIGIN
        decoded = [(tp.table_name(c.topic), t, store.deserialize_cdr(raw, c.msgtype)) for c, t, raw in r.messages()]
        qos = {tp.table_name(c.topic): c.ext.offered_qos_profiles[0] for c in r.connections}
    mine = [(m.topic, m.log_time_ns, m.data) for m in br.read_messages(bag_path)]
    assert [d[:2] for d in decoded] == [m[:2] for m in mine]
    for (topic, _, theirs), (_, _, ours) in zip(decoded, mine):
        if topic == tp.CLOCK:
            assert theirs.clock.sec * 10**9 + theirs.clock.nanosec == ours
        elif topic == tp.JOINT_STATES:
            assert (theirs.header.stamp.sec * 10**9 + theirs.header.stamp.nanosec, list(theirs.name)) == \
                (ours.stamp_ns, ours.names)
            for a, b in ((theirs.position, ours.position), (theirs.effort, ours.effort)):
                np.testing.assert_array_equal(a, b)
        elif topic == tp.REFERENCE_TASK:
            np.testing.assert_array_equal([p.positions for p in theirs.points], ours.positions)
            assert [p.time_from_start.nanosec for p in theirs.points] == ours.time_from_start.tolist()
        else:
            assert theirs.data == ours
    assert qos[tp.EVENTS].depth == tp.EVENTS_QOS.depth and qos[tp.EVENTS].durability.name == 'TRANSIENT_LOCAL'


def test_the_time_origin_is_the_writers_start_wall_time():
    before = time.time_ns()
    bag = BagWriter(io.BytesIO())
    assert before <= bag.time_origin_ns <= time.time_ns()
    bag.add_topic(tp.CLOCK, tp.TYPES[tp.CLOCK])
    bag.write(tp.CLOCK, clock(3), 3 * TICK)
    assert bag.rosbag2_metadata()['starting_time'] == {'nanoseconds_since_epoch': bag.time_origin_ns + 3 * TICK}
    assert bag.rosbag2_metadata()['custom_data'] == {'sim_time_origin_ns': str(bag.time_origin_ns)}


def test_full_definitions():
    js = full_definition('sensor_msgs/msg/JointState')
    assert js.startswith(open(_share('sensor_msgs/msg/JointState.msg')).read())
    assert js.count(DELIMITER) == 2
    assert 'MSG: std_msgs/Header\n' in js and 'MSG: builtin_interfaces/Time\n' in js
    assert js.index('MSG: std_msgs/Header') < js.index('MSG: builtin_interfaces/Time')  # depth first
    jt = full_definition('trajectory_msgs/msg/JointTrajectory')
    for dep in ('std_msgs/Header', 'builtin_interfaces/Time', 'trajectory_msgs/JointTrajectoryPoint',
                'builtin_interfaces/Duration'):
        assert jt.count(f'MSG: {dep}\n') == 1
    assert jt.count(DELIMITER) == 4
    clock_def = full_definition('rosgraph_msgs/msg/Clock')
    assert clock_def.count(DELIMITER) == 1 and 'MSG: builtin_interfaces/Time' in clock_def
    assert DELIMITER not in full_definition('std_msgs/msg/String')
    assert full_definition('sensor_msgs/JointState') == js
    assert type_hash('sensor_msgs/msg/JointState').startswith('RIHS01_')


def test_full_definition_syntax(tmp_path):
    """Arrays, bounds, constants, comments, unqualified same-package names and bare Header."""
    msg = tmp_path / 'demo_msgs' / 'msg'
    msg.mkdir(parents=True)
    (msg / 'Outer.msg').write_text(
        '# comment with Inner words\nint32 FOO=3\nstring<=8 short\nInner[] many  # trailing\n'
        'demo_msgs/Inner[4] fixed\nInner[<=2] bounded\nHeader header\nbuiltin_interfaces/Time t\n')
    (msg / 'Inner.msg').write_text('float64[] x\nbuiltin_interfaces/Duration d\n')
    std = tmp_path / 'std_msgs' / 'msg'
    std.mkdir(parents=True)
    (std / 'Header.msg').write_text('builtin_interfaces/Time stamp\nstring frame_id\n')
    bi = tmp_path / 'builtin_interfaces' / 'msg'
    bi.mkdir(parents=True)
    (bi / 'Time.msg').write_text('int32 sec\nuint32 nanosec\n')
    (bi / 'Duration.msg').write_text('int32 sec\nuint32 nanosec\n')
    text = full_definition('demo_msgs/msg/Outer', share_dirs=[tmp_path])
    heads = [line for line in text.splitlines() if line.startswith('MSG: ')]
    assert heads == ['MSG: builtin_interfaces/Time', 'MSG: demo_msgs/Inner', 'MSG: builtin_interfaces/Duration',
                     'MSG: std_msgs/Header']
    from rosbags.typesys.msg import get_types_from_msg   # the schema text is usable by rosbags
    types = get_types_from_msg(text, 'demo_msgs/msg/Outer')
    assert [f[0] for f in types['demo_msgs/msg/Outer'][1]] == ['short', 'many', 'fixed', 'bounded', 'header', 't']
    assert set(types) == {'demo_msgs/msg/Outer', 'demo_msgs/msg/Inner', 'std_msgs/msg/Header',
                          'builtin_interfaces/msg/Time', 'builtin_interfaces/msg/Duration'}


def _share(rel: str) -> str:
    from parasync_record.msgdefs import default_share_dirs
    for d in default_share_dirs():
        pkg, ns, name = rel.split('/')
        if (d / pkg / ns / name).is_file():
            return str(d / pkg / ns / name)
    raise FileNotFoundError(rel)


def test_metadata_records(bag_path):
    meta = br.read_metadata(bag_path)
    assert set(meta) == {'rosbag2', 'parasync'}
    assert meta['parasync']['completed'] == 'true'
    assert json.loads(meta['parasync']['counts']) == EXPECTED
    rb = yaml.safe_load(meta['rosbag2']['serialized_metadata'])
    assert rb['version'] == 9 and rb['storage_identifier'] == 'mcap'
    assert rb['message_count'] == sum(EXPECTED.values())
    assert rb['starting_time'] == {'nanoseconds_since_epoch': ORIGIN}
    assert rb['custom_data'] == {'sim_time_origin_ns': str(ORIGIN)}
    assert rb['duration'] == {'nanoseconds': (N - 1) * TICK}
    assert rb['relative_file_paths'] == ['run_0.mcap'] and rb['files'][0]['path'] == 'run_0.mcap'
    # metadata.yaml beside the MCAP (what rosbag2 and rosbags read) is the record's BagMetadata
    assert sorted(p.name for p in bag_path.iterdir()) == ['metadata.yaml', 'run_0.mcap']
    assert yaml.safe_load((bag_path / 'metadata.yaml').read_text()) == {'rosbag2_bagfile_information': rb}
    got = {tp.table_name(t['topic_metadata']['name']): t for t in rb['topics_with_message_count']}
    assert {k: v['message_count'] for k, v in got.items()} == EXPECTED
    for topic, t in got.items():
        md = t['topic_metadata']
        assert md['type'] == tp.TYPES[topic] and md['serialization_format'] == 'cdr'
        assert md['offered_qos_profiles'] == [profile_of(tp.QOS[topic])]
    assert br.inspect(bag_path).rosbag2['message_count'] == sum(EXPECTED.values())


def test_qos_profiles_and_rclpy():
    infinite = {'sec': 9223372036, 'nsec': 854775807}                 # RMW_DURATION_INFINITE, as rosbag2 writes it
    assert profile_of(tp.Qos(depth=7, reliability='best_effort')) == {
        'history': 'keep_last', 'depth': 7, 'reliability': 'best_effort', 'durability': 'volatile',
        'deadline': infinite, 'lifespan': infinite, 'liveliness': 'automatic', 'liveliness_lease_duration': infinite,
        'avoid_ros_namespace_conventions': False}
    assert offered_profile('unknown', 0, 'reliable', 'transient_local', 1_500_000_000)['deadline'] == \
        {'sec': 1, 'nsec': 500_000_000}
    assert INFINITE_NS == 2**63 - 1
    with pytest.raises(ValueError):
        profile_of(tp.Qos(depth=1, reliability='sometimes'))
    pytest.importorskip('rclpy')
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

    from parasync_ros.qos import to_rclpy
    q = to_rclpy(tp.QOS[tp.EVENTS])
    assert q.depth == 1000 and q.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert q.reliability == ReliabilityPolicy.RELIABLE


def test_offered_profiles_go_into_the_channel_until_its_first_message_and_all_into_the_record():
    buf = io.BytesIO()
    bag = BagWriter(buf, compression='none')
    first, second = profile_of(tp.Qos(depth=5)), profile_of(tp.Qos(depth=6, reliability='best_effort'))
    bag.add_topic(tp.CLOCK, tp.TYPES[tp.CLOCK])
    bag.add_topic(tp.EVENTS, tp.TYPES[tp.EVENTS], [first])
    bag.offer(tp.CLOCK, [first, first])
    bag.write(tp.CLOCK, clock(0), 0)
    bag.offer(tp.CLOCK, [second])                                     # after the first message: the record only
    record = {t['topic_metadata']['name']: t['topic_metadata']['offered_qos_profiles']
              for t in bag.rosbag2_metadata()['topics_with_message_count']}
    assert record == {tp.CLOCK: [first, second], tp.resolve(tp.EVENTS): [first]}
    bag.close()
    buf.seek(0)
    channels = make_reader(buf).get_summary().channels.values()
    assert {c.topic: yaml.safe_load(c.metadata['offered_qos_profiles']) for c in channels} == \
        {tp.CLOCK: [first], tp.resolve(tp.EVENTS): [first]}             # a topic without messages is listed too


def test_truncated_bag_reads_complete_chunks(tmp_path):
    path = tmp_path / 'full'
    write_bag(path, chunk_size=2048)
    full = br.inspect(path)
    assert full.chunk_count >= 10
    data = bagpaths.storage(path).read_bytes()
    # cut in the middle of a later chunk: find chunk starts (opcode 0x06) via the summary's chunk index
    with open(bagpaths.storage(path), 'rb') as f:
        idx = make_reader(f).get_summary().chunk_indexes
    target = idx[len(idx) * 2 // 3]
    cut = target.chunk_start_offset + target.chunk_length // 2
    cut_path = tmp_path / 'cut.mcap'
    cut_path.write_bytes(data[:cut])

    info = br.inspect(cut_path)
    assert info.truncated and info.reason
    complete = [c for c in idx if c.chunk_start_offset + c.chunk_length <= cut]
    assert info.chunk_count == len(complete) == len(idx) * 2 // 3
    assert info.metadata == {}
    assert info.end_ns == max(c.message_end_time for c in complete)
    # exactly the messages of the complete chunks, in order, equal to the full file's first ones
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter('always')
        got = list(br.read_messages(cut_path, decode=False))
    assert any(issubclass(w.category, br.BagTruncatedWarning) for w in caught)
    want = list(br.read_messages(path, decode=False))[:len(got)]
    assert got == want and len(got) == info.message_count
    assert info.counts[tp.CLOCK] == sum(1 for m in got if m.topic == tp.CLOCK)
    assert 0 < info.counts[tp.CLOCK] < N
    with pytest.raises(br.BagError, match='truncated'):
        list(br.read_messages(cut_path, strict=True))
    # header only (killed before the first chunk) and a cut inside the magic: empty, truncated
    for n in (len(br.MAGIC) + 20, 5):
        p = tmp_path / f'head{n}.mcap'
        p.write_bytes(data[:n])
        head = br.inspect(p)
        assert head.truncated and head.message_count == 0
        with warnings.catch_warnings():
            warnings.simplefilter('ignore')
            assert list(br.read_messages(p)) == []


def test_garbage_and_empty_files_raise_bag_error(tmp_path):
    empty = tmp_path / 'empty.mcap'
    empty.write_bytes(b'')
    garbage = tmp_path / 'garbage.mcap'
    garbage.write_bytes(b'this is not an mcap file at all' * 10)
    for p in (empty, garbage, tmp_path / 'missing.mcap'):
        with pytest.raises(br.BagError, match=p.name):
            br.inspect(p)
        with pytest.raises(br.BagError, match=p.name):
            list(br.read_messages(p))
        with pytest.raises(br.BagError):
            br.topic_counts(p)


def test_bytesio_output_and_raw_writes():
    buf = io.BytesIO()
    bag = BagWriter(buf, chunk_size=1 << 20, compression='none')
    bag.add_topic(tp.CLOCK, tp.TYPES[tp.CLOCK], [profile_of(tp.CLOCK_QOS)])
    data = clock(5)
    bag.write_raw(tp.CLOCK, data, 77, publish_time_ns=66)
    assert bag.counts() == {tp.CLOCK: 1}
    bag.close()
    bag.close()  # idempotent
    buf.seek(0)
    (schema, channel, message), = list(make_reader(buf).iter_messages())
    assert (message.log_time, message.publish_time, message.data) == (77, 66, data)
    assert schema.name == 'rosgraph_msgs/msg/Clock'


def test_a_bag_is_a_rosbag2_folder_taken_as_folder_or_file_and_never_written_into(tmp_path):
    """``run.mcap`` names the folder ``run/``; the reader takes the folder, its .mcap and that name alike; a folder
    that exists (a run's or not) is refused before anything is written into it."""
    write_bag(tmp_path / 'run.mcap')
    folder = tmp_path / 'run'
    assert sorted(p.name for p in folder.iterdir()) == ['metadata.yaml', 'run_0.mcap']
    for given in (folder, tmp_path / 'run.mcap', folder / 'run_0.mcap'):
        assert br.topic_counts(given) == EXPECTED
    other = tmp_path / 'theirs'
    other.mkdir()
    (other / 'notes.txt').write_text('keep')
    for existing in (folder, other):
        before = sorted((p.name, p.read_bytes()) for p in existing.iterdir())
        with pytest.raises(FileExistsError):
            BagWriter(existing)
        assert sorted((p.name, p.read_bytes()) for p in existing.iterdir()) == before


def test_a_bag_cut_by_a_failed_write_gets_metadata_of_what_it_holds(tmp_path):
    """A write that fails (a full disk) leaves metadata.yaml that counts what the file holds up to its last complete
    chunk, says why, and that rosbags opens and decodes to the end."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore
    bag = BagWriter(tmp_path / 'cut', chunk_size=2048, compression='none', time_origin_ns=ORIGIN)
    bag.add_topic(tp.CLOCK, tp.TYPES[tp.CLOCK])
    real = bag._file.write
    budget = [6000]                     # bytes the disk has room for

    def full_disk(data):
        if len(data) > budget[0]:
            raise OSError(28, 'No space left on device')
        budget[0] -= len(data)
        return real(data)
    bag._file.write = full_disk
    with pytest.raises(OSError):
        for k in range(N):
            bag.write(tp.CLOCK, clock(k), k * TICK)
    bag.close()
    info = br.inspect(tmp_path / 'cut')
    held = info.counts[tp.CLOCK]
    assert info.truncated and 0 < held < bag.counts()[tp.CLOCK]
    meta = yaml.safe_load((tmp_path / 'cut' / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['message_count'] == meta['files'][0]['message_count'] == held
    assert meta['topics_with_message_count'][0]['message_count'] == held and meta['custom_data']['truncated']
    assert meta['duration']['nanoseconds'] == (held - 1) * TICK
    store = get_typestore(Stores.ROS2_JAZZY)
    with Reader(tmp_path / 'cut') as r:
        stamps = [store.deserialize_cdr(raw, c.msgtype).clock.nanosec for c, _, raw in r.messages()]
    assert stamps == [k * TICK for k in range(held)]
