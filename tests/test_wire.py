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

"""The graph's hand-written CDR (parasync_core.wire) against rclpy's own serialization.

rclpy's ``serialize_message`` (rmw_fastrtps) leaves padding bytes uninitialised and returns its size
*estimate* (a tail of junk), so "byte for byte" means: our bytes equal an independent reference writer
here (zeros for padding), and that reference equals rclpy's bytes at every non-padding position. On top,
rclpy deserializes ours to the same message, and a real publish_raw / raw take round trip is exact.
"""
from __future__ import annotations

import struct
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from builtin_interfaces.msg import Duration
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from parasync_core import topics, wire
from parasync_core.wire import JointStateCodec, decode_joint_state, decode_joint_trajectory

NS = 1_000_000_000
SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


# ------------------------------------------------------------------------------------ reference writer
class Ref:
    """Straightforward XCDR1 LE writer: zero padding, and it records which bytes are padding."""

    def __init__(self) -> None:
        self.buf = bytearray(b'\x00\x01\x00\x00')
        self.pad: list[int] = []

    def align(self, n: int) -> None:
        while (len(self.buf) - 4) % n:
            self.pad.append(len(self.buf))
            self.buf.append(0)

    def u32(self, v: int, fmt: str = '<I') -> None:
        self.align(4)
        self.buf += struct.pack(fmt, v)

    def time(self, sec: int, nsec: int) -> None:
        self.u32(sec, '<i')
        self.u32(nsec)

    def string(self, s: str) -> None:
        b = s.encode('utf-8')
        self.u32(len(b) + 1)
        self.buf += b + b'\x00'

    def strings(self, ss) -> None:
        self.u32(len(ss))
        for s in ss:
            self.string(s)

    def octet(self, v: int) -> None:
        self.buf.append(v)

    def doubles(self, a) -> None:
        a = np.asarray(a, dtype='<f8')
        self.u32(len(a))
        if len(a):
            self.align(8)
            self.buf += a.tobytes()


def ref_joint_state(sec, nsec, frame_id, names, p, v, e) -> Ref:
    r = Ref()
    r.time(sec, nsec)
    r.string(frame_id)
    r.strings(names)
    for a in (p, v, e):
        r.doubles(a)
    return r


def ref_trajectory(sec, nsec, frame_id, names, points) -> Ref:
    """points: (positions, velocities, accelerations, effort, (sec, nanosec)) tuples."""
    r = Ref()
    r.time(sec, nsec)
    r.string(frame_id)
    r.strings(names)
    r.u32(len(points))
    for *seqs, (ts, tn) in points:
        for a in seqs:
            r.doubles(a)
        r.time(ts, tn)
    return r


def assert_matches_rmw(ref: Ref, rmw: bytes) -> None:
    """The reference equals rclpy's bytes except at padding (uninitialised there) and rclpy's junk tail."""
    assert len(rmw) >= len(ref.buf)
    mine = np.frombuffer(bytes(ref.buf), np.uint8)
    theirs = np.frombuffer(rmw, np.uint8, len(mine))
    keep = np.ones(len(mine), bool)
    keep[ref.pad] = False
    bad = np.flatnonzero((mine != theirs) & keep)
    assert bad.size == 0, f'differ at non-padding bytes {bad.tolist()}'


# ------------------------------------------------------------------------------------ helpers
def bits(a) -> np.ndarray:
    return np.asarray(a, dtype=np.float64).view(np.uint64)


def assert_bits(a, b) -> None:
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    assert a.shape == b.shape and a.dtype == b.dtype == np.float64
    assert np.array_equal(a.view(np.uint64), b.view(np.uint64))


def floats_from_bits(u) -> np.ndarray:
    return np.array(u, dtype=np.uint64).view(np.float64)


def js_msg(sec, nsec, frame_id, names, p, v, e) -> JointState:
    m = JointState(name=list(names), position=list(p), velocity=list(v), effort=list(e))
    m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id = sec, nsec, frame_id
    return m


def jt_msg(sec, nsec, frame_id, names, points) -> JointTrajectory:
    m = JointTrajectory(joint_names=list(names), points=[
        JointTrajectoryPoint(positions=list(p), velocities=list(v), accelerations=list(a), effort=list(e),
                             time_from_start=Duration(sec=ts, nanosec=tn)) for p, v, a, e, (ts, tn) in points])
    m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id = sec, nsec, frame_id
    return m


