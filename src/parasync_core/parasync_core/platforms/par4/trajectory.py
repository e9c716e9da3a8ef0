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

"""The Par4 reference (001 Section 4.2): "a circle trajectory, as calculated using expression (38) … 40 s …
operating frequency 0.2π … radius 100 mm". Expression 38 is missing from the paper; the choice made here:

    X = c_X + r cos(ω t + φ),  Y = c_Y + r sin(ω t + φ),  Z = c_Z,  θ = θ₀

a horizontal circle, ω = 0.2π rad/s (one turn per 10 s, four in 40 s), centred at (0, −h/2, −0.5) m: at
Y = −h/2 the four ball pairs sit symmetrically about the base axis, so the four joints follow the same angle
profile a quarter turn apart (q between 6° and 35° below the horizontal at Z = −0.5 m, well inside the
workspace), and θ₀ = 0.
"""
from __future__ import annotations

import math
from typing import NamedTuple

from ...elementary import cos, sin
from ...kernels import kernel


class Circle(NamedTuple):
    """Horizontal circle at constant height and platform angle; lengths in m, angles in rad, ω in rad/s."""

    center_x: float = 0.0
    center_y: float = -0.04
    center_z: float = -0.5
    radius: float = 0.1
    angular_frequency: float = 0.2 * math.pi
    phase: float = 0.0
    theta: float = 0.0

    @property
    def period(self) -> float:
        """One turn [s] (2π / ω; very long for ω → 0)."""
        return 2.0 * math.pi / max(self.angular_frequency, 1e-12)


@kernel
def path(t: float, tp, x, xd, xdd) -> None:
    """Slot ``path``: P_d, Ṗ_d, P̈_d = (X, Y, Z, θ) and their rates at time ``t`` [s]."""
    w, r = tp.angular_frequency, tp.radius
    c, s = cos(w * t + tp.phase), sin(w * t + tp.phase)
    x[0], x[1], x[2], x[3] = tp.center_x + r * c, tp.center_y + r * s, tp.center_z, tp.theta
    xd[0], xd[1], xd[2], xd[3] = -r * w * s, r * w * c, 0.0, 0.0
    xdd[0], xdd[1], xdd[2], xdd[3] = -r * w * w * c, -r * w * w * s, 0.0, 0.0
