"""Integer-nanosecond sim stamps ↔ builtin_interfaces messages (tick k ↔ k · round(Ts · 1e9) ns)."""
from __future__ import annotations

from builtin_interfaces.msg import Duration, Time


def time_msg(ns: int) -> Time:
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def duration_msg(ns: int) -> Duration:
    return Duration(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def ns_of(stamp) -> int:
    """Nanoseconds of a Time or Duration message."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def tick_of(stamp, tick_ns: int) -> int:
    """Tick index of a stamp."""
    return tick_of_ns(ns_of(stamp), tick_ns)


def tick_of_ns(ns: int, tick_ns: int) -> int:
    """Tick index of a stamp in integer nanoseconds."""
    return round(ns / tick_ns)
