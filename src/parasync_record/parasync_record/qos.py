"""QoS of :mod:`parasync_core.topics` as rosbag2 metadata YAML (ROS-free; rclpy profiles:
:func:`parasync_ros.qos.to_rclpy`)."""
from __future__ import annotations

from typing import Any

import yaml

from parasync_core.topics import Qos

#: How Fast DDS reports an infinite deadline / lifespan / lease duration in offered profiles.
INFINITE = {'sec': 2147483647, 'nsec': 4294967295}

_RELIABILITY = ('reliable', 'best_effort')
_DURABILITY = ('volatile', 'transient_local')


def _check(qos: Qos) -> None:
    if qos.reliability not in _RELIABILITY:
        raise ValueError(f'reliability must be one of {_RELIABILITY}, got {qos.reliability!r}')
    if qos.durability not in _DURABILITY:
        raise ValueError(f'durability must be one of {_DURABILITY}, got {qos.durability!r}')
    if qos.depth < 1:
        raise ValueError(f'depth must be ≥ 1, got {qos.depth}')


def offered_qos_profile(qos: Qos) -> dict[str, Any]:
    """One offered profile as rosbag2 (metadata version 9, Jazzy) writes it: policies by name."""
    _check(qos)
    return {
        'history': 'keep_last',
        'depth': int(qos.depth),
        'reliability': qos.reliability,
        'durability': qos.durability,
        'deadline': dict(INFINITE),
        'lifespan': dict(INFINITE),
        'liveliness': 'automatic',
        'liveliness_lease_duration': dict(INFINITE),
        'avoid_ros_namespace_conventions': False,
    }


def offered_qos_profiles_yaml(qos: Qos) -> str:
    """The channel metadata value ``offered_qos_profiles``: a YAML list with the one publisher profile."""
    return yaml.safe_dump([offered_qos_profile(qos)], sort_keys=False, default_flow_style=False)


def parse_offered_qos_profiles(text: str) -> list[dict[str, Any]]:
    """The list of profiles in an ``offered_qos_profiles`` YAML string ('' → [])."""
    data = yaml.safe_load(text) if text else None
    return list(data or [])