def assert_js_equal(m: JointState, sec, nsec, frame_id, names, p, v, e) -> None:
    assert (m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id) == (sec, nsec, frame_id)
    assert list(m.name) == list(names)
    for got, want in ((m.position, p), (m.velocity, v), (m.effort, e)):
        assert_bits(np.array(got, dtype=np.float64), want)


SPECIAL = np.array([0.0, -0.0, 1.5, -2.25, np.inf, -np.inf, np.nan, -np.nan, 5e-324, -1.7976931348623157e308,
                    1e-310, 123456.789])
SNAN = floats_from_bits([0x7FF0000000000001, 0xFFF4000000000ABC, 0x7FF8DEADBEEF0001])   # NaN payloads


# ------------------------------------------------------------------------------------ JointState encode
ENCODE_CASES = [
    # (stamp_ns, names, position, velocity, effort)
    (0, ['q1', 'q2', 'q3'], [0.1, 0.2, 0.3], [1.0, 2.0, 3.0], [4.0, 5.0, 6.0]),
    (123_456_789_012, ['q1', 'q2', 'q3'], [], [], [-1.0, np.inf, np.nan]),               # the controller's command
    ((2**31 - 1) * NS + 999_999_999, ['q1', 'q2', 'q3'], SPECIAL[:3], SPECIAL[3:6], SPECIAL[6:9]),
    (-1, ['a', 'bb', 'ccc', 'dddd'], SPECIAL[8:12], [], SPECIAL[:4]),                      # sec −1, nanosec 1e9 − 1
    (-(2**31) * NS, ['j1', 'j2', 'j3', 'j4'], [], SPECIAL[4:8], SNAN.tolist() + [0.0]),
    (7 * NS + 1, ['leg_1', 'leg_2', 'leg_3'], np.array([-0.0, -1e300, 2.0]), np.zeros(3), np.array([], float)),
    (4 * NS, ['ü', 'joint with spaces', ''], [], [], []),
    (10**15, ['a'] * 4, np.arange(4, dtype=np.float32), [1, 2, 3, 4], SNAN.tolist() + [-np.nan]),
]


@pytest.mark.parametrize('stamp_ns,names,p,v,e', ENCODE_CASES)
def test_encode_equals_rclpy_serialization(stamp_ns, names, p, v, e):
    sec, nsec = stamp_ns // NS, stamp_ns % NS
    pf, vf, ef = (np.asarray(x, dtype=np.float64) for x in (p, v, e))
    codec = JointStateCodec(names)
    enc = codec.encode(stamp_ns, p, v, e)
    ref = ref_joint_state(sec, nsec, '', names, pf, vf, ef)
    assert enc == bytes(ref.buf)
    msg = js_msg(sec, nsec, '', names, pf.tolist(), vf.tolist(), ef.tolist())
    assert_matches_rmw(ref, serialize_message(msg))
    assert_js_equal(deserialize_message(enc, JointState), sec, nsec, '', names, pf, vf, ef)
    # lists and arrays encode alike; a second call (cached Struct) is identical
    assert codec.encode(stamp_ns, pf.tolist(), vf.tolist(), ef.tolist()) == enc == codec.encode(stamp_ns, p, v, e)


def test_encode_defaults_and_frame_id():
    codec = JointStateCodec(['q1', 'q2', 'q3'])
    assert codec.encode(5, effort=[1.0, 2.0, 3.0]) == codec.encode(5, [], [], [1.0, 2.0, 3.0])
    framed = JointStateCodec(['x'], frame_id='base_link').encode(3 * NS, [1.0], [2.0], [3.0])
    assert_js_equal(deserialize_message(framed, JointState), 3, 0, 'base_link', ['x'], [1.0], [2.0], [3.0])


def test_encode_errors():
    codec = JointStateCodec(['q1'])
    with pytest.raises(ValueError, match='not encodable'):
        codec.encode(2**31 * NS, [1.0], [], [])                 # sec does not fit int32
    with pytest.raises(ValueError, match='not encodable'):
        codec.encode(0, ['x'], [], [])
    with pytest.raises(ValueError, match='NUL'):
        JointStateCodec(['a\x00b'])


