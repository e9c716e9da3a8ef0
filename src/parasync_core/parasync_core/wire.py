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

"""The graph's CDR, written once: what the nodes send and take, what the recorder and the export write to a bag,
what the analysis and every bag reader read.

Every message type the graph publishes or records (:data:`DECODERS`), both ways, without rclpy:
rosgraph_msgs/Clock (:func:`encode_clock`, :func:`stamp_ns`), sensor_msgs/JointState (:class:`JointStateCodec`,
:func:`decode_joint_state`, :func:`decode_joint_states` for a bag's stream), trajectory_msgs/JointTrajectory
(:func:`encode_joint_trajectory`, :func:`decode_joint_trajectory`), std_msgs/String (:func:`encode_string`,
:func:`decode_string`), diagnostic_msgs/DiagnosticArray (:func:`encode_diagnostics`, :func:`decode_diagnostics`)
and the header stamp of any stamped message (:func:`stamp_ns`).

The nodes publish bytes (``publisher.publish(bytes)`` is rclpy's ``publish_raw``) and take
``subscription.handle.take_message(cls, True)`` (raw bytes) instead of building rclpy message objects: a typed
JointState take costs ≈ 12 µs and a typed 500-point JointTrajectory several ms, while the functions here take a
few µs (JointState) and some tens of µs (500 × 3 trajectory chunk).

Format: XCDR1 ("plain CDR"), little-endian, encapsulation header ``00 01 00 00``. Every primitive is aligned to
its size (doubles to 8), counted from the byte *after* the 4-byte header — so in the whole buffer doubles lie at
offsets ≡ 4 (mod 8). A string is ``uint32 length-including-NUL`` + UTF-8 bytes + NUL; a sequence is
``uint32 count`` + elements; an *empty* double sequence is only its count (no alignment to 8 follows it), as
Fast CDR writes it. Padding bytes are written as zeros (rmw_fastrtps leaves them uninitialised).

Decoding accepts any valid little-endian message of the type and ignores trailing bytes
(``rclpy.serialization.serialize_message`` returns rmw_fastrtps's size *estimate*, which can exceed the data).
Big-endian (``00 00``) and other encapsulations (XCDR2, parameter lists) are refused with ValueError, as is
truncated or inconsistent input (rmw_fastrtps writes little-endian on every CPU ROS 2 supports). Pure Python +
numpy + struct; no ROS import.
"""
from __future__ import annotations

import struct
from collections.abc import Callable, Sequence
from typing import Any, NamedTuple

import numpy as np

__all__ = ['DECODERS', 'STAMPED_TYPES', 'DiagnosticStatus', 'Diagnostics', 'JointStateCodec', 'JointStateData',
           'Trajectory', 'decode', 'decode_diagnostics', 'decode_joint_state', 'decode_joint_states',
           'decode_joint_trajectory', 'decode_string', 'encode_clock', 'encode_diagnostics',
           'encode_joint_trajectory', 'encode_string', 'stamp_ns']

NS = 1_000_000_000
HEADER = b'\x00\x01\x00\x00'          # CDR_LE encapsulation, options 0
_BODY = 4                              # alignment origin: the byte after the encapsulation header
_U32 = struct.Struct('<I')
_STAMP = struct.Struct('<iI')          # builtin_interfaces/Time (and Duration): int32 sec, uint32 nanosec
_MIN_POINT = 4 * 4 + 8                 # a JointTrajectoryPoint with four empty sequences: 4 counts + Duration
#: Types whose serialized form starts with a Time (directly or as header.stamp): :func:`stamp_ns` reads it.
STAMPED_TYPES = frozenset({
    'rosgraph_msgs/msg/Clock', 'sensor_msgs/msg/JointState', 'trajectory_msgs/msg/JointTrajectory',
    'diagnostic_msgs/msg/DiagnosticArray', 'std_msgs/msg/Header', 'builtin_interfaces/msg/Time'})


# ---------------------------------------------------------------------------------------------- encoding
def _cdr_string(s: str, off: int) -> tuple[bytes, int]:
    """``s`` as a CDR string starting at buffer offset ``off`` (padding first); returns (bytes, new offset)."""
    raw = s.encode('utf-8')
    if b'\x00' in raw:
        raise ValueError(f'CDR strings cannot contain NUL: {s!r}')
    pad = -off % 4
    out = b'\x00' * pad + _U32.pack(len(raw) + 1) + raw + b'\x00'
    return out, off + len(out)


