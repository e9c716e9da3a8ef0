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

"""QoS profiles in rosbag2's metadata form (version 9, Jazzy: policies by name, durations as sec / nsec). ROS-free;
rclpy profiles: :func:`parasync_ros.qos.to_rclpy`."""
from __future__ import annotations

from typing import Any

from parasync_core.topics import Qos

#: An infinite deadline / lifespan / lease duration, as rmw reports it (RMW_DURATION_INFINITE: 2⁶³ − 1 ns).
INFINITE_NS = 2**63 - 1
NS = 1_000_000_000

_RELIABILITY = ('reliable', 'best_effort')
_DURABILITY = ('volatile', 'transient_local')


def _duration(ns: int) -> dict[str, int]:
    sec, nsec = divmod(int(ns), NS)
    return {'sec': sec, 'nsec': nsec}


def offered_profile(history: str, depth: int, reliability: str, durability: str, deadline_ns: int = INFINITE_NS,
                    lifespan_ns: int = INFINITE_NS, liveliness: str = 'automatic',
                    liveliness_lease_duration_ns: int = INFINITE_NS,
                    avoid_ros_namespace_conventions: bool = False) -> dict[str, Any]:
    """One offered profile as rosbag2 writes it (policy names lower case, e.g. ``keep_last``, ``unknown``)."""
    return {
        'history': history,
        'depth': int(depth),
        'reliability': reliability,
        'durability': durability,
        'deadline': _duration(deadline_ns),
        'lifespan': _duration(lifespan_ns),
        'liveliness': liveliness,
        'liveliness_lease_duration': _duration(liveliness_lease_duration_ns),
        'avoid_ros_namespace_conventions': bool(avoid_ros_namespace_conventions),
    }


def profile_of(qos: Qos) -> dict[str, Any]:
    """The profile a publisher with the project's ``qos`` offers (what the in-process export writes, having no
    publishers to ask; the recorder records what the publishers' endpoints report)."""
    if qos.reliability not in _RELIABILITY:
        raise ValueError(f'reliability must be one of {_RELIABILITY}, got {qos.reliability!r}')
    if qos.durability not in _DURABILITY:
        raise ValueError(f'durability must be one of {_DURABILITY}, got {qos.durability!r}')
    if qos.depth < 1:
        raise ValueError(f'depth must be ≥ 1, got {qos.depth}')
    return offered_profile('keep_last', qos.depth, qos.reliability, qos.durability)
