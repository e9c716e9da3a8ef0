"""Offline analysis of a ParaSync bag: rebuild the per-tick arrays, then the error statistics of 000 Tables 1–3.

Only primary data is used for the metrics: encoder readings (/joint_states position) and the references the
trajectory node streamed (/reference/joint, /reference/task). Commands and applied forces are loaded for
inspection but never enter a metric, and nothing a controller reports about itself is trusted.

Alignment is by tick index, ``k = round(stamp_ns / round(Ts · 1e9))`` (header stamps, not log times):

* a tick is *used* if it has a measurement and a joint reference (and a task reference, when the bag has any
  /reference/task at all); with run_info's ``ticks = N`` present, only ticks k < N are used — tick N is the
  final reading after the last command, which the in-process runner's TimeSeries does not have either;
* duplicated ticks keep their first message; duplicates, gaps and off-grid stamps are counted in
  ``meta['alignment']`` and summarized as human-readable ``meta['warnings']``;
* ``command[k]`` comes from /joint_commands at t_k, ``applied[k]`` from the effort of /joint_states at
  t_(k+1) (the force applied over [t_k, t_(k+1))); either is NaN where that message is missing — in
  particular ``applied[N−1]`` for an exported bag (see :mod:`parasync_record.export`);
* ``x_true`` is NaN: the true pose of a simulated plant is not in a bag.

Speed (≈ 2 s for a 10⁶-message bag, ~333 000 ticks): a complete bag's chunks are walked directly, slicing out
the raw CDR of the analysed topics (truncated bags go through :func:`bag_reader.read_messages`); JointStates
and the points of each JointTrajectory are then sliced column-wise out of byte matrices with numpy, after
checking that every non-data byte repeats the first message's / point's layout (anything else is parsed one
message at a time).
"""
from __future__ import annotations

import json
import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from parasync_core import metrics
from parasync_core import topics as tp
from parasync_core import platforms
from parasync_core.platforms import Platform
from parasync_core.timeseries import TimeSeries

from . import bag_reader

DATA_TOPICS = (tp.JOINT_STATES, tp.JOINT_COMMANDS, tp.REFERENCE_JOINT, tp.REFERENCE_TASK, tp.EVENTS)


class AnalysisError(ValueError):
    """A bag that can be read but not analysed (no measurements, no reference, no common ticks, …)."""


# --------------------------------------------------------------------------------------------------- CDR parsing

class _Cdr:
    """Minimal little/big-endian plain-CDR cursor (alignment relative to the end of the 4-byte header)."""

    __slots__ = ('b', 'p', 'e')

    def __init__(self, b: bytes):
        if len(b) < 4 or b[0] != 0 or b[1] not in (0, 1):
            raise ValueError('not a plain CDR payload')
        self.b, self.p, self.e = b, 4, '<' if b[1] == 1 else '>'

    def align(self, n: int) -> None:
        r = (self.p - 4) % n
        if r:
            self.p += n - r

    def u32(self) -> int:
        self.align(4)
        v = struct.unpack_from(self.e + 'I', self.b, self.p)[0]
        self.p += 4
        return v

    def i32(self) -> int:
        self.align(4)
        v = struct.unpack_from(self.e + 'i', self.b, self.p)[0]
        self.p += 4
        return v

    def string(self) -> str:
        n = self.u32()
        s = self.b[self.p:self.p + max(n - 1, 0)].decode('utf-8')
        self.p += n
        return s

    def f64seq(self) -> tuple[int, tuple[float, ...]]:
        """(offset of the data, values) of a float64[] sequence."""
        c = self.u32()
        if c == 0:
            return self.p, ()
        self.align(8)
        off = self.p
        v = struct.unpack_from(f'{self.e}{c}d', self.b, off)
        self.p += 8 * c
        if self.p > len(self.b):
            raise ValueError('sequence runs past the end of the message')
        return off, v

    def stamp_ns(self) -> int:
        sec = self.i32()
        return sec * 1_000_000_000 + self.u32()

    def done(self) -> None:
        if not 0 <= len(self.b) - self.p < 8:
            raise ValueError(f'{len(self.b) - self.p} unexpected bytes at the end of the message')


