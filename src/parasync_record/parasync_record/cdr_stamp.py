"""The builtin_interfaces/Time at the start of a CDR-serialized message, without deserializing it.

Valid for types whose first field is a Time or a Header (std_msgs/Header starts with its stamp):
sensor_msgs/JointState, trajectory_msgs/JointTrajectory, rosgraph_msgs/Clock, …
"""
from __future__ import annotations

import struct

_LE = struct.Struct('<iI')
_BE = struct.Struct('>iI')

#: Types whose serialized form starts with a Time (directly or as header.stamp).
STAMPED_TYPES = frozenset({
    'rosgraph_msgs/msg/Clock', 'sensor_msgs/msg/JointState', 'trajectory_msgs/msg/JointTrajectory',
    'std_msgs/msg/Header', 'builtin_interfaces/msg/Time'})


def stamp_ns(data: bytes) -> int:
    """sec · 1e9 + nanosec of the Time after the 4-byte encapsulation header (CDR, little or big endian).

    Raises ValueError if the data is too short or the encapsulation is not plain/parameter-list CDR.
    """
    if len(data) < 12:
        raise ValueError(f'CDR message too short for a stamp: {len(data)} bytes')
    kind = data[1]  # representation id 0x0000 CDR_BE, 0x0001 CDR_LE, 0x0002/0x0003 PL_CDR_BE/LE
    if data[0] != 0 or kind > 3:
        raise ValueError(f'not a CDR encapsulation header: {bytes(data[:4]).hex()}')
    sec, nanosec = (_LE if kind & 1 else _BE).unpack_from(data, 4)
    return sec * 1_000_000_000 + nanosec
