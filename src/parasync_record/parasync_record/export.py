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

"""Write an in-process run (a :class:`~parasync_core.timeseries.TimeSeries`) as a bag the graph would have recorded.

Same topics, types, stamps and events as the rclpy graph (see :mod:`parasync_core.topics`), so the offline
analysis cannot tell the two apart and one code path analyses both. ROS-free: messages are serialized by
:mod:`parasync_core.wire`, the codec the nodes publish with.

Stamps: tick k is at ``k · round(Ts · 1e9)`` ns, as integer nanoseconds; log time = the export's start wall time
+ stamp (as the recorder's: :class:`~parasync_record.bag_writer.BagWriter`). Offered QoS: the profile the graph's
publisher of each topic offers (``parasync_core.topics.QOS``): an in-process run has no publishers to ask.

What is written, per tick k = 0 … N−1 of the TimeSeries (N = ``len(ts.t)``):

/clock            clock = t_k
/joint_states     position = q_meas[k], velocity = (q_meas[k] − q_meas[k−1]) / Ts (zeros at k = 0),
                  effort = applied[k−1] (the force applied over [t_(k−1), t_k); zeros at k = 0)
/joint_commands   effort = command[k], header.stamp = t_k (the measurement it answers); position and
                  velocity are empty
/reference/joint  JointTrajectory chunks of ``chunk_size`` points: header.stamp = t of the first point,
/reference/task   point j at time_from_start = j · Ts; joint names q1…qn / task names X, Z, B
/parasync/truth   position = q_true[k] then x_true[k] (the run's true state; only if the TimeSeries has it)
/parasync/events  run_info, controller_info (t = 0); the cabinet's events (``ts.meta['events']``) at their ticks;
                  one ``published`` per node and run_complete (at t_(N−1))

**The final tick.** The graph's plant also publishes /joint_states at tick N: the reading after the last
command, whose effort is applied[N−1]. A TimeSeries has no measurement at t_N (``q_meas`` stops at N−1), and
a JointState with an invented or NaN position would be fake primary data. So the export writes ticks 0 … N−1
only and **applied[N−1] is not in the exported bag**; :func:`parasync_record.analysis.load_run` then returns
``applied[N−1] = NaN``. Nothing in the analysis uses ``applied`` (metrics come from encoder readings and
references only), so exported and recorded bags give the same metrics.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Iterable

import numpy as np

from parasync_core import platforms
from parasync_core import topics as tp
from parasync_core import wire
from parasync_core.timeseries import TimeSeries

from .bag_writer import BagWriter
from .qos import profile_of

#: Default number of trajectory points per /reference/* message.
DEFAULT_CHUNK = 100


def _event(**fields) -> bytes:
    return wire.encode_string(json.dumps(fields, sort_keys=False))


def servo_period_of(ts: TimeSeries) -> float:
    """Ts from the TimeSeries' meta (the runner stores it), else from its time axis."""
    Ts = ts.meta.get('servo_period')
    if Ts is None:
        if len(ts.t) < 2:
            raise ValueError('TimeSeries has no servo_period in meta and fewer than two ticks')
        Ts = float(np.median(np.diff(ts.t)))
    return float(Ts)


def _trajectory_chunks(names: list[str], pos: np.ndarray, vel: np.ndarray, acc: np.ndarray, tick: int,
                       chunk_size: int) -> Iterable[bytes]:
    """Serialized JointTrajectory per chunk of ``chunk_size`` points (stamp: the first point's tick)."""
    N = len(pos)
    for k0 in range(0, N, chunk_size):
        k1 = min(N, k0 + chunk_size)
        yield wire.encode_joint_trajectory(k0 * tick, names, pos[k0:k1], vel[k0:k1], acc[k0:k1],
                                           np.arange(k1 - k0, dtype=np.int64) * tick)