def _seq(x) -> Sequence[float]:
    return x.tolist() if isinstance(x, np.ndarray) else x


def _time(ns: int) -> bytes:
    """builtin_interfaces/Time (or Duration) of integer nanoseconds: divmod(ns, 1e9) as int32 sec, uint32
    nanosec; ValueError if the seconds do not fit an int32."""
    sec, nsec = divmod(int(ns), NS)
    if not -2**31 <= sec < 2**31:
        raise ValueError(f'time {ns} ns not encodable: {sec} s does not fit an int32')
    return _STAMP.pack(sec, nsec)


class _Out:
    """A growing XCDR1 buffer (header written) for the messages encoded field by field."""

    def __init__(self) -> None:
        self.buf = bytearray(HEADER)

    def u32(self, v: int) -> None:
        self.buf += b'\x00' * (-len(self.buf) % 4) + _U32.pack(v)

    def time(self, ns: int) -> None:
        self.buf += b'\x00' * (-len(self.buf) % 4) + _time(ns)

    def string(self, s: str) -> None:
        self.buf += _cdr_string(s, len(self.buf))[0]

    def strings(self, ss: Sequence[str]) -> None:
        self.u32(len(ss))
        for s in ss:
            self.string(s)

    def octet(self, v: int) -> None:
        self.buf.append(v)


def _names_block(frame_id: str, names: Sequence[str]) -> tuple[bytes, int]:
    """Bytes 12 … of a message starting ``std_msgs/Header header, string[] names`` after the stamp (frame_id, the
    names' count, the names; unpadded at the end), and the buffer offset after them."""
    prefix, off = _cdr_string(frame_id, _BODY + 8)
    prefix += b'\x00' * (-off % 4) + _U32.pack(len(names))
    off += -off % 4 + 4
    for s in names:
        b, off = _cdr_string(s, off)
        prefix += b
    return prefix, off


def encode_clock(stamp_ns: int) -> bytes:
    """Serialized rosgraph_msgs/Clock: builtin_interfaces/Time clock = divmod(stamp_ns, 1e9)."""
    return HEADER + _time(stamp_ns)


def encode_string(text: str) -> bytes:
    """Serialized std_msgs/String (ValueError for text containing NUL, which CDR strings cannot hold)."""
    return HEADER + _cdr_string(text, _BODY)[0]


class JointStateCodec:
    """Encoder of sensor_msgs/JointState with fixed joint names (and frame_id, '' by default).

    Layout (buffer offsets; header ``00 01 00 00`` at 0)::

        4   int32 stamp.sec, uint32 stamp.nanosec
        12  string frame_id, uint32 len(name), string name[i] ...     <- constant, precomputed
            pad to 4, uint32 len(position), [pad to 8, float64 position[...]]   (no pad to 8 if empty)
            ... the same for velocity, effort

    ``encode`` is one ``struct.Struct.pack`` (one cached Struct per combination of sequence lengths).
    """

    def __init__(self, names: Sequence[str], frame_id: str = '') -> None:
        self.names = list(names)
        self.frame_id = frame_id
        self.prefix, self._end = _names_block(frame_id, self.names)   # buffer bytes 12 … end of the names
        self._structs: dict[tuple[int, int, int], struct.Struct] = {}

    def _struct(self, key: tuple[int, int, int]) -> struct.Struct:
        start = self._end + -self._end % 4
        s = self._structs[key] = struct.Struct(f'<4siI{len(self.prefix)}s{start - self._end}x'
                                               + _seqs_format(start, key))
        return s

    def encode(self, stamp_ns: int, position: Sequence[float] | np.ndarray = (),
               velocity: Sequence[float] | np.ndarray = (), effort: Sequence[float] | np.ndarray = ()) -> bytes:
        """Serialized JointState (header.stamp = divmod(stamp_ns, 1e9), as :func:`_time`).

        Sequences may have any length (0 for a missing field, e.g. the controller's effort-only command).
        Raises ValueError if the stamp's seconds do not fit an int32 or a value is not a float.
        """
        p, v, e = _seq(position), _seq(velocity), _seq(effort)
        key = (len(p), len(v), len(e))
        st = self._structs.get(key) or self._struct(key)
        sec, nsec = divmod(stamp_ns, NS)
        try:
            return st.pack(HEADER, sec, nsec, self.prefix, key[0], *p, key[1], *v, key[2], *e)
        except struct.error as exc:
            raise ValueError(f'JointState not encodable (stamp {stamp_ns} ns, lengths {key}): {exc}') from None


