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
* ``q_true``, ``x_true``: the plant's /parasync/truth at t_k (simulation only), NaN rows at ticks it lacks;
  ``q_true`` None and ``x_true`` NaN for a bag without it (a rig's, or ``graph.truth: false``).

The errors are computed twice where the truth is there (:func:`analyse_timeseries`): from the encoder readings,
as the rig sees it (the top-level groups), and from the true state (``'true'``), as a simulation sees it.

The bag is read by :mod:`parasync_record.bag_reader` (raw CDR per topic) and decoded by
:mod:`parasync_core.wire` (many JointStates at once, each JointTrajectory chunk as a whole); the errors are
:mod:`parasync_core.metrics`' on the run's platform (:data:`parasync_core.platforms`).
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from parasync_core import metrics
from parasync_core import topics as tp
from parasync_core import platforms, wire
from parasync_core.platforms import Platform
from parasync_core.timeseries import TimeSeries

from . import bag_reader

DATA_TOPICS = (tp.JOINT_STATES, tp.JOINT_COMMANDS, tp.REFERENCE_JOINT, tp.REFERENCE_TASK, tp.TRUTH, tp.EVENTS)


class AnalysisError(ValueError):
    """A bag that can be read but not analysed (no measurements, no reference, no common ticks, …)."""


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
            ev = json.loads(wire.decode_string(b))
        except ValueError:
            continue
        if isinstance(ev, dict):
            events.append(ev)
    return events


def _reference(msgs: list[bytes], tick: int) -> dict | None:
    """Ticks and p/v/a arrays of a /reference/* stream (None if it has no points)."""
    ks, P, V, A, names = [], [], [], [], None
    for b in msgs:
        chunk = wire.decode_joint_trajectory(b)
        if not chunk.time_from_start.size:
            continue
        names = names or chunk.names
        ks.append(chunk.stamp_ns + chunk.time_from_start)
        P.append(chunk.positions)
        V.append(chunk.velocities)
        A.append(chunk.accelerations)
    if not ks:
        return None
    k, off_grid = _ticks(np.concatenate(ks), tick)
    try:
        return {'k': k, 'off_grid': off_grid, 'names': names,
                'p': np.concatenate(P), 'v': np.concatenate(V), 'a': np.concatenate(A)}
    except ValueError as e:  # ragged: chunks of different widths
        raise AnalysisError(f'trajectory points of different lengths: {e}') from None


def _truth(stamps: np.ndarray, pos: np.ndarray, tick: int, used: np.ndarray, n: int, m: int,
           warnings: list[str]) -> tuple[np.ndarray | None, np.ndarray, int]:
    """q_true (None without /parasync/truth), x_true (NaN rows where it lacks a used tick) and how many used ticks
    it covers."""
    if stamps.size == 0:
        return None, np.full((used.size, m), np.nan), 0
    if pos.shape[1] != n + m:
        raise AnalysisError(f'{tp.TRUTH} has {pos.shape[1]} positions, expected {n} joints + {m} task axes')
    k, _ = _ticks(stamps, tick)
    u, first = _unique_first(k)
    p, ok = _lookup(u, used)
    rows = _gather(pos, first[p], ok, n + m)
    covered = int(np.count_nonzero(ok))
    if covered < used.size:
        warnings.append(f'{tp.TRUTH}: {used.size - covered} of {used.size} used ticks missing '
                        '(true metrics over the others)')
    return rows[:, :n], rows[:, n:], covered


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
        js_stamps, js_pos, _, js_eff = wire.decode_joint_states(raw[tp.JOINT_STATES])
        cmd_stamps, _, _, cmd_eff = wire.decode_joint_states(raw[tp.JOINT_COMMANDS])
        truth_stamps, truth_pos, _, _ = wire.decode_joint_states(raw[tp.TRUTH])
    except ValueError as e:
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
    except ValueError as e:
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
    q_true, x_true, truth_ticks = _truth(truth_stamps, truth_pos, tick, used, n, x_ref.shape[1], warnings)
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
            'servo': (complete or {}).get('servo') or {}, 'ended': ended, 'truth_ticks': truth_ticks,
            'cabinet_events': timed(cabinet_events(events), Ts)}
    return TimeSeries(used * Ts, q_meas, q_ref, qd_ref, qdd_ref, x_ref, xd_ref, xdd_ref, command, applied,
                      x_true, q_true, meta=meta)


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


