"""Sim stamps of builtin_interfaces messages → integer nanoseconds and ticks (tick k ↔ k · round(Ts · 1e9) ns);
the other way is :mod:`parasync_core.wire`'s."""
from __future__ import annotations


def ns_of(stamp) -> int:
    """Nanoseconds of a Time or Duration message."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def tick_of(stamp, tick_ns: int) -> int:
    """Tick index of a stamp."""
    return tick_of_ns(ns_of(stamp), tick_ns)


def tick_of_ns(ns: int, tick_ns: int) -> int:
    """Tick index of a stamp in integer nanoseconds."""
    return round(ns / tick_ns)