def _seqs_layout(start: int, counts: Sequence[int]) -> tuple[list[int], list[int], int]:
    """Count offsets, first-double offsets and end of consecutive float64 sequences of ``counts`` elements at
    buffer offset ``start`` (4-aligned): pure arithmetic, nothing read."""
    pos, cnt, dat = start, [], []
    for m in counts:
        cnt.append(pos)
        pos += 4
        if m:
            pos += (pos - _BODY) & 4
        dat.append(pos)
        pos += 8 * m
    return cnt, dat, pos


def _seqs_format(start: int, counts: Sequence[int]) -> str:
    """struct format (no byte order) of those sequences: per sequence its count, padding and doubles."""
    cnt, dat, _ = _seqs_layout(start, counts)
    return ''.join(f'I{d - c - 4}x{m}d' for c, d, m in zip(cnt, dat, counts))


def _as_rows(a, n: int, what: str) -> np.ndarray:
    """``a`` as an (n, m) float64 array (None or empty: m = 0)."""
    if a is None or (np.size(a) == 0 and np.ndim(a) < 2):
        return np.empty((n, 0))
    a = np.asarray(a, dtype=np.float64)
    if a.ndim != 2 or len(a) != n:
        raise ValueError(f'JointTrajectory {what} must be ({n}, m), got shape {a.shape}')
    return a


def encode_joint_trajectory(stamp_ns: int, names: Sequence[str], positions, velocities=None, accelerations=None,
                            time_from_start_ns=None, efforts=None, frame_id: str = '') -> bytes:
    """Serialized trajectory_msgs/JointTrajectory (layout: :func:`decode_joint_trajectory`).

    ``positions`` (P, m) float64 gives the number of points; ``velocities``, ``accelerations``, ``efforts`` are
    (P, m_i) or None (empty in every point), ``time_from_start_ns`` (P,) integer ns (None: all 0). One cached
    Struct per point layout (two alternate: a point's phase mod 8 flips with its length).
    """
    pos = np.asarray(positions, dtype=np.float64)
    if pos.ndim != 2:
        raise ValueError(f'JointTrajectory positions must be (P, m), got shape {pos.shape}')
    P = len(pos)
    fields = [pos] + [_as_rows(a, P, w) for a, w in ((velocities, 'velocities'), (accelerations, 'accelerations'),
                                                     (efforts, 'efforts'))]
    times = np.zeros(P, dtype=np.int64) if time_from_start_ns is None else np.asarray(time_from_start_ns)
    if times.shape != (P,):
        raise ValueError(f'JointTrajectory time_from_start_ns must be ({P},), got shape {times.shape}')
    counts = tuple(f.shape[1] for f in fields)
    prefix, off = _names_block(frame_id, names)
    off += -off % 4
    head = HEADER + _time(stamp_ns) + prefix + b'\x00' * (off - len(prefix) - 12) + _U32.pack(P)
    return head + _points(off + 4, counts, np.hstack(fields), _durations(times))


def _durations(ns: np.ndarray) -> np.ndarray:
    """(P, 8) bytes of builtin_interfaces/Duration per integer-ns value (as :func:`_time`)."""
    sec, nsec = np.divmod(ns.astype(np.int64), NS)
    if sec.size and not (-2**31 <= sec.min() and sec.max() < 2**31):
        raise ValueError('time_from_start not encodable: seconds do not fit an int32')
    out = np.empty((len(ns), 2), dtype='<u4')
    out[:, 0] = sec.astype('<i4').view('<u4')
    out[:, 1] = nsec
    return out.view(np.uint8)