@dataclass(frozen=True)
class _JsLayout:
    """Where a JointState's stamp and float arrays sit in its CDR bytes."""

    little: bool
    length: int
    stamp: int                          # offset of header.stamp.sec
    arrays: tuple[tuple[int, int], ...]  # (offset, count) of position, velocity, effort


def _joint_state(b: bytes) -> tuple[_JsLayout, int, list[tuple[float, ...]]]:
    """Parse one sensor_msgs/JointState: layout, stamp [ns], [position, velocity, effort]."""
    c = _Cdr(b)
    c.align(4)
    stamp_off = c.p
    ns = c.stamp_ns()
    c.string()                    # frame_id
    for _ in range(c.u32()):      # name[]
        c.string()
    arrays, values = [], []
    for _ in range(3):
        off, v = c.f64seq()
        arrays.append((off, len(v)))
        values.append(v)
    c.done()
    return _JsLayout(c.e == '<', len(b), stamp_off, tuple(arrays)), ns, values


def _joint_states(msgs: list[bytes]) -> tuple[np.ndarray, list[np.ndarray]]:
    """Stamps [ns] (M,) and position/velocity/effort arrays (M, n) of many JointState messages.

    Messages with the layout of the first one are sliced column-wise out of one (M, L) byte matrix (after checking
    that every non-data byte equals the first message's); the rest are parsed one by one. An array a message
    does not fill (e.g. an empty position in /joint_commands) is NaN there.
    """
    M = len(msgs)
    if M == 0:
        return np.empty(0, dtype=np.int64), [np.empty((0, 0))] * 3
    lay, _, _ = _joint_state(msgs[0])
    widths = [cnt for _, cnt in lay.arrays]
    stamps = np.empty(M, dtype=np.int64)
    out = [np.full((M, w), np.nan) for w in widths]
    lengths = np.fromiter(map(len, msgs), dtype=np.int64, count=M)
    same = np.flatnonzero(lengths == lay.length)
    ok = np.zeros(M, dtype=bool)
    if same.size:
        raw = np.frombuffer(b''.join(msgs[i] for i in same), dtype=np.uint8).reshape(same.size, lay.length)
        data = np.zeros(lay.length, dtype=bool)
        data[lay.stamp:lay.stamp + 8] = True
        for off, cnt in lay.arrays:
            data[off:off + 8 * cnt] = True
        good = np.all(raw[:, ~data] == raw[0, ~data], axis=1)
        rows = same[good]
        raw = raw[good]
        e = '<' if lay.little else '>'
        sec = np.ascontiguousarray(raw[:, lay.stamp:lay.stamp + 4]).view(e + 'i4').ravel().astype(np.int64)
        nsec = np.ascontiguousarray(raw[:, lay.stamp + 4:lay.stamp + 8]).view(e + 'u4').ravel().astype(np.int64)
        stamps[rows] = sec * 1_000_000_000 + nsec
        for a, (off, cnt) in enumerate(lay.arrays):
            if cnt:
                out[a][rows] = np.ascontiguousarray(raw[:, off:off + 8 * cnt]).view(e + 'f8').astype(float)
        ok[rows] = True
    for i in np.flatnonzero(~ok):  # other layouts: slow path, one message at a time
        _, stamps[i], values = _joint_state(msgs[i])
        for a, v in enumerate(values):
            if len(v) == widths[a]:
                out[a][i] = v
            elif len(v):
                raise ValueError(f'message {i}: array {a} has {len(v)} values, the first message has {widths[a]}')
    return stamps, out


def _point_layout(c: _Cdr) -> tuple[int, tuple[tuple[int, int], ...], int, int]:
    """Skip one JointTrajectoryPoint: (start, (offset, count) of positions/velocities/accelerations/effort,
    offset of time_from_start, end)."""
    start = c.p
    spans = []
    for _ in range(4):
        cnt = c.u32()
        if cnt:
            c.align(8)
        spans.append((c.p, cnt))
        c.p += 8 * cnt
    c.align(4)
    tfs = c.p
    c.p += 8
    if c.p > len(c.b):
        raise ValueError('trajectory point runs past the end of the message')
    return start, tuple(spans), tfs, c.p