text = st.text(st.characters(blacklist_categories=('Cs',), blacklist_characters='\x00'), max_size=10)
double_bits = st.one_of(st.floats(width=64).map(lambda x: int(np.float64(x).view(np.uint64))),
                        st.integers(0, 2**64 - 1))


def f64s(max_size: int = 6):
    return st.lists(double_bits, max_size=max_size).map(floats_from_bits)


stamps = st.tuples(st.integers(-(2**31), 2**31 - 1), st.integers(0, NS - 1))


@SETTINGS
@given(stamp=stamps, names=st.lists(text, max_size=6), frame_id=text, p=f64s(), v=f64s(), e=f64s())
def test_encode_random(stamp, names, frame_id, p, v, e):
    sec, nsec = stamp
    enc = JointStateCodec(names, frame_id).encode(sec * NS + nsec, p, v, e)
    ref = ref_joint_state(sec, nsec, frame_id, names, p, v, e)
    assert enc == bytes(ref.buf)
    assert_matches_rmw(ref, serialize_message(js_msg(sec, nsec, frame_id, names, p.tolist(), v.tolist(), e.tolist())))
    assert_js_equal(deserialize_message(enc, JointState), sec, nsec, frame_id, names, p, v, e)


# ------------------------------------------------------------------------------------ JointState decode
def check_decode_js(data: bytes, sec, nsec, names, p, v, e) -> None:
    stamp_ns, n, pos, vel, eff = decode_joint_state(data)
    assert stamp_ns == sec * NS + nsec and n == list(names)
    for got, want in ((pos, p), (vel, v), (eff, e)):
        assert_bits(got, want)
        assert got.flags.writeable


@SETTINGS
@given(stamp=st.tuples(st.integers(-(2**31), 2**31 - 1), st.integers(0, 2**32 - 1)),
       names=st.lists(text, max_size=6), frame_id=text, p=f64s(), v=f64s(), e=f64s())
def test_decode_joint_state_random(stamp, names, frame_id, p, v, e):
    sec, nsec = stamp
    rmw = serialize_message(js_msg(sec, nsec, frame_id, names, p.tolist(), v.tolist(), e.tolist()))
    check_decode_js(rmw, sec, nsec, names, p, v, e)                       # with rclpy's junk tail
    exact = bytes(ref_joint_state(sec, nsec, frame_id, names, p, v, e).buf)
    check_decode_js(exact, sec, nsec, names, p, v, e)                     # exact length
    check_decode_js(bytearray(exact), sec, nsec, names, p, v, e)
    check_decode_js(memoryview(exact), sec, nsec, names, p, v, e)