def _points(start: int, counts: tuple[int, ...], values: np.ndarray, durations: np.ndarray) -> bytes:
    """The JointTrajectoryPoints from buffer offset ``start`` (4-aligned), every one with ``counts``: each point's
    layout depends only on its offset mod 8 (:func:`_seqs_layout`), so the bytes of counts, doubles ``values``
    (P, Σ counts) and ``durations`` (P, 8) are scattered to their positions phase by phase."""
    P = len(values)
    offs, phases, rel = np.empty(P, dtype=np.int64), np.empty(P, dtype=np.int64), {}
    off = start
    for k in range(P):
        ph = off % 8
        if ph not in rel:
            cnt, dat, end = _seqs_layout(off, counts)
            rel[ph] = (np.concatenate([np.arange(c, c + 4) for c in cnt]) - off,
                       np.concatenate([np.arange(d, d + 8 * m) for d, m in zip(dat, counts)]).astype(np.int64) - off,
                       np.arange(end, end + 8) - off, end + 8 - off)
        offs[k], phases[k] = off - start, ph
        off += rel[ph][3]
    buf = np.zeros(off - start, dtype=np.uint8)
    count_bytes = np.frombuffer(struct.pack(f'<{len(counts)}I', *counts), dtype=np.uint8)
    double_bytes = np.ascontiguousarray(values, dtype='<f8').view(np.uint8).reshape(P, 8 * sum(counts))
    for ph, (c, d, t, _) in rel.items():
        rows = np.flatnonzero(phases == ph)
        base = offs[rows][:, None]
        buf[base + c] = count_bytes
        buf[base + d] = double_bytes[rows]
        buf[base + t] = durations[rows]
    return buf.tobytes()


class DiagnosticStatus(NamedTuple):
    """diagnostic_msgs/DiagnosticStatus: level (OK 0, WARN 1, ERROR 2, STALE 3), texts, key-value pairs."""

    level: int
    name: str
    message: str = ''
    hardware_id: str = ''
    values: tuple[tuple[str, str], ...] = ()


class Diagnostics(NamedTuple):
    """A decoded diagnostic_msgs/DiagnosticArray: header stamp [ns], frame_id, statuses."""

    stamp_ns: int
    frame_id: str
    status: list[DiagnosticStatus]


def encode_diagnostics(stamp_ns: int, status: Sequence[DiagnosticStatus], frame_id: str = '') -> bytes:
    """Serialized diagnostic_msgs/DiagnosticArray: Header, then per status byte level, strings name, message,
    hardware_id and KeyValue[] values (string key, string value)."""
    out = _Out()
    out.time(stamp_ns)
    out.string(frame_id)
    out.u32(len(status))
    for s in status:
        if not 0 <= s.level < 256:
            raise ValueError(f'diagnostic level must be a byte, got {s.level}')
        out.octet(s.level)
        for text in (s.name, s.message, s.hardware_id):
            out.string(text)
        out.u32(len(s.values))
        for key, value in s.values:
            out.string(key)
            out.string(value)
    return bytes(out.buf)


# ---------------------------------------------------------------------------------------------- decoding
def _bytes(data, need: int = 12) -> bytes:
    """``data`` as bytes, checked for the little-endian XCDR1 header and at least ``need`` bytes (by default
    header and stamp)."""
    if not isinstance(data, bytes):
        data = bytes(data)
    if len(data) < need:
        raise ValueError(f'CDR message truncated: {len(data)} bytes, fewer than the {need} of its first fields')
    if data[0] != 0 or data[1] != 1:
        kind = 'big-endian CDR is not supported' if data[:2] == b'\x00\x00' else 'unsupported encapsulation'
        raise ValueError(f'{kind} (header {data[:4].hex(" ")}); expected little-endian XCDR1 00 01 00 00')
    return data


def _short(what: str, need: int, have: int) -> ValueError:
    return ValueError(f'CDR message truncated or corrupt: {what} needs byte {need}, message has {have}')


def _u32(data: bytes, pos: int, what: str) -> tuple[int, int]:
    """uint32 at the next 4-aligned offset; returns (value, offset after it)."""
    pos = (pos + 3) & ~3
    if pos + 4 > len(data):
        raise _short(what, pos + 4, len(data))
    return _U32.unpack_from(data, pos)[0], pos + 4


