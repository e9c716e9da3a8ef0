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

"""The node graph's topics: names, ROS 2 message types and QoS, as plain data (no rclpy).

Every node, the recorder, the bag export and the analysis take names and types from here, so the graph,
the bags and the report cannot drift apart.

Stamps: tick k is at t_k = k · Ts, carried as integer nanoseconds k · round(Ts · 1e9) (never accumulated).

Names: relative, so ``--ros-args -r __ns:=/cab1`` puts a whole cabinet below /cab1 (/cab1/joint_states,
/cab1/plant/estop, …); :func:`resolve` gives the name a cabinet in ``namespace`` uses, :func:`ros_args` the
arguments that put a node there. /clock alone is absolute (rclpy's TimeSource subscribes to /clock): a namespaced
cabinet's nodes all get ``-r /clock:=<ns>/clock`` too, so that every cabinet's plant drives its own nodes' clock
and two lock-step cabinets can share one domain. /diagnostics is relative as well (ROS's aggregator reads the
absolute /diagnostics: an un-namespaced cabinet publishes exactly there; a namespaced one publishes
<ns>/diagnostics, so that its recorder records its own, and ``hardware_id`` names the platform).

/clock             rosgraph_msgs/msg/Clock        plant, every graph.clock_every ticks (and tick N), clock = t_k
/joint_states      sensor_msgs/msg/JointState     plant, ticks 0 … N: position = encoder reading [m or rad],
                                                  velocity = backward difference [m/s], effort = motor force
                                                  applied over [t_(k-1), t_k) [N] (zeros at k = 0)
/joint_commands    sensor_msgs/msg/JointState     controller, ticks 0 … N−1: effort = command [command units],
                                                  header.stamp = t_k of the measurement it answers
/reference/joint   trajectory_msgs/msg/JointTrajectory  trajectory, chunks streamed ahead: header.stamp = t of
/reference/task    trajectory_msgs/msg/JointTrajectory  the first point, point j at time_from_start = j · Ts,
                                                  positions/velocities/accelerations (joint q1… / the
                                                  platform's task axes, Platform.task_axes)
/parasync/truth    sensor_msgs/msg/JointState     plant (simulation only: no rig has it; plant ``publish_truth``),
                                                  ticks 0 … N: names q1 … qn then the task axes, position = the
                                                  true joint positions IK(x(t_k)) then the true pose x(t_k)
/parasync/events   std_msgs/msg/String            every node, JSON objects {"event": …, "node": …, …}
/diagnostics       diagnostic_msgs/msg/DiagnosticArray  plant, every graph.diagnostics_every ticks: servo loop,
                                                  amplifiers, following error, active faults
"""
from __future__ import annotations

import re
from dataclasses import dataclass

CLOCK = '/clock'
JOINT_STATES = 'joint_states'
JOINT_COMMANDS = 'joint_commands'
REFERENCE_JOINT = 'reference/joint'
REFERENCE_TASK = 'reference/task'
TRUTH = 'parasync/truth'
EVENTS = 'parasync/events'
DIAGNOSTICS = 'diagnostics'

TYPES: dict[str, str] = {
    CLOCK: 'rosgraph_msgs/msg/Clock',
    JOINT_STATES: 'sensor_msgs/msg/JointState',
    JOINT_COMMANDS: 'sensor_msgs/msg/JointState',
    REFERENCE_JOINT: 'trajectory_msgs/msg/JointTrajectory',
    REFERENCE_TASK: 'trajectory_msgs/msg/JointTrajectory',
    TRUTH: 'sensor_msgs/msg/JointState',
    EVENTS: 'std_msgs/msg/String',
    DIAGNOSTICS: 'diagnostic_msgs/msg/DiagnosticArray',
}


@dataclass(frozen=True)
class Qos:
    """A QoS profile as data: reliability 'reliable'|'best_effort', durability 'volatile'|'transient_local'."""

    depth: int
    reliability: str = 'reliable'
    durability: str = 'volatile'


#: Reliable keep-last queues on the data path. The lock-step loop never has more than a few messages in flight
#: between plant and controller; the depth is for the recorder, which must never lose one: a reliable writer
#: drops unacknowledged samples beyond its depth. 1000 keeps 0.1 s of 10 kHz ticks; 10000 costs ≈ 10 %
#: ticks/s in the lock-step loop (measured: 445 vs 479 ticks/s at depth 10000 vs 100).
DATA_QOS = Qos(depth=1000)
#: Events are latched so that a late-joining recorder still gets the run's start-up events.
EVENTS_QOS = Qos(depth=1000, durability='transient_local')
#: /clock: published reliable and volatile (the recorder gets every sample); rclpy's
#: TimeSource subscribes best-effort with depth 1, which a reliable publisher serves too (it only needs the latest).
CLOCK_QOS = Qos(depth=1000)

QOS: dict[str, Qos] = {t: DATA_QOS for t in TYPES} | {CLOCK: CLOCK_QOS, EVENTS: EVENTS_QOS}

#: The per-tick streams (one message per servo tick, /clock every graph.clock_every ticks): what the lock-step
#: loop's speed depends on. The recorder reads them best-effort by default (recorder ``stream_reliability``).
STREAMS = (CLOCK, JOINT_STATES, JOINT_COMMANDS, TRUTH)


def joint_names(n: int) -> list[str]:
    """Joint names q1 … qn, as in /joint_states."""
    return [f'q{i + 1}' for i in range(n)]


def tick_ns(servo_period: float) -> int:
    """One servo period in integer nanoseconds."""
    return round(servo_period * 1e9)


def truth_names(n: int, task_axes) -> list[str]:
    """The names of /parasync/truth: the joints q1 … qn, then the task axes."""
    return joint_names(n) + list(task_axes)


#: A namespace as ``__ns`` takes it: absolute, tokens of letters, digits and underscores not starting with a digit.
NAMESPACE = re.compile(r'/|(/[A-Za-z_][A-Za-z0-9_]*)+')


def check_namespace(namespace: str) -> str:
    """``namespace`` ('' or '/' for none) as '' or '/a/b'; ValueError naming it if ``__ns`` would refuse it."""
    if namespace in ('', '/'):
        return ''
    if not NAMESPACE.fullmatch(namespace):
        raise ValueError(f'namespace {namespace!r}: expected /name[/name…] (letters, digits, _; no digit first)')
    return namespace


def resolve(name: str, namespace: str = '') -> str:
    """The fully qualified name of table name ``name`` in a cabinet under ``namespace`` (/clock remapped below it)."""
    return f"{check_namespace(namespace)}/{name.removeprefix('/')}"


def ros_args(namespace: str) -> list[str]:
    """The ``--ros-args`` arguments that put a node of a cabinet under ``namespace`` (none for '')."""
    ns = check_namespace(namespace)
    return ['-r', f'__ns:={ns}', '-r', f'{CLOCK}:={resolve(CLOCK, ns)}'] if ns else []


def recorded_as(channel: str, name: str) -> bool:
    """Whether a bag's ``channel`` (a resolved name) is table name ``name`` of a cabinet in any namespace: the
    name itself, or the name below a namespace (/cab1/joint_states, /cab1/clock)."""
    return ('/' + channel.removeprefix('/')).endswith('/' + name.removeprefix('/'))


def table_name(channel: str, names=None) -> str | None:
    """The table name (of ``names``, default every topic) a bag's ``channel`` was recorded as, or None."""
    return next((n for n in (TYPES if names is None else names) if recorded_as(channel, n)), None)