def _trajectory(b: bytes) -> tuple[int, np.ndarray, np.ndarray, np.ndarray, np.ndarray, list[str]]:
    """Parse one trajectory_msgs/JointTrajectory: header stamp [ns], per point time_from_start [ns] (P,) and
    positions/velocities/accelerations (P, n).

    From the second point on, every point of a chunk has the same layout (same widths, 8-byte-periodic
    alignment); they are sliced out of one (P − 1, stride) byte matrix after checking every non-data byte
    against the second point. Anything else is parsed point by point.
    """
    c = _Cdr(b)
    e = c.e
    stamp = c.stamp_ns()
    c.string()
    names = [c.string() for _ in range(c.u32())]
    P = c.u32()
    body = c.p
    lays = [_point_layout(c) for _ in range(min(P, 3))]
    fast = (P >= 3 and lays[2][0] - lays[1][0] == lays[1][3] - lays[1][0]
            and (lays[2][0] - lays[1][0]) % 8 == 0 and [n for _, n in lays[1][1]] == [n for _, n in lays[2][1]])
    if fast:
        s1, spans, tfs_off, end1 = lays[1]
        stride = end1 - s1
        tail = len(b) - (s1 + (P - 1) * stride)
        fast = 0 <= tail < 8
    if fast:
        rows = np.frombuffer(b, dtype=np.uint8, count=(P - 1) * stride, offset=s1).reshape(P - 1, stride)
        data = np.zeros(stride, dtype=bool)
        for off, cnt in spans:
            data[off - s1:off - s1 + 8 * cnt] = True
        data[tfs_off - s1:tfs_off - s1 + 8] = True
        fast = bool(np.all(rows[:, ~data] == rows[0, ~data]))
    if fast:
        def col(off: int, width: int, dtype: str) -> np.ndarray:
            return np.ascontiguousarray(rows[:, off - s1:off - s1 + width]).view(e + dtype)

        first = _point_values(b, lays[0], e)
        arrays = [np.vstack([np.asarray(first[a], dtype=float).reshape(1, -1),
                             col(off, 8 * cnt, 'f8').astype(float).reshape(P - 1, cnt)])
                  for a, (off, cnt) in enumerate(spans[:3])]
        sec = col(tfs_off, 4, 'i4').astype(np.int64).ravel()
        nsec = col(tfs_off + 4, 4, 'u4').astype(np.int64).ravel()
        tfs = np.concatenate([[first[3]], sec * 1_000_000_000 + nsec])
        return stamp, tfs, arrays[0], arrays[1], arrays[2], names
    c.p = body
    points = [_point_values(b, _point_layout(c), e) for _ in range(P)]
    c.done()
    if not points:
        empty = np.empty((0, len(names)))
        return stamp, np.empty(0, dtype=np.int64), empty, empty, empty, names
    try:
        pos, vel, acc = (np.asarray([p[a] for p in points], dtype=float) for a in range(3))
    except ValueError:
        raise ValueError('trajectory points of different widths') from None
    return stamp, np.asarray([p[3] for p in points], dtype=np.int64), pos, vel, acc, names


def _point_values(b: bytes, lay, e: str) -> tuple[tuple, tuple, tuple, int]:
    """positions, velocities, accelerations and time_from_start [ns] of one point, by its layout."""
    _, spans, tfs, _ = lay
    vals = [struct.unpack_from(f'{e}{cnt}d', b, off) if cnt else () for off, cnt in spans[:3]]
    sec, nsec = struct.unpack_from(e + 'iI', b, tfs)
    return vals[0], vals[1], vals[2], sec * 1_000_000_000 + nsec


def _string(b: bytes) -> str:
    c = _Cdr(b)
    s = c.string()
    return s


# ------------------------------------------------------------------------------------------------------ loading