def _string(data: bytes, pos: int, what: str) -> tuple[str, int]:
    ln, pos = _u32(data, pos, what)
    if ln == 0:                                     # not written by Fast CDR, but read by it as ''
        return '', pos
    stop = pos + ln
    if stop > len(data):
        raise _short(what, stop, len(data))
    if data[stop - 1] != 0:
        raise ValueError(f'CDR message corrupt: {what} is not NUL-terminated (offset {pos})')
    try:
        return data[pos:stop - 1].decode('utf-8'), stop
    except UnicodeDecodeError as exc:
        raise ValueError(f'CDR message corrupt: {what} is not UTF-8 ({exc})') from None


def _header_and_names(data: bytes, what: str) -> tuple[int, str, list[str], int]:
    """stamp_ns, frame_id, names and the offset after the names (std_msgs/Header + string[])."""
    sec, nsec = _STAMP.unpack_from(data, 4)
    frame_id, pos = _string(data, 12, 'header.frame_id')
    names, pos = _strings(data, pos, what)
    return sec * NS + nsec, frame_id, names, pos


def _strings(data: bytes, pos: int, what: str, n: int | None = None) -> tuple[list[str], int]:
    """``n`` strings from ``pos`` (None: a string[] sequence, its count first); returns them and the offset after."""
    if n is None:
        n, pos = _u32(data, pos, f'len({what})')
        if 4 * n > len(data) - pos:
            raise _short(f'{n} {what}', pos + 4 * n, len(data))
    out = []
    for i in range(n):
        s, pos = _string(data, pos, f'{what}[{i}]')
        out.append(s)
    return out, pos


def stamp_ns(data: bytes) -> int:
    """sec · 1e9 + nanosec of the Time a message of :data:`STAMPED_TYPES` starts with."""
    sec, nsec = _STAMP.unpack_from(_bytes(data), 4)
    return sec * NS + nsec


def decode_string(data: bytes) -> str:
    """The text of a serialized std_msgs/String."""
    return _string(_bytes(data, 8), 4, 'data')[0]


_JS_FIELDS = ('position', 'velocity', 'effort')


def _spans(data: bytes, pos: int) -> list[tuple[int, int]]:
    """(offset of the first double, count) of a JointState's position, velocity and effort, read from the offset
    after its names."""
    spans = []
    end = len(data)
    for what in _JS_FIELDS:
        pos = (pos + 3) & ~3
        if pos + 4 > end:
            raise _short(f'len({what})', pos + 4, end)
        m = _U32.unpack_from(data, pos)[0]
        pos += 4
        if m:
            pos += (pos - _BODY) & 4                # pos is 4-aligned: pad 4 unless already 8-aligned
        spans.append((pos, m))
        pos += 8 * m
        if pos > end:
            raise _short(f'{m} {what}', pos, end)
    return spans


_js_cache: tuple[bytes, tuple[str, ...], int] | None = None   # (buffer bytes 12…names end, names, end)


class JointStateData(NamedTuple):
    """A decoded sensor_msgs/JointState: header stamp [ns], names, float64 position, velocity, effort."""

    stamp_ns: int
    names: list[str]
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


def decode_joint_state(data: bytes) -> JointStateData:
    """The :class:`JointStateData` (stamp_ns, names, position, velocity, effort) of a serialized
    sensor_msgs/JointState.

    Layout: see ``JointStateCodec``. Any frame_id (dropped), names and sequence lengths; the arrays are
    fresh writable float64 copies (length 0 for an empty field). The bytes from frame_id to the end of the
    names of the last message are cached, so a stream with fixed names skips parsing the strings.
    Raises ValueError on truncated/corrupt input, big-endian or non-XCDR1 encapsulation.
    """
    global _js_cache
    data = _bytes(data)
    cache = _js_cache
    if cache is not None and data.startswith(cache[0], 12):
        _, names, pos = cache
        sec, nsec = _STAMP.unpack_from(data, 4)
        stamp_ns, names = sec * NS + nsec, list(names)
    else:
        stamp_ns, _, names, pos = _header_and_names(data, 'name')
        _js_cache = (data[12:pos], tuple(names), pos)
    p, v, e = [np.frombuffer(data, '<f8', m, off).copy() if m else np.empty(0) for off, m in _spans(data, pos)]
    return JointStateData(stamp_ns, names, p, v, e)


