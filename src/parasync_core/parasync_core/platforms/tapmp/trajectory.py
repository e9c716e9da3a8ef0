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

"""The TAPMP reference (000 Sections 5.2 and 6.2): an XZ circle centred at (0, −0.01) m of radius 0.01 m and a 5°
sine on B. The paper states neither the circle's start angle nor the B phase. Defaults chosen here:

    X = c_X + r sin θ,  Z = c_Z + r cos θ,  θ = 2π f t + θ₀,  θ₀ = 0
    B = A sin(2π f_B t + φ_B),  φ_B = 0

so at t = 0 the platform is at its home pose x = (0, 0, 0) (the top of the circle) with velocity
(2π f r, 0, 2π f_B A). The plant starts on the trajectory with that velocity by default
(``plant.start: on_trajectory``); starting at rest instead gives a start transient that dominates the MAE.
"""
from __future__ import annotations

import math
from typing import NamedTuple

from ...elementary import cos, sin
from ...kernels import kernel


class CircleSine(NamedTuple):
    """XZ circle plus a sine on B; angles in rad, frequencies in Hz, lengths in m."""

    center_x: float = 0.0
    center_z: float = -0.01
    radius: float = 0.01
    frequency: float = 0.4
    circle_phase: float = 0.0
    b_amplitude: float = math.radians(5.0)
    b_frequency: float = 0.4
    b_phase: float = 0.0


@kernel
def path(t: float, tp, x, xd, xdd) -> None:
    """Slot ``path``: x_d, ẋ_d, ẍ_d at time ``t`` [s]."""
    w = 2.0 * math.pi * tp.frequency
    wb = 2.0 * math.pi * tp.b_frequency
    th = w * t + tp.circle_phase
    ph = wb * t + tp.b_phase
    r, A = tp.radius, tp.b_amplitude
    st, ct, sp, cp = sin(th), cos(th), sin(ph), cos(ph)
    x[0], x[1], x[2] = tp.center_x + r * st, tp.center_z + r * ct, A * sp
    xd[0], xd[1], xd[2] = r * w * ct, -r * w * st, A * wb * cp
    xdd[0], xdd[1], xdd[2] = -r * (w * w) * st, -r * (w * w) * ct, -A * (wb * wb) * sp