def _ticks(stamps: np.ndarray, tick: int) -> tuple[np.ndarray, int]:
    """Tick index of each stamp, and how many stamps are not on the tick grid."""
    k = np.rint(stamps / tick).astype(np.int64)
    return k, int(np.count_nonzero(stamps != k * tick))


def _unique_first(k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sorted unique ticks and, for each, the index of its first message (stable sort; numpy ≥ 2.3's
    hash-based ``np.unique`` is ~50× slower than this on 10⁵-tick runs)."""
    order = np.argsort(k, kind='stable')
    ks = k[order]
    first = np.ones(ks.size, dtype=bool)
    first[1:] = ks[1:] != ks[:-1]
    return ks[first], order[first]


def _intersect(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Sorted intersection of two sorted unique arrays."""
    _, ok = _lookup(b, a)
    return a[ok]


def _setdiff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Elements of sorted unique ``a`` not in sorted unique ``b``."""
    _, ok = _lookup(b, a)
    return a[~ok]


def _stream_report(name: str, k: np.ndarray, off_grid: int, warnings: list[str]) -> dict:
    u = _unique_first(k)[0]
    rep = {'samples': int(k.size), 'ticks': int(u.size), 'duplicated': int(k.size - u.size),
           'first': int(u[0]) if u.size else None, 'last': int(u[-1]) if u.size else None,
           'gaps': int(u[-1] - u[0] + 1 - u.size) if u.size else 0, 'off_grid': off_grid}
    if rep['duplicated']:
        warnings.append(f"{name}: {rep['duplicated']} duplicated tick(s), first message kept")
    if rep['gaps']:
        warnings.append(f"{name}: {rep['gaps']} tick(s) missing between {rep['first']} and {rep['last']}")
    if off_grid:
        warnings.append(f'{name}: {off_grid} stamp(s) not on the servo-tick grid (rounded)')
    return rep


def _lookup(u: np.ndarray, want: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions of ``want`` in sorted ``u`` and a mask of which are present."""
    if u.size == 0:
        return np.zeros(want.size, dtype=np.int64), np.zeros(want.size, dtype=bool)
    pos = np.clip(np.searchsorted(u, want), 0, u.size - 1)
    return pos, u[pos] == want


def _gather(values: np.ndarray, idx: np.ndarray, present: np.ndarray, width: int) -> np.ndarray:
    out = np.full((idx.size, width), np.nan)
    if values.size and width:
        out[present] = values[idx[present]]
    return out


def _events(raw: list[bytes]) -> list[dict]:
    events = []
    for b in raw:
        try:
            ev = json.loads(_string(b))
        except (ValueError, struct.error):
            continue
        if isinstance(ev, dict):
            events.append(ev)
    return events


def _reference(msgs: list[bytes], tick: int) -> dict | None:
    """Ticks and p/v/a arrays of a /reference/* stream (None if it has no points)."""
    ks, P, V, A, names = [], [], [], [], None
    for b in msgs:
        stamp, tfs, pos, vel, acc, nm = _trajectory(b)
        if not tfs.size:
            continue
        names = names or nm
        ks.append(stamp + tfs)
        P.append(pos)
        V.append(vel)
        A.append(acc)
    if not ks:
        return None
    k, off_grid = _ticks(np.concatenate(ks), tick)
    try:
        return {'k': k, 'off_grid': off_grid, 'names': names,
                'p': np.concatenate(P), 'v': np.concatenate(V), 'a': np.concatenate(A)}
    except ValueError as e:  # ragged: chunks of different widths
        raise AnalysisError(f'trajectory points of different lengths: {e}') from None


#: Graph protocol events; everything else the plant announces is the cabinet's (faults, trips, warnings, …).
PROTOCOL_EVENTS = ('ready', 'recorder_ready', 'recorder_matched', 'run_info', 'controller_info', 'published',
                   'run_complete')


def cabinet_events(events: list[dict]) -> list[dict]:
    """The cabinet's and the operator's events (faults, trips, e-stop, parameter changes), in order."""
    return [e for e in events if e.get('event') not in PROTOCOL_EVENTS]


def timed(events: list[dict], Ts: float) -> list[dict]:
    """``events`` with ``t`` = tick · Ts [s] added where an event names its tick only (e.g. parameters_changed)."""
    return [e if 't' in e or 'tick' not in e else {**e, 't': e['tick'] * Ts} for e in events]


def how_it_ended(metadata: dict, truncated: bool, used: np.ndarray, announced_complete: bool) -> str:
    """'complete', 'stopped: <the recorder's stop reason>' or 'truncated at tick k', from the bag's ``parasync``
    metadata record (written when the recorder closes it) and its truncation; for bags without that record
    (exported in-process runs, older bags) whether the plant announced run_complete."""
    if truncated:
        return f'truncated at tick {int(used[-1])}' if used.size else 'truncated before the first tick'
    rec = metadata.get('parasync', {})
    if 'completed' in rec and rec.get('node') == 'recorder':
        return 'complete' if rec['completed'] == 'true' else f"stopped: {rec.get('stop_reason') or 'unknown'}"
    return 'complete' if announced_complete else 'no run_complete event'


def load_run(path: str | Path) -> TimeSeries:
    """Rebuild a run's per-tick arrays from a bag (graph-recorded or exported); see the module docstring.

    ``meta``: law, L1, servo_period, sources, platform, ticks (declared by run_info), truncated (bag reader),
    run_complete, counts (the nodes' ``published`` events), bag_counts (messages per topic in the bag),
    alignment (per-stream tick report), warnings, path, source = 'bag'.
    Raises :class:`bag_reader.BagError` for unreadable bags and :class:`AnalysisError` for unusable ones.
    """
    path = Path(path)
    info = bag_reader.inspect(path)
    raw = bag_reader.raw_by_topic(path, DATA_TOPICS, bool(getattr(info, 'truncated', False)))
    events = _events(raw[tp.EVENTS])
    run_info = next((e for e in events if e.get('event') == 'run_info'), {})
    ctrl_info = next((e for e in events if e.get('event') == 'controller_info'), {})
    counts = {e.get('node', '?'): e.get('counts', {}) for e in events if e.get('event') == 'published'}
    complete = next((e for e in events if e.get('event') == 'run_complete'), None)
    warnings: list[str] = []

    if not raw[tp.JOINT_STATES]:
        present = sorted(t for t, c in (getattr(info, 'counts', None) or {}).items() if c)
        cut = f'; truncated bag: {info.reason}' if getattr(info, 'truncated', False) else ''
        raise AnalysisError(f'no {tp.JOINT_STATES} messages (topics with messages: {", ".join(present) or "none"}'
                            f'{cut})')
    if not raw[tp.REFERENCE_JOINT]:
        raise AnalysisError(f'no {tp.REFERENCE_JOINT} messages: nothing to compare the encoder readings with')
    try:
        js_stamps, (js_pos, _js_vel, js_eff) = _joint_states(raw[tp.JOINT_STATES])
        cmd_stamps, (_, _, cmd_eff) = _joint_states(raw[tp.JOINT_COMMANDS])
    except (ValueError, struct.error) as e:
        raise AnalysisError(f'cannot parse JointState messages: {e}') from None

    Ts = run_info.get('servo_period')
    if Ts is None:
        if js_stamps.size < 2:
            raise AnalysisError('no run_info event and fewer than two /joint_states: servo period unknown')
        Ts = float(np.median(np.diff(_unique_first(js_stamps)[0]))) / 1e9
        warnings.append(f'no run_info event: servo period inferred from stamps as {Ts:g} s')
    Ts = float(Ts)
    tick = tp.tick_ns(Ts)
    try:
        ref_j = _reference(raw[tp.REFERENCE_JOINT], tick)
        ref_t = _reference(raw[tp.REFERENCE_TASK], tick)
    except (ValueError, struct.error) as e:
        raise AnalysisError(f'cannot parse JointTrajectory messages: {e}') from None
    if ref_j is None:
        raise AnalysisError(f'{tp.REFERENCE_JOINT} has no trajectory points')

    js_k, js_off = _ticks(js_stamps, tick)
    cmd_k, cmd_off = _ticks(cmd_stamps, tick)
    alignment = {'joint_states': _stream_report(tp.JOINT_STATES, js_k, js_off, warnings),
                 'joint_commands': _stream_report(tp.JOINT_COMMANDS, cmd_k, cmd_off, warnings),
                 'reference_joint': _stream_report(tp.REFERENCE_JOINT, ref_j['k'], ref_j['off_grid'], warnings)}
    if ref_t is not None:
        alignment['reference_task'] = _stream_report(tp.REFERENCE_TASK, ref_t['k'], ref_t['off_grid'], warnings)

    js_u, js_i = _unique_first(js_k)
    rj_u, rj_i = _unique_first(ref_j['k'])
    used = _intersect(js_u, rj_u)
    if ref_t is not None:
        rt_u, rt_i = _unique_first(ref_t['k'])
        used = _intersect(used, rt_u)
    N_declared = run_info.get('ticks')
    if N_declared is not None:
        used = used[used < int(N_declared)]
    meas_only = int(_setdiff(js_u, rj_u).size)
    ref_only = int(_setdiff(rj_u[rj_u <= (js_u[-1] if js_u.size else -1)], js_u).size)
    if used.size < 2:
        raise AnalysisError(f'only {used.size} tick(s) have both a measurement and a reference (need ≥ 2)')

    n = js_pos.shape[1]
    p, ok = _lookup(js_u, used)
    q_meas = js_pos[js_i[p]]
    p, ok = _lookup(rj_u, used)
    rows = rj_i[p]
    q_ref, qd_ref, qdd_ref = ref_j['p'][rows], ref_j['v'][rows], ref_j['a'][rows]
    if ref_t is not None:
        p, _ = _lookup(rt_u, used)
        rows = rt_i[p]
        x_ref, xd_ref, xdd_ref = ref_t['p'][rows], ref_t['v'][rows], ref_t['a'][rows]
    else:
        x_ref = xd_ref = xdd_ref = np.full((used.size, platform(run_info.get('platform')).task_dims), np.nan)
        warnings.append(f'no {tp.REFERENCE_TASK}: task-space errors not available')
    cmd_u, cmd_i = _unique_first(cmd_k)
    p, ok = _lookup(cmd_u, used)
    command = _gather(cmd_eff, cmd_i[p] if cmd_u.size else p, ok, n)
    p, ok_next = _lookup(js_u, used + 1)
    applied = _gather(js_eff, js_i[p], ok_next, n)
    missing_cmd = int(np.count_nonzero(~ok)) if cmd_u.size else int(used.size)
    alignment.update({'used_ticks': int(used.size), 'measurement_without_reference': meas_only,
                      'reference_without_measurement': ref_only, 'ticks_without_command': missing_cmd,
                      'ticks_without_applied': int(np.count_nonzero(~ok_next))})
    if N_declared is not None and used.size < int(N_declared):
        warnings.append(f'{used.size} of {N_declared} declared ticks usable')
    if missing_cmd:
        warnings.append(f'{missing_cmd} used tick(s) without a {tp.JOINT_COMMANDS} message (command = NaN)')
    truncated = bool(getattr(info, 'truncated', False))
    if truncated:
        last = f't = {int(used[-1]) * Ts:.4f} s (tick {int(used[-1])})' if used.size else 'before the first tick'
        warnings.append(f'bag is truncated (no summary/footer): usable data end at {last}, '
                        'where the recorder stopped')
    if complete is None:
        warnings.append('no run_complete event: the run may not have finished')
    ended = how_it_ended(getattr(info, 'metadata', None) or {}, truncated, used, complete is not None)

    # bags recorded before run_info had a 'rig' carried the rig's numbers at its top level
    meta = {'law': ctrl_info.get('law', 'unknown'), 'rig': run_info.get('rig', run_info), 'servo_period': Ts,
            'sources': list(run_info.get('sources', [])), 'platform': run_info.get('platform'),
            'scenario': run_info.get('scenario', ''), 'command_limit': ctrl_info.get('command_limit'),
            'ticks': N_declared, 'truncated': truncated,
            'truncated_at': (int(used[-1]) * Ts if used.size else 0.0) if truncated else None,
            'run_complete': complete is not None,
            'counts': counts, 'bag_counts': dict(getattr(info, 'counts', None) or {}),
            'has_task_reference': ref_t is not None, 'alignment': alignment, 'warnings': warnings,
            'path': str(path), 'source': 'bag', 'mode': run_info.get('mode', 'lockstep'),
            'servo': (complete or {}).get('servo') or {}, 'ended': ended,
            'cabinet_events': timed(cabinet_events(events), Ts)}
    return TimeSeries(used * Ts, q_meas, q_ref, qd_ref, qdd_ref, x_ref, xd_ref, xdd_ref, command, applied,
                      np.full(x_ref.shape, np.nan), meta=meta)


# ------------------------------------------------------------------------------------------------------ metrics

def platform(name: str | None) -> Platform:
    """The registered platform of a run (bags that do not name one are the default platform's)."""
    try:
        return platforms.get(name or platforms.DEFAULT)
    except KeyError as exc:
        raise AnalysisError(str(exc)) from None


def platform_of(ts: TimeSeries) -> str:
    """The run's platform name."""
    return platform(ts.meta.get('platform')).name


def errors_of(ts: TimeSeries) -> metrics.ErrorSeries:
    """Tracking, synchronization and — where the platform reports them and the bag has the task reference —
    task-space errors of a loaded run."""
    p = platform(ts.meta.get('platform'))
    task = None
    if p.task_errors is not None and ts.meta.get('has_task_reference', True) and ts.meta.get('rig'):
        with np.errstate(invalid='ignore'):
            task = p.task_errors(ts.x_ref, ts.q_meas, ts.meta['rig'])
    return metrics.error_series(ts.t, ts.q_ref, ts.q_meas, task)


def analyse_timeseries(ts: TimeSeries, series: bool = False) -> dict:
    """The :func:`analyse` dict of an already loaded run."""
    err = errors_of(ts)
    out: dict = dict(metrics.summary(err))
    Ts = float(ts.meta['servo_period'])
    events = ts.meta.get('cabinet_events', ts.meta.get('events', []))
    health = metrics.health(err.tracking, ts.command, ts.meta.get('command_limit'),
                            platform(ts.meta.get('platform')).divergence)
    health['trips'] = [e.get('reason') for e in events if e.get('event') == 'amplifiers_disabled']
    out.update({'platform': platform_of(ts), 'scenario': ts.meta.get('scenario', ''), 'health': health})
    out.update({'law': ts.meta.get('law', 'unknown'), 'ticks': int(len(ts.t)), 'duration': len(ts.t) * Ts,
                'servo_period': Ts, 'path': ts.meta.get('path'), 'truncated': ts.meta.get('truncated', False),
                'ended': ts.meta.get('ended', 'complete'),
                'warnings': list(ts.meta.get('warnings', [])), 'alignment': ts.meta.get('alignment', {}),
                'mode': ts.meta.get('mode', 'lockstep'), 'servo': ts.meta.get('servo', {}),
                'cabinet_events': events})
    if series:
        out['series'] = err
        out['timeseries'] = ts
    return out


def analyse(path: str | Path, series: bool = False) -> dict:
    """``metrics.summary(error_series(...))`` of a bag, plus law, ticks (used), duration [s] = ticks · Ts.

    Also servo_period, path, truncated, warnings, alignment, platform, scenario and health
    (:func:`parasync_core.metrics.health` plus the cabinet's trips); with ``series=True`` the
    :class:`~parasync_core.metrics.ErrorSeries` under 'series' and the loaded TimeSeries under 'timeseries' (for
    figures; not JSON-serializable).
    """
    return analyse_timeseries(load_run(path), series=series)
