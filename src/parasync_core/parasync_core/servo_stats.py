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

"""Servo-loop timing statistics of a real-time run, as controller_manager reports them (pure, no clock read).

Per tick the caller passes the scheduled start, the actual start and the end of the tick's work (wall
seconds); commands that arrived after their deadline and ticks without a fresh command are counted too.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass
class ServoStats:
    period: float
    ticks: int = 0
    overruns: int = 0            # the tick's work ended after the next tick was due
    late_commands: int = 0       # commands that arrived after the tick they were meant for had passed
    missed_commands: int = 0     # ticks applied with a held (stale) command
    jitter_sum: float = 0.0      # Σ |actual start − scheduled start| [s]
    jitter_max: float = 0.0
    busy_max: float = 0.0        # longest work of a tick [s]

    def tick(self, scheduled: float, started: float, finished: float) -> None:
        jitter = abs(started - scheduled)
        self.ticks += 1
        self.jitter_sum += jitter
        self.jitter_max = max(self.jitter_max, jitter)
        self.busy_max = max(self.busy_max, finished - started)
        if finished > scheduled + self.period:
            self.overruns += 1

    def summary(self) -> dict:
        n = max(self.ticks, 1)
        return {'servo_period': self.period, 'ticks': self.ticks, 'overruns': self.overruns,
                'late_commands': self.late_commands, 'missed_commands': self.missed_commands,
                'jitter_mean_us': 1e6 * self.jitter_sum / n, 'jitter_max_us': 1e6 * self.jitter_max,
                'busy_max_us': 1e6 * self.busy_max}