def write_timeseries_bag(ts: TimeSeries, path: str | Path, law: str, sources: Iterable[str] = (),
                         chunk_size: int = DEFAULT_CHUNK, platform: str | None = None) -> Path:
    """Write ``ts`` to a bag folder at ``path`` (:class:`~.bag_writer.BagWriter`: the folder, or its .mcap name)
    with the graph's topics, types, stamps and events.

    ``law`` goes into the controller_info event (``ts.meta['law']`` is not trusted to be set), ``sources`` into
    run_info (default: ``ts.meta['sources']``), ``chunk_size`` is the number of trajectory points per
    /reference/* message, ``platform`` defaults to ``ts.meta['platform']`` (else the default platform); run_info
    also carries the meta's ``rig``, ``scenario`` and ``effort_limit`` when present. Returns the folder. See the
    module docstring for the final tick.
    """
    if chunk_size < 1:
        raise ValueError(f'chunk_size must be ≥ 1, got {chunk_size}')
    Ts = servo_period_of(ts)
    tick = tp.tick_ns(Ts)
    q = np.asarray(ts.q_meas, dtype=float)
    N, n = q.shape
    if N < 1:
        raise ValueError('TimeSeries has no ticks')
    sources = list(sources) or list(ts.meta.get('sources', []))
    platform = platforms.get(platform or ts.meta.get('platform') or platforms.DEFAULT)
    names = tp.joint_names(n)
    zeros = np.zeros((1, n))
    velocity = np.vstack([zeros, np.diff(q, axis=0) / Ts])
    effort = np.vstack([zeros, np.asarray(ts.applied, dtype=float)[:-1]])
    command = np.asarray(ts.command, dtype=float)
    joint_chunks = _trajectory_chunks(names, ts.q_ref, ts.qd_ref, ts.qdd_ref, tick, chunk_size)
    task_chunks = _trajectory_chunks(list(platform.task_axes), ts.x_ref, ts.xd_ref, ts.xdd_ref, tick, chunk_size)
    n_chunks = -(-N // chunk_size)
    truth = None if ts.q_true is None else np.hstack([np.asarray(ts.q_true, dtype=float),
                                                      np.asarray(ts.x_true, dtype=float)])
    truth_names = tp.truth_names(n, platform.task_axes)
    t_end = (N - 1) * tick

    states, true_states = wire.JointStateCodec(names), wire.JointStateCodec(truth_names)
    bag = BagWriter(path)
    try:
        for topic, msgtype in tp.TYPES.items():
            if topic == tp.DIAGNOSTICS or (topic == tp.TRUTH and truth is None):  # nothing to export
                continue
            bag.add_topic(topic, msgtype, [profile_of(tp.QOS[topic])])
        run_info = {'event': 'run_info', 'node': 'plant', 'servo_period': Ts, 'ticks': N, 'n_joints': n,
                    'platform': platform.name, 'sources': sources}
        run_info.update({k: ts.meta[k] for k in ('rig', 'scenario', 'effort_limit') if k in ts.meta})
        bag.write(tp.EVENTS, _event(**run_info), 0)
        ctrl_info = {'event': 'controller_info', 'node': 'controller', 'law': law}
        ctrl_info.update({k: ts.meta[k] for k in ('command_limit',) if k in ts.meta})
        bag.write(tp.EVENTS, _event(**ctrl_info), 0)
        cabinet = {}
        for e in ts.meta.get('events', []):  # the cabinet's events, at their ticks, as the plant node sends them
            cabinet.setdefault(e['tick'], []).append(e)
        for k in range(N):
            ns = k * tick
            for e in cabinet.get(k, []):
                bag.write(tp.EVENTS, _event(node='plant', **e), ns)
            if k % chunk_size == 0:  # the trajectory node streams each chunk ahead of its first tick
                bag.write(tp.REFERENCE_JOINT, next(joint_chunks), ns)
                bag.write(tp.REFERENCE_TASK, next(task_chunks), ns)
            bag.write(tp.CLOCK, wire.encode_clock(ns), ns)
            bag.write(tp.JOINT_STATES, states.encode(ns, q[k], velocity[k], effort[k]), ns)
            bag.write(tp.JOINT_COMMANDS, states.encode(ns, effort=command[k]), ns)
            if truth is not None:
                bag.write(tp.TRUTH, true_states.encode(ns, truth[k]), ns)
        plant = {tp.CLOCK: N, tp.JOINT_STATES: N, **({tp.TRUTH: N} if truth is not None else {})}
        published = {'plant': plant, 'controller': {tp.JOINT_COMMANDS: N},
                     'trajectory': {tp.REFERENCE_JOINT: n_chunks, tp.REFERENCE_TASK: n_chunks}}
        for node, counts in published.items():
            bag.write(tp.EVENTS, _event(event='published', node=node, counts=counts), t_end)
        bag.write(tp.EVENTS, _event(event='run_complete', node='plant', ticks=N), t_end)
    finally:
        bag.close(extra_metadata={'source': 'export', 'law': law,
                                  'final_tick': 'ticks 0..N-1 only; applied[N-1] not written'})
    return bag.folder
