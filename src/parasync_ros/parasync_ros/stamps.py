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