def command_unit(ts: TimeSeries) -> str:
    """What one command of the run is: the plant's configuration says (run_info's rig), else the platform's unit."""
    return (ts.meta.get('rig') or {}).get('command_unit') or platform(ts.meta.get('platform')).units.command


def errors_of(ts: TimeSeries) -> metrics.ErrorSeries:
    """Tracking, synchronization and — where the platform reports them and the bag has the task reference —
    task-space errors of a loaded run."""
    p = platform(ts.meta.get('platform'))
    task = None
    if p.task_errors is not None and ts.meta.get('has_task_reference', True) and ts.meta.get('rig'):
        with np.errstate(invalid='ignore'):
            task = p.task_errors(ts.x_ref, ts.q_meas, ts.meta['rig'])
    return metrics.error_series(ts.t, ts.q_ref, ts.q_meas, task)


def true_errors_of(ts: TimeSeries) -> metrics.ErrorSeries | None:
    """The errors of the true state at the ticks it is known for (q_d − q_true, x_d − x_true), None without it."""
    if ts.q_true is None:
        return None
    known = np.isfinite(ts.q_true).all(axis=1) & np.isfinite(ts.x_true).all(axis=1)
    if np.count_nonzero(known) < 2:
        return None
    has_task = platform(ts.meta.get('platform')).task_errors is not None and ts.meta.get('has_task_reference', True)
    task = ts.x_ref[known] - ts.x_true[known] if has_task else None
    return metrics.error_series(ts.t[known], ts.q_ref[known], ts.q_true[known], task)


def analyse_timeseries(ts: TimeSeries, series: bool = False) -> dict:
    """The :func:`analyse` dict of an already loaded run."""
    err = errors_of(ts)
    true = true_errors_of(ts)
    out: dict = dict(metrics.summary(err))
    out['true'] = None if true is None else {'ticks': int(len(true.t)), **metrics.summary(true)}
    Ts = float(ts.meta['servo_period'])
    events = ts.meta.get('cabinet_events', ts.meta.get('events', []))
    health = metrics.health(err.tracking, ts.command, ts.meta.get('command_limit'),
                            platform(ts.meta.get('platform')).divergence)
    health['trips'] = [e.get('reason') for e in events if e.get('event') == 'amplifiers_disabled']
    usage = platform(ts.meta.get('platform')).drive_usage
    rig = ts.meta.get('rig') or {}
    out['drive'] = None if usage is None else usage(ts.applied, ts.q_meas, Ts, rig)
    out.update({'platform': platform_of(ts), 'scenario': ts.meta.get('scenario', ''), 'health': health,
                'rig': rig, 'command_unit': command_unit(ts)})
    out.update({'law': ts.meta.get('law', 'unknown'), 'ticks': int(len(ts.t)), 'duration': len(ts.t) * Ts,
                'servo_period': Ts, 'path': ts.meta.get('path'), 'truncated': ts.meta.get('truncated', False),
                'ended': ts.meta.get('ended', 'complete'),
                'warnings': list(ts.meta.get('warnings', [])), 'alignment': ts.meta.get('alignment', {}),
                'mode': ts.meta.get('mode', 'lockstep'), 'servo': ts.meta.get('servo', {}),
                'cabinet_events': events})
    if series:
        out['series'] = err
        out['true_series'] = true
        out['timeseries'] = ts
    return out


def analyse(path: str | Path, series: bool = False) -> dict:
    """``metrics.summary(error_series(...))`` of a bag's encoder readings, plus law, ticks (used), duration [s] =
    ticks · Ts; under 'true' the same statistics of the true state ({'ticks': ticks covered, groups…}; None for a
    bag without /parasync/truth).

    Also servo_period, path, truncated, warnings, alignment, platform, scenario, rig (run_info's: what the
    analysis needs of the rig, its reference), command_unit (what one command is: 'N', 'DAC counts') and health
    (:func:`parasync_core.metrics.health` plus the cabinet's trips); with ``series=True`` the
    :class:`~parasync_core.metrics.ErrorSeries` under 'series' (encoders) and 'true_series' (true state, or None),
    the loaded TimeSeries under 'timeseries' (for figures; not JSON-serializable).
    """
    return analyse_timeseries(load_run(path), series=series)
