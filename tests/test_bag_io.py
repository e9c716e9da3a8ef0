"""Bag I/O without DDS: BagWriter → bag_reader and plain mcap + mcap_ros2; schemas, QoS YAML, stamps, cuts."""
from __future__ import annotations

import io
import json
import warnings

import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from parasync_core import topics as tp
from parasync_core.wire import stamp_ns
from parasync_record import bag_reader as br
from parasync_record.bag_writer import BagWriter
from parasync_record.msgdefs import DELIMITER, full_definition, type_hash
from parasync_record.qos import offered_qos_profiles_yaml, parse_offered_qos_profiles

TICK = 100_000  # 1e-4 s
N = 300


def _time(ns: int) -> dict:
    return {'sec': ns // 1_000_000_000, 'nanosec': ns % 1_000_000_000}


def joint_state(k: int) -> dict:
    return {'header': {'stamp': _time(k * TICK), 'frame_id': 'base'}, 'name': ['q1', 'q2', 'q3'],
            'position': [0.1 * k, -0.2 * k, 1e-3], 'velocity': [1.0, 2.0, 3.0], 'effort': [float(k), 0.5, -7.25]}


def clock(k: int) -> dict:
    return {'clock': _time(k * TICK)}


def trajectory(k: int, npts: int = 4) -> dict:
    return {'header': {'stamp': _time(k * TICK), 'frame_id': ''}, 'joint_names': ['X', 'Z', 'B'],
            'points': [{'positions': [j * 1.0, 2.0, 3.0], 'velocities': [0.0, 0.1, 0.2],
                        'accelerations': [1.0, 1.0, 1.0], 'effort': [],
                        'time_from_start': _time(j * TICK)} for j in range(npts)]}


def event(**kw) -> dict:
    return {'data': json.dumps(kw)}


def write_bag(out, chunk_size: int = 4096) -> dict[str, int]:
    """N clock + N joint_states, N//50 trajectories, 2 events; returns expected counts."""
    with BagWriter(out, chunk_size=chunk_size) as bag:
        for topic, msgtype in tp.TYPES.items():
            bag.add_topic(topic, msgtype, offered_qos_profiles_yaml(tp.QOS[topic]))
        bag.write_message(tp.EVENTS, event(event='run_info', node='plant'), 0)
        for k in range(N):
            if k % 50 == 0:
                bag.write_message(tp.REFERENCE_TASK, trajectory(k), k * TICK)
            bag.write_message(tp.CLOCK, clock(k), k * TICK)
            bag.write_message(tp.JOINT_STATES, joint_state(k), k * TICK)
        bag.write_message(tp.EVENTS, event(event='published', node='plant'), (N - 1) * TICK)
        counts = bag.counts()
        bag.close(extra_metadata={'completed': 'true', 'counts': json.dumps(counts)})
    return counts


EXPECTED = {tp.CLOCK: N, tp.JOINT_STATES: N, tp.JOINT_COMMANDS: 0, tp.REFERENCE_JOINT: 0,
            tp.REFERENCE_TASK: N // 50, tp.TRUTH: 0, tp.EVENTS: 2, tp.DIAGNOSTICS: 0}


@pytest.fixture
def bag_path(tmp_path):
    path = tmp_path / 'sub' / 'run.mcap'  # parent directory created by the writer
    assert write_bag(path) == EXPECTED
    return path


def test_counts_values_and_times_with_bag_reader(bag_path):
    info = br.inspect(bag_path)
    assert not info.truncated
    assert info.counts == EXPECTED
    assert info.types == tp.TYPES
    assert (info.start_ns, info.end_ns) == (0, (N - 1) * TICK)
    assert info.profile == 'ros2' and 'parasync' in info.library
    assert br.topic_counts(bag_path) == EXPECTED

    js = list(br.read_messages(bag_path, topics=[tp.JOINT_STATES]))
    assert len(js) == N
    for k, m in enumerate(js):
        assert m.topic == tp.JOINT_STATES and m.msgtype == 'sensor_msgs/msg/JointState'
        assert m.log_time_ns == k * TICK
        assert m.data.header.stamp.sec * 10**9 + m.data.header.stamp.nanosec == k * TICK
        assert m.data.header.frame_id == 'base'
        assert list(m.data.name) == ['q1', 'q2', 'q3']
        assert list(m.data.position) == pytest.approx([0.1 * k, -0.2 * k, 1e-3], abs=0)
        assert list(m.data.effort) == [float(k), 0.5, -7.25]
    traj = [m.data for m in br.read_messages(bag_path, topics=[tp.REFERENCE_TASK])]
    assert len(traj) == N // 50 and len(traj[1].points) == 4
    assert traj[1].points[3].time_from_start.nanosec == 3 * TICK
    assert list(traj[1].points[2].positions) == [2.0, 2.0, 3.0]
    events = [json.loads(m.data.data) for m in br.read_messages(bag_path, topics=[tp.EVENTS])]
    assert [e['event'] for e in events] == ['run_info', 'published']
    raw = list(br.read_messages(bag_path, decode=False))
    assert len(raw) == sum(EXPECTED.values()) and all(isinstance(m.data, bytes) for m in raw)


def test_plain_mcap_and_mcap_ros2_read_the_same(bag_path):
    with open(bag_path, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        by_topic: dict[str, list] = {}
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            by_topic.setdefault(channel.topic, []).append((message.log_time, message.publish_time,
                                                           message.sequence, decoded))
            assert schema.encoding == 'ros2msg' and channel.message_encoding == 'cdr'
    assert {t: len(v) for t, v in by_topic.items()} == {t: n for t, n in EXPECTED.items() if n}
    clocks = by_topic[tp.CLOCK]
    assert [c[0] for c in clocks] == [k * TICK for k in range(N)]
    assert [c[1] for c in clocks] == [k * TICK for k in range(N)]  # publish time = log time
    assert [c[2] for c in clocks] == list(range(N))  # sequence per channel
    assert [c[3].clock.nanosec for c in clocks] == [k * TICK for k in range(N)]
    assert summary.statistics.message_count == sum(EXPECTED.values())
    for channel in summary.channels.values():
        profiles = parse_offered_qos_profiles(channel.metadata['offered_qos_profiles'])
        assert profiles[0]['depth'] == tp.QOS[channel.topic].depth
        assert profiles[0]['durability'] == tp.QOS[channel.topic].durability
        assert channel.metadata['topic_type_hash'].startswith('RIHS01_')


def assert_same_cdr(mine: bytes, theirs: bytes, msg, msgtype) -> None:
    """Byte-equal up to what Fast CDR leaves uninitialized: padding bytes (seen: 0x7f, 0x67; mcap_ros2 writes
    zeros) and, for some types, a tail, since rclpy's serialize_message returns the *estimated* size (20 bytes
    more for a 3-point JointTrajectory). So: ours is no longer, every differing byte in our length is a zero
    of ours, and both decode to the same message with rclpy."""
    from rclpy.serialization import deserialize_message

    assert len(mine) <= len(theirs)
    diff = [i for i, (a, b) in enumerate(zip(mine, theirs)) if a != b]
    assert all(mine[i] == 0 for i in diff), diff
    assert len(diff) <= len(mine) // 8
    assert deserialize_message(mine, msgtype) == msg
    assert deserialize_message(theirs, msgtype) == msg


def test_write_message_bytes_equal_rclpy_serialization():
    ser = pytest.importorskip('rclpy.serialization')
    from builtin_interfaces.msg import Duration, Time
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    bag = BagWriter(io.BytesIO())
    for topic, msgtype in tp.TYPES.items():
        bag.add_topic(topic, msgtype, offered_qos_profiles_yaml(tp.QOS[topic]))
    k = 123457
    d = joint_state(k)
    js = JointState(name=d['name'], position=d['position'], velocity=d['velocity'], effort=d['effort'])
    js.header.stamp = Time(**d['header']['stamp'])
    js.header.frame_id = 'base'
    assert_same_cdr(bag.serialize(tp.JOINT_STATES, d), ser.serialize_message(js), js, JointState)
    c = Clock(clock=Time(**_time(k * TICK)))
    assert bag.serialize(tp.CLOCK, clock(k)) == ser.serialize_message(c)  # no padding: exactly equal
    s = String(data=json.dumps({'a': 'ü'}))
    assert_same_cdr(bag.serialize(tp.EVENTS, event(a='ü')), ser.serialize_message(s), s, String)
    t = trajectory(k, npts=3)
    jt = JointTrajectory(joint_names=t['joint_names'])
    jt.header.stamp = Time(**t['header']['stamp'])
    jt.points = [JointTrajectoryPoint(positions=p['positions'], velocities=p['velocities'],
                                      accelerations=p['accelerations'],
                                      time_from_start=Duration(**p['time_from_start'])) for p in t['points']]
    assert_same_cdr(bag.serialize(tp.REFERENCE_TASK, t), ser.serialize_message(jt), jt, JointTrajectory)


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
    from mcap_ros2._dynamic import generate_dynamic  # the schema text is usable by mcap_ros2
    assert 'demo_msgs/msg/Outer' in generate_dynamic('demo_msgs/msg/Outer', text)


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
    assert rb['starting_time'] == {'nanoseconds_since_epoch': 0}
    assert rb['duration'] == {'nanoseconds': (N - 1) * TICK}
    assert rb['relative_file_paths'] == ['run.mcap']
    got = {t['topic_metadata']['name']: t for t in rb['topics_with_message_count']}
    assert {k: v['message_count'] for k, v in got.items()} == EXPECTED
    for topic, t in got.items():
        md = t['topic_metadata']
        assert md['type'] == tp.TYPES[topic] and md['serialization_format'] == 'cdr'
        qos = md['offered_qos_profiles'][0]
        assert qos['history'] == 'keep_last' and qos['depth'] == tp.QOS[topic].depth
        assert qos['reliability'] == 'reliable' and qos['liveliness'] == 'automatic'
        assert qos['deadline'] == {'sec': 2147483647, 'nsec': 4294967295}
    assert br.inspect(bag_path).rosbag2['message_count'] == sum(EXPECTED.values())


def test_qos_yaml_and_rclpy():
    profiles = yaml.safe_load(offered_qos_profiles_yaml(tp.Qos(depth=7, reliability='best_effort')))
    assert profiles == [{
        'history': 'keep_last', 'depth': 7, 'reliability': 'best_effort', 'durability': 'volatile',
        'deadline': {'sec': 2147483647, 'nsec': 4294967295}, 'lifespan': {'sec': 2147483647, 'nsec': 4294967295},
        'liveliness': 'automatic', 'liveliness_lease_duration': {'sec': 2147483647, 'nsec': 4294967295},
        'avoid_ros_namespace_conventions': False}]
    with pytest.raises(ValueError):
        offered_qos_profiles_yaml(tp.Qos(depth=1, reliability='sometimes'))
    pytest.importorskip('rclpy')
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

    from parasync_ros.qos import to_rclpy
    q = to_rclpy(tp.QOS[tp.EVENTS])
    assert q.depth == 1000 and q.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert q.reliability == ReliabilityPolicy.RELIABLE


def test_cdr_stamp_on_serialized_messages():
    bag = BagWriter(io.BytesIO())
    for topic, msgtype in tp.TYPES.items():
        bag.add_topic(topic, msgtype)
    for k in (0, 1, 9999, 10_000, 123_456_789):
        ns = k * TICK
        assert stamp_ns(bag.serialize(tp.JOINT_STATES, joint_state(k))) == ns
        assert stamp_ns(bag.serialize(tp.CLOCK, clock(k))) == ns
        assert stamp_ns(bag.serialize(tp.REFERENCE_JOINT, trajectory(k))) == ns


def test_truncated_bag_reads_complete_chunks(tmp_path):
    path = tmp_path / 'full.mcap'
    write_bag(path, chunk_size=2048)
    full = br.inspect(path)
    assert full.chunk_count >= 10
    data = path.read_bytes()
    # cut in the middle of a later chunk: find chunk starts (opcode 0x06) via the summary's chunk index
    with open(path, 'rb') as f:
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
    bag.add_topic(tp.CLOCK, tp.TYPES[tp.CLOCK], offered_qos_profiles_yaml(tp.CLOCK_QOS))
    data = bag.serialize(tp.CLOCK, clock(5))
    bag.write_raw(tp.CLOCK, data, 77, publish_time_ns=66)
    assert bag.counts() == {tp.CLOCK: 1}
    bag.close()
    bag.close()  # idempotent
    buf.seek(0)
    (schema, channel, message), = list(make_reader(buf).iter_messages())
    assert (message.log_time, message.publish_time, message.data) == (77, 66, data)
    assert schema.name == 'rosgraph_msgs/msg/Clock'