def decode_joint_states(msgs: Sequence[bytes]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Stamps [ns] (M,) and position, velocity, effort (M, n) of many serialized JointStates (a bag's stream).

    Every message of the first one's length whose other bytes (all but stamp and doubles) equal the first one's
    is sliced column-wise out of one (M, length) byte matrix; the rest are decoded one by one. n is the length
    of the first message's field; a field a message leaves empty is NaN there (e.g. the position of
    /joint_commands), one of another non-zero length is a ValueError.
    """
    M = len(msgs)
    if M == 0:
        return np.empty(0, dtype=np.int64), np.empty((0, 0)), np.empty((0, 0)), np.empty((0, 0))
    first = _bytes(msgs[0])
    spans = _spans(first, _header_and_names(first, 'name')[3])
    stamps = np.empty(M, dtype=np.int64)
    out = [np.full((M, m), np.nan) for _, m in spans]
    lengths = np.fromiter(map(len, msgs), dtype=np.int64, count=M)
    same = np.flatnonzero(lengths == len(first))
    raw = np.frombuffer(b''.join(msgs) if same.size == M else b''.join([msgs[i] for i in same]),
                        dtype=np.uint8).reshape(same.size, len(first))
    data = np.zeros(len(first), dtype=bool)
    data[4:12] = True
    for off, m in spans:
        data[off:off + 8 * m] = True
    fixed = ~data
    good = (raw[:, fixed] == raw[0, fixed]).all(axis=1)
    rows = same[good]
    raw = raw[good]
    stamps[rows] = (raw[:, 4:8].copy().view('<i4')[:, 0].astype(np.int64) * NS
                    + raw[:, 8:12].copy().view('<u4')[:, 0])
    for a, (off, m) in enumerate(spans):
        if m:
            out[a][rows] = raw[:, off:off + 8 * m].copy().view('<f8')
    ok = np.zeros(M, dtype=bool)
    ok[rows] = True
    for i in np.flatnonzero(~ok):
        stamps[i], _, *values = decode_joint_state(msgs[i])
        for a, v in enumerate(values):
            if v.size == out[a].shape[1]:
                out[a][i] = v
            elif v.size:
                raise ValueError(f'message {i}: {v.size} {_JS_FIELDS[a]} values, the first message has '
                                 f'{out[a].shape[1]}')
    return stamps, out[0], out[1], out[2]


def _point_layout(start: int, counts: Sequence[int]) -> tuple[list[int], list[int], int]:
    """Count offsets, first-double offsets and end of a JointTrajectoryPoint at buffer offset ``start``
    (4-aligned) whose four sequences have ``counts`` elements (pure arithmetic, nothing read)."""
    cnt, dat, end = _seqs_layout(start, counts)
    return cnt, dat, end + 8                        # + builtin_interfaces/Duration time_from_start


class Trajectory(NamedTuple):
    """A decoded JointTrajectory: header stamp, joint names, per point (P, m) float64 arrays and
    time_from_start [ns] (P,) int64."""

    stamp_ns: int
    names: list[str]
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    time_from_start: np.ndarray


def _duration(data: bytes, off: int) -> int:
    sec, nsec = _STAMP.unpack_from(data, off)
    return sec * NS + nsec


def _ragged(what: str, lengths) -> ValueError:
    return ValueError(f'JointTrajectory points have differing numbers of {what} '
                      f'({sorted(set(lengths))}); only equal lengths are supported')


def _trajectory_slow(data: bytes, start: int, n_points: int) -> list[np.ndarray]:
    """Point-by-point walk (for points whose lengths differ): positions, velocities, accelerations,
    time_from_start. Efforts may differ between points; the other three may not."""
    dat = np.empty((n_points, 3), dtype=np.int64)
    lens = np.empty((n_points, 3), dtype=np.int64)
    times = np.empty(n_points, dtype=np.int64)
    pos = start
    fields = ('positions', 'velocities', 'accelerations', 'effort')
    for k in range(n_points):
        for f, name in enumerate(fields):
            m, pos = _u32(data, pos, f'len(points[{k}].{name})')
            if m:
                pos += (pos - _BODY) & 4
            if f < 3:
                dat[k, f], lens[k, f] = pos, m
            pos += 8 * m
            if pos > len(data):
                raise _short(f'{m} points[{k}].{name}', pos, len(data))
        if pos + 8 > len(data):
            raise _short(f'points[{k}].time_from_start', pos + 8, len(data))
        times[k] = _duration(data, pos)
        pos += 8
    out = []
    f64 = np.frombuffer(data, '<f8', (len(data) - _BODY) // 8, _BODY)
    for f in range(3):
        if (lens[:, f] != lens[0, f]).any():
            raise _ragged(fields[f], lens[:, f].tolist())
        m = int(lens[0, f])
        out.append(f64[((dat[:, f] - _BODY) >> 3)[:, None] + np.arange(m)] if m else np.empty((n_points, 0)))
    return out + [times]


def _trajectory_uniform(data: bytes, start: int, n_points: int, counts: list[int]) -> list[np.ndarray] | None:
    """Positions, velocities, accelerations, time_from_start if every point has the first point's ``counts``,
    else None.

    A point's layout depends only on its phase (buffer offset mod 8: 0 or 4) and the phase of point k + 1
    is a function of that of point k, so from point 1 on the phases repeat with a period of two points
    (p1, p2, p1, p2, …; constant if p2 = p1) and a pair of points spans a fixed D ≡ 0 (mod 8) bytes. The
    pairs are then a 2-D uint32 / float64 view of shape (pairs, D / 4 or D / 8) of the buffer, and each
    field one column gather from it; point 0 and an unpaired last point are read on their own.
    """
    lay0 = _point_layout(start, counts)
    lay1 = _point_layout(lay0[2], counts)
    lay2 = _point_layout(lay1[2], counts)
    end0, pair = lay0[2], lay2[2] - lay0[2]
    n_pairs, rest = divmod(n_points - 1, 2)
    tail = end0 + n_pairs * pair                            # offset of the unpaired last point (if any)
    if tail + rest * (lay1[2] - end0) > len(data):
        return None                                         # not uniform, or truncated: the slow walk says
    cnt = np.array(counts, dtype=np.uint32)
    times = np.empty(n_points, dtype=np.int64)
    times[0] = _duration(data, end0 - 8)
    if n_pairs:
        v = np.frombuffer(data, '<u4', n_pairs * pair // 4, end0).reshape(n_pairs, pair // 4)
        cols = [(c - end0) >> 2 for c in lay1[0] + lay2[0]]
        if not (v[:, cols] == np.concatenate((cnt, cnt))).all():
            return None
        for j, end in enumerate((lay1[2], lay2[2])):
            c = (end - 8 - end0) >> 2
            times[1 + j:1 + 2 * n_pairs:2] = v[:, c].view(np.int32).astype(np.int64) * NS + v[:, c + 1]
    if rest:
        if tuple(_U32.unpack_from(data, c - end0 + tail)[0] for c in lay1[0]) != tuple(counts):
            return None
        times[-1] = _duration(data, lay1[2] - 8 - end0 + tail)
    o = end0 - ((end0 - _BODY) & 4)                         # doubles lie at offsets ≡ 4 (mod 8)
    f = np.frombuffer(data, '<f8', n_pairs * pair // 8, o).reshape(n_pairs, pair // 8) if n_pairs else None
    out = []
    for i in range(3):
        m = counts[i]
        a = np.empty((n_points, m))
        if m:
            a[0] = np.frombuffer(data, '<f8', m, lay0[1][i])
            if n_pairs:
                c1, c2 = (lay1[1][i] - o) >> 3, (lay2[1][i] - o) >> 3
                cols = np.concatenate((np.arange(c1, c1 + m), np.arange(c2, c2 + m)))
                np.take(f, cols, axis=1, out=a[1:1 + 2 * n_pairs].reshape(n_pairs, 2 * m), mode='clip')
            if rest:
                a[-1] = np.frombuffer(data, '<f8', m, lay1[1][i] - end0 + tail)
        out.append(a)
    return out + [times]


def decode_joint_trajectory(data: bytes) -> Trajectory:
    """The :class:`Trajectory` of a serialized JointTrajectory.

    Layout: Header (Time stamp, string frame_id), string[] joint_names, uint32 len(points), then per point
    four float64 sequences positions, velocities, accelerations, effort (each: pad to 4, uint32 count,
    [pad to 8, doubles]) and Duration time_from_start (int32 sec, uint32 nanosec). frame_id and effort are
    checked for bounds and dropped.

    The arrays are float64 of shape (P, m) with m the field's length (m = 0 for empty velocities etc.;
    (0, len(joint_names)) each when there are no points). All points must have the same number of
    positions, of velocities and of accelerations (ValueError otherwise); efforts may differ.

    Fast path (equal lengths, as the project always sends): offsets by integer arithmetic, every point's
    counts checked and the doubles gathered through 2-D numpy views (see ``_trajectory_uniform``);
    otherwise a point-by-point walk.
    Raises ValueError on truncated/corrupt input, big-endian or non-XCDR1 encapsulation.
    """
    data = _bytes(data)
    stamp_ns, _, names, pos = _header_and_names(data, 'joint_names')
    n_points, pos = _u32(data, pos, 'len(points)')
    if n_points == 0:
        z = np.empty((0, len(names)))
        return Trajectory(stamp_ns, names, z, z.copy(), z.copy(), np.empty(0, dtype=np.int64))
    if n_points * _MIN_POINT > len(data) - pos:
        raise _short(f'{n_points} points', pos + n_points * _MIN_POINT, len(data))
    start = pos
    counts = []                                     # the first point's, read in order
    for name in ('positions', 'velocities', 'accelerations', 'effort'):
        m, pos = _u32(data, pos, f'len(points[0].{name})')
        counts.append(m)
        pos += ((pos - _BODY) & 4 if m else 0) + 8 * m
    out = _trajectory_uniform(data, start, n_points, counts)
    if out is None:
        out = _trajectory_slow(data, start, n_points)
    return Trajectory(stamp_ns, names, *out)


def decode_diagnostics(data: bytes) -> Diagnostics:
    """The :class:`Diagnostics` of a serialized diagnostic_msgs/DiagnosticArray (layout:
    :func:`encode_diagnostics`; ValueError on truncated or corrupt input)."""
    data = _bytes(data)
    stamp = stamp_ns(data)
    frame_id, pos = _string(data, 12, 'header.frame_id')
    n, pos = _u32(data, pos, 'len(status)')
    if n > len(data) - pos:
        raise _short(f'{n} status', pos + n, len(data))
    status = []
    for i in range(n):
        if pos >= len(data):
            raise _short(f'status[{i}].level', pos + 1, len(data))
        level, pos = data[pos], pos + 1
        texts, pos = _strings(data, pos, f'status[{i}].name, message, hardware_id', 3)
        m, pos = _u32(data, pos, f'len(status[{i}].values)')
        if 8 * m > len(data) - pos:
            raise _short(f'{m} status[{i}].values', pos + 8 * m, len(data))
        kv, pos = _strings(data, pos, f'status[{i}].values (key, value)', 2 * m)
        status.append(DiagnosticStatus(level, *texts, tuple(zip(kv[::2], kv[1::2]))))
    return Diagnostics(stamp, frame_id, status)


#: The decoder of every message type the graph publishes or records, by ROS type name (Clock: its stamp [ns]).
DECODERS: dict[str, Callable[[bytes], Any]] = {
    'rosgraph_msgs/msg/Clock': stamp_ns,
    'sensor_msgs/msg/JointState': decode_joint_state,
    'trajectory_msgs/msg/JointTrajectory': decode_joint_trajectory,
    'std_msgs/msg/String': decode_string,
    'diagnostic_msgs/msg/DiagnosticArray': decode_diagnostics,
}


def decode(msgtype: str, data: bytes) -> Any:
    """``data`` decoded as ``msgtype`` (``pkg/msg/Type``) by its decoder in :data:`DECODERS` (KeyError for a type
    the graph does not use)."""
    return DECODERS[msgtype](data)