def test_decode_joint_state_alternating_names_and_cases():
    """The names-prefix cache never leaks between messages with other names or frame_id."""
    msgs = [(stamp_ns // NS, stamp_ns % NS, '', names, *(np.asarray(x, np.float64) for x in (p, v, e)))
            for stamp_ns, names, p, v, e in ENCODE_CASES]
    msgs.append((1, 2, 'frame', ['q1', 'q2', 'q3'], np.ones(3), np.ones(3), np.ones(3)))
    for _ in range(2):
        for sec, nsec, frame_id, names, p, v, e in msgs + msgs[::-1]:
            data = serialize_message(js_msg(sec, nsec, frame_id, names, p.tolist(), v.tolist(), e.tolist()))
            check_decode_js(data, sec, nsec, names, p, v, e)
            check_decode_js(JointStateCodec(names, frame_id).encode(sec * NS + nsec, p, v, e),
                            sec, nsec, names, p, v, e)


def test_decode_joint_state_truncated_and_garbage():
    names = ['q1', 'q2', 'q3']
    for p, v, e in (([1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]), ([], [], [1.0, 2.0, 3.0]), ([], [], [])):
        data = JointStateCodec(names, 'f').encode(123, p, v, e)
        decode_joint_state(data)                                            # warm the cache on these names
        for k in range(len(data)):
            with pytest.raises(ValueError):
                decode_joint_state(data[:k])
        decode_joint_state(data + b'\x00' * 5)                              # a tail is ignored
    good = JointStateCodec(names).encode(0, [1.0] * 3, [], [])
    with pytest.raises(ValueError, match='big-endian'):
        decode_joint_state(b'\x00\x00' + good[2:])
    with pytest.raises(ValueError, match='encapsulation'):
        decode_joint_state(b'\x00\x07' + good[2:])                          # XCDR2
    with pytest.raises(ValueError):
        decode_joint_state(b'')
    bad_len = bytearray(good)
    bad_len[12:16] = struct.pack('<I', 2**32 - 1)                           # frame_id length
    with pytest.raises(ValueError, match='truncated'):
        decode_joint_state(bytes(bad_len))
    no_nul = bytearray(good)
    no_nul[16] = ord('x')                                                   # frame_id '' without its NUL
    with pytest.raises(ValueError, match='NUL'):
        decode_joint_state(bytes(no_nul))
    many = bytearray(good)
    many[20:24] = struct.pack('<I', 10**9)                                  # number of names
    with pytest.raises(ValueError, match='truncated'):
        decode_joint_state(bytes(many))
    utf = bytearray(JointStateCodec(['ab']).encode(0, [], [], []))
    utf[28] = 0xFF
    with pytest.raises(ValueError, match='UTF-8'):
        decode_joint_state(bytes(utf))


# ------------------------------------------------------------------------------------ many JointStates
@st.composite
def joint_state_streams(draw):
    """Messages of one stream: a few frame_ids and names, every field either empty or n long, rclpy's bytes
    (junk tail, uninitialised padding) or the exact ones."""
    n = draw(st.integers(0, 4))
    names = draw(st.lists(text, min_size=n, max_size=n))
    msgs = []
    for _ in range(draw(st.integers(1, 8))):
        sec, nsec = draw(stamps)
        frame_id = draw(st.sampled_from(['', 'f', 'frame']))
        p, v, e = (draw(st.sampled_from([0, n])) for _ in range(3))
        p, v, e = (draw(st.lists(double_bits, min_size=m, max_size=m).map(floats_from_bits)) for m in (p, v, e))
        exact = bytes(ref_joint_state(sec, nsec, frame_id, names, p, v, e).buf)
        data = draw(st.sampled_from([exact, serialize_message(js_msg(sec, nsec, frame_id, names, p.tolist(),
                                                                               v.tolist(), e.tolist()))]))
        msgs.append((data, sec * NS + nsec, (p, v, e)))
    return msgs


@SETTINGS
@given(joint_state_streams())
def test_decode_joint_states_equals_one_by_one(stream):
    """Stamps exact, each field as the message has it (NaN where it is empty), whichever path a message takes;
    a field of another non-zero length than the first message's is refused."""
    widths = [len(a) for a in stream[0][2]]
    if any(len(a) not in (0, w) for _, _, fields in stream for a, w in zip(fields, widths)):
        with pytest.raises(ValueError, match='the first message has'):
            wire.decode_joint_states([d for d, _, _ in stream])
        return
    stamps_, *arrays = wire.decode_joint_states([d for d, _, _ in stream])
    assert stamps_.dtype == np.int64 and stamps_.tolist() == [t for _, t, _ in stream]
    for f, got in enumerate(arrays):
        want = np.full((len(stream), widths[f]), np.nan)
        for i, (_, _, fields) in enumerate(stream):
            if len(fields[f]):
                want[i] = fields[f]
        assert_bits(got, want)


def test_decode_joint_states_slices_equal_layouts_at_once(monkeypatch):
    codec = JointStateCodec(['q1', 'q2', 'q3'])
    msgs = [codec.encode(k * 100_000, [k, -k, 0.5], [1.0, 2.0, k], [np.nan, -0.0, k / 3]) for k in range(1000)]
    monkeypatch.setattr(wire, 'decode_joint_state', lambda data: pytest.fail('decoded one by one'))
    stamps_, pos, vel, eff = wire.decode_joint_states(msgs)
    assert stamps_.tolist() == [k * 100_000 for k in range(1000)]
    assert_bits(pos, [[k, -k, 0.5] for k in range(1000)])
    assert_bits(eff[:, 2], np.arange(1000) / 3)
    assert np.isnan(eff[:, 0]).all() and vel.shape == (1000, 3)
    empty = wire.decode_joint_states([])
    assert empty[0].shape == (0,) and all(a.shape == (0, 0) for a in empty[1:])


# ------------------------------------------------------------------------------------ stamps and strings
@SETTINGS
@given(stamp=st.tuples(st.integers(-(2**31), 2**31 - 1), st.integers(0, 2**32 - 1)))
def test_stamp_of_every_stamped_type(stamp):
    from builtin_interfaces.msg import Time
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import Header

    sec, nsec = stamp
    t = Time(sec=sec, nanosec=nsec)
    msgs = {'rosgraph_msgs/msg/Clock': Clock(clock=t), 'std_msgs/msg/Header': Header(stamp=t, frame_id='x'),
            'builtin_interfaces/msg/Time': t,
            'sensor_msgs/msg/JointState': js_msg(sec, nsec, 'f', ['a'], [1.0], [], []),
            'trajectory_msgs/msg/JointTrajectory': jt_msg(sec, nsec, '', ['a'], [([1.0], [], [], [], (0, 1))]),
            'diagnostic_msgs/msg/DiagnosticArray': diagnostic_msg(sec, nsec, 'f', [wire.DiagnosticStatus(1, 'x')])}
    assert set(msgs) == wire.STAMPED_TYPES
    for msg in msgs.values():
        assert wire.stamp_ns(serialize_message(msg)) == sec * NS + nsec


def test_stamp_refuses_what_is_not_little_endian_cdr():
    with pytest.raises(ValueError, match='big-endian'):
        wire.stamp_ns(b'\x00\x00\x00\x00' + (3).to_bytes(4, 'big') + (250).to_bytes(4, 'big'))
    with pytest.raises(ValueError, match='truncated'):
        wire.stamp_ns(b'\x00\x01\x00\x00\x01')


@SETTINGS
@given(text=st.text(st.characters(blacklist_categories=('Cs',), blacklist_characters='\x00'), max_size=200))
def test_decode_string_equals_rclpy(text):
    from std_msgs.msg import String

    data = serialize_message(String(data=text))
    assert wire.decode_string(data) == text
    for k in range(min(len(data), 8 + len(text.encode('utf-8')))):
        with pytest.raises(ValueError):
            wire.decode_string(data[:k])


# ------------------------------------------------------------------------------------ JointTrajectory
def random_points(rng, n_points, n, counts=None, effort=0):
    c = counts or (n, n, n)
    return [(rng.normal(size=c[0]), rng.normal(size=c[1]), rng.normal(size=c[2]), rng.normal(size=effort),
             (int(rng.integers(-(2**31), 2**31)), int(rng.integers(0, 2**32)))) for _ in range(n_points)]


def check_decode_jt(data: bytes, sec, nsec, names, points) -> None:
    stamp_ns, n, pos, vel, acc, times = decode_joint_trajectory(data)
    assert stamp_ns == sec * NS + nsec and n == list(names)
    assert times.dtype == np.int64 and times.tolist() == [ts * NS + tn for *_, (ts, tn) in points]
    for f, got in enumerate((pos, vel, acc)):
        want = (np.array([p[f] for p in points], dtype=np.float64).reshape(len(points), -1) if points
                else np.empty((0, len(names))))
        assert_bits(got, want)
        assert got.flags.writeable


@pytest.mark.parametrize('n_points', [1, 2, 3, 4, 5, 500])
@pytest.mark.parametrize('names', [['q1', 'q2', 'q3'], ['j1', 'j2', 'j3', 'j4']])
def test_decode_trajectory_chunks(n_points, names):
    rng = np.random.default_rng(n_points * 10 + len(names))
    points = random_points(rng, n_points, len(names))
    points[0] = (SPECIAL[:len(names)], SNAN.tolist() + [np.nan] * (len(names) - 3), -SPECIAL[-len(names):],
                 [], points[0][4])
    sec, nsec = 2**31 - 1, 999_999_999
    msg = jt_msg(sec, nsec, '', names, points)
    rmw = serialize_message(msg)
    ref = ref_trajectory(sec, nsec, '', names, points)
    assert_matches_rmw(ref, rmw)
    check_decode_jt(rmw, sec, nsec, names, points)
    check_decode_jt(bytes(ref.buf), sec, nsec, names, points)


def test_decode_trajectory_uses_the_fast_path_for_equal_lengths(monkeypatch):
    def no_walk(*a):
        raise AssertionError('point-by-point walk used')
    monkeypatch.setattr(wire, '_trajectory_slow', no_walk)
    rng = np.random.default_rng(1)
    for n_points, counts, effort in ((500, None, 0), (7, (3, 0, 0), 2), (6, (0, 1, 2), 3), (9, (4, 4, 0), 1)):
        points = random_points(rng, n_points, 3, counts, effort)
        check_decode_jt(serialize_message(jt_msg(5, 6, 'map', ['a', 'b', 'c'], points)), 5, 6, ['a', 'b', 'c'],
                        points)


@st.composite
def trajectories(draw):
    n_points = draw(st.integers(0, 7))
    counts = [draw(st.integers(0, 5)) for _ in range(3)]
    ragged_effort = draw(st.booleans())
    d = draw(st.integers(0, 4))
    points = []
    for _ in range(n_points):
        seqs = [draw(st.lists(double_bits, min_size=m, max_size=m).map(floats_from_bits)) for m in counts]
        e = draw(f64s(4) if ragged_effort else st.lists(double_bits, min_size=d, max_size=d).map(floats_from_bits))
        points.append((*seqs, e, (draw(st.integers(-(2**31), 2**31 - 1)), draw(st.integers(0, 2**32 - 1)))))
    return draw(stamps), draw(text), draw(st.lists(text, max_size=5)), points


@SETTINGS
@given(trajectories())
def test_decode_trajectory_random(case):
    (sec, nsec), frame_id, names, points = case
    rmw = serialize_message(jt_msg(sec, nsec, frame_id, names, points))
    ref = ref_trajectory(sec, nsec, frame_id, names, points)
    assert_matches_rmw(ref, rmw)
    check_decode_jt(rmw, sec, nsec, names, points)
    check_decode_jt(bytes(ref.buf), sec, nsec, names, points)


def test_decode_trajectory_shapes_of_empty_fields():
    points = [([1.0, 2.0, 3.0], [], [], [], (0, 0))] * 4
    _, _, pos, vel, acc, _ = decode_joint_trajectory(serialize_message(jt_msg(0, 0, '', ['a', 'b', 'c'], points)))
    assert pos.shape == (4, 3) and vel.shape == (4, 0) and acc.shape == (4, 0)
    _, names, pos, vel, acc, times = decode_joint_trajectory(serialize_message(jt_msg(0, 0, '', ['a', 'b'], [])))
    assert names == ['a', 'b'] and pos.shape == vel.shape == acc.shape == (0, 2) and times.shape == (0,)


def test_decode_trajectory_ragged_raises():
    """A point with other lengths anywhere — first, inside a pair, the unpaired last one — is refused."""
    rng = np.random.default_rng(3)
    for n_points in (2, 3, 4, 5):
        for k in range(n_points):
            for f in range(3):
                points = random_points(rng, n_points, 3)
                seqs = list(points[k])
                seqs[f] = np.ones(2)
                points[k] = tuple(seqs)
                with pytest.raises(ValueError, match='differing'):
                    decode_joint_trajectory(serialize_message(jt_msg(0, 0, '', ['a', 'b', 'c'], points)))


def test_decode_trajectory_truncated_and_garbage():
    rng = np.random.default_rng(4)
    for n_points, counts, effort in ((3, None, 0), (3, (3, 0, 3), 1), (2, (0, 0, 0), 0), (1, (1, 2, 3), 0)):
        points = random_points(rng, n_points, 3, counts, effort)
        data = bytes(ref_trajectory(1, 2, 'world', ['a', 'b', 'c'], points).buf)
        check_decode_jt(data, 1, 2, ['a', 'b', 'c'], points)
        for k in range(len(data)):
            with pytest.raises(ValueError):
                decode_joint_trajectory(data[:k])
    points = random_points(rng, 500, 3)
    data = bytes(ref_trajectory(1, 2, '', ['a', 'b', 'c'], points).buf)
    for k in (len(data) - 1, len(data) - 8, len(data) - 9, len(data) - 100, len(data) // 2, 60, 40):
        with pytest.raises(ValueError):
            decode_joint_trajectory(data[:k])
    with pytest.raises(ValueError, match='big-endian'):
        decode_joint_trajectory(b'\x00\x00' + data[2:])
    huge = bytearray(data)
    off = 4 + 8 + 8 + 4 + 3 * 8                                       # len(points) after 'a', 'b', 'c'
    assert struct.unpack_from('<I', huge, off)[0] == 500
    huge[off:off + 4] = struct.pack('<I', 2**32 - 1)
    with pytest.raises(ValueError, match='truncated'):
        decode_joint_trajectory(bytes(huge))


@SETTINGS
@given(trajectories(), st.data())
def test_encode_trajectory_random(case, data):
    """encode_joint_trajectory writes the reference writer's bytes (rclpy's at every non-padding byte); rclpy reads
    it back field for field, and the decoder too. Points of one message have equal lengths (efforts included)."""
    (sec, nsec), frame_id, names, points = case
    if points and len({len(p[3]) for p in points}) > 1:
        points = [(*p[:3], p[3][:0], p[4]) for p in points]            # the encoder takes (P, m) arrays only
    points = [(*p[:4], (p[4][0], p[4][1] % NS)) for p in points]      # and integer ns: nanosec < 1e9
    counts = [len(points[0][f]) if points else data.draw(st.integers(0, 3)) for f in range(4)]
    arrays = [np.array([p[f] for p in points], dtype=np.float64).reshape(len(points), counts[f]) for f in range(4)]
    times = [ts * NS + tn for *_, (ts, tn) in points]
    enc = wire.encode_joint_trajectory(sec * NS + nsec, names, *arrays[:3], np.array(times, dtype=np.int64),
                                       arrays[3], frame_id)
    ref = ref_trajectory(sec, nsec, frame_id, names, points)
    assert enc == bytes(ref.buf)
    assert_matches_rmw(ref, serialize_message(jt_msg(sec, nsec, frame_id, names, points)))
    msg = deserialize_message(enc, JointTrajectory)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id) == (sec, nsec, frame_id)
    assert list(msg.joint_names) == names and len(msg.points) == len(points)
    for got, (p, v, a, e, (ts, tn)) in zip(msg.points, points):
        for field, want in ((got.positions, p), (got.velocities, v), (got.accelerations, a), (got.effort, e)):
            assert_bits(np.array(field, dtype=np.float64), want)
        assert (got.time_from_start.sec, got.time_from_start.nanosec) == (ts, tn)
    check_decode_jt(enc, sec, nsec, names, points)


def test_encode_trajectory_refuses_what_it_cannot_write():
    with pytest.raises(ValueError, match='positions'):
        wire.encode_joint_trajectory(0, ['a'], [1.0, 2.0])
    with pytest.raises(ValueError, match='velocities'):
        wire.encode_joint_trajectory(0, ['a'], [[1.0]], [[1.0], [2.0]])
    with pytest.raises(ValueError, match='time_from_start'):
        wire.encode_joint_trajectory(0, ['a'], [[1.0]], time_from_start_ns=[1, 2])
    with pytest.raises(ValueError, match='int32'):
        wire.encode_joint_trajectory(0, ['a'], [[1.0]], time_from_start_ns=[2**31 * NS])
    with pytest.raises(ValueError, match='int32'):
        wire.encode_joint_trajectory(2**31 * NS, ['a'], [[1.0]])


@SETTINGS
@given(stamp=stamps)
def test_encode_clock_equals_rclpy(stamp):
    from rosgraph_msgs.msg import Clock
    from builtin_interfaces.msg import Time

    sec, nsec = stamp
    enc = wire.encode_clock(sec * NS + nsec)
    assert enc == serialize_message(Clock(clock=Time(sec=sec, nanosec=nsec)))   # no padding: exactly equal
    assert wire.decode('rosgraph_msgs/msg/Clock', enc) == sec * NS + nsec


@SETTINGS
@given(text=st.text(st.characters(blacklist_categories=('Cs',), blacklist_characters='\x00'), max_size=200))
def test_encode_string_equals_rclpy(text):
    from std_msgs.msg import String

    enc = wire.encode_string(text)
    ref = Ref()
    ref.string(text)
    assert enc == bytes(ref.buf)
    assert_matches_rmw(ref, serialize_message(String(data=text)))
    assert deserialize_message(enc, String).data == text == wire.decode_string(enc)
    with pytest.raises(ValueError, match='NUL'):
        wire.encode_string(text + '\x00')


statuses = st.lists(st.builds(wire.DiagnosticStatus, st.integers(0, 255), text, text, text,
                              st.lists(st.tuples(text, text), max_size=3).map(tuple)), max_size=4)


def ref_diagnostics(sec, nsec, frame_id, status) -> Ref:
    r = Ref()
    r.time(sec, nsec)
    r.string(frame_id)
    r.u32(len(status))
    for s in status:
        r.octet(s.level)
        for t in (s.name, s.message, s.hardware_id):
            r.string(t)
        r.u32(len(s.values))
        for key, value in s.values:
            r.string(key)
            r.string(value)
    return r


def diagnostic_msg(sec, nsec, frame_id, status):
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

    m = DiagnosticArray(status=[DiagnosticStatus(level=bytes([s.level]), name=s.name, message=s.message,
                                                 hardware_id=s.hardware_id,
                                                 values=[KeyValue(key=k, value=v) for k, v in s.values])
                                for s in status])
    m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id = sec, nsec, frame_id
    return m


@SETTINGS
@given(stamp=stamps, frame_id=text, status=statuses)
def test_diagnostics_both_ways_equal_rclpy(stamp, frame_id, status):
    from diagnostic_msgs.msg import DiagnosticArray

    sec, nsec = stamp
    enc = wire.encode_diagnostics(sec * NS + nsec, status, frame_id)
    ref = ref_diagnostics(sec, nsec, frame_id, status)
    assert enc == bytes(ref.buf)
    rmw = serialize_message(diagnostic_msg(sec, nsec, frame_id, status))
    assert_matches_rmw(ref, rmw)
    want = wire.Diagnostics(sec * NS + nsec, frame_id, list(status))
    assert wire.decode_diagnostics(enc) == wire.decode_diagnostics(rmw) == want
    assert wire.decode('diagnostic_msgs/msg/DiagnosticArray', enc) == want
    back = deserialize_message(enc, DiagnosticArray)
    assert [(s.level[0], s.name, s.message, s.hardware_id, tuple((kv.key, kv.value) for kv in s.values))
            for s in back.status] == [tuple(s) for s in status]
    for k in range(len(enc)):
        with pytest.raises(ValueError):
            wire.decode_diagnostics(enc[:k])


def test_a_codec_for_every_type_the_graph_publishes_or_records():
    assert set(wire.DECODERS) == set(topics.TYPES.values())
    assert {t for t in topics.TYPES.values() if t != 'std_msgs/msg/String'} <= wire.STAMPED_TYPES
    with pytest.raises(ValueError, match='level'):
        wire.encode_diagnostics(0, [wire.DiagnosticStatus(256, 'x')])


# ------------------------------------------------------------------------------------ over the middleware
def test_raw_publish_and_take_round_trip():
    """publish_raw(encode(...)) arrives as the typed message; typed messages taken raw decode exactly."""
    import rclpy

    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    try:
        node = rclpy.create_node('test_wire', context=ctx)
        js_pub = node.create_publisher(JointState, 'wire_js', 10)
        js_typed = node.create_subscription(JointState, 'wire_js', lambda m: None, 10)
        js_raw = node.create_subscription(JointState, 'wire_js', lambda m: None, 10, raw=True)
        jt_pub = node.create_publisher(JointTrajectory, 'wire_jt', 10)
        jt_raw = node.create_subscription(JointTrajectory, 'wire_jt', lambda m: None, 10, raw=True)

        def take(sub, cls, raw):
            deadline = time.monotonic() + 10.0
            while time.monotonic() < deadline:
                got = sub.handle.take_message(cls, raw)
                if got is not None:
                    return got[0]
                time.sleep(0.005)
            raise AssertionError('nothing arrived')

        deadline = time.monotonic() + 10.0
        while (js_pub.get_subscription_count() < 2 or jt_pub.get_subscription_count() < 1) \
                and time.monotonic() < deadline:
            time.sleep(0.02)
        names, q, v, u = ['q1', 'q2', 'q3'], np.array([0.1, -0.2, np.nan]), np.array([1.0, np.inf, -0.0]), SNAN
        data = JointStateCodec(names).encode(42 * NS + 7, q, v, u)
        js_pub.handle.publish_raw(data)
        assert_js_equal(take(js_typed, JointState, False), 42, 7, '', names, q, v, u)
        assert take(js_raw, JointState, True) == data                 # on the wire exactly our bytes
        js_pub.publish(js_msg(1, 2, 'x', names, [], [], u.tolist()))
        take(js_typed, JointState, False)
        check_decode_js(take(js_raw, JointState, True), 1, 2, names, [], [], u)
        points = random_points(np.random.default_rng(5), 500, 3)
        jt_pub.publish(jt_msg(3, 4, '', names, points))
        check_decode_jt(take(jt_raw, JointTrajectory, True), 3, 4, names, points)
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
