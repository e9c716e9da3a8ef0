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

"""The drive train of one joint, for every platform: amplifier, gear, friction.

    effort  = r · clip(k u, ±τ_max)               amplifier in torque/force mode, then the gear (r = 1: direct drive)
    resist  = c_v q̇ + F_c tanh(q̇ / v_s)           viscous + smooth Coulomb friction, opposing the motion

Units per platform: linear motors commanded in force take k = κ [N per command unit] and r = 1 (effort and
friction in N at the motor); geared servos on analog amplifiers in torque mode take volts, k = k_V [N·m/V] at the
motor and r the gear ratio (effort and friction in N·m at the joint). The parameters come from
:class:`parasync_core.sim.plant.PlantParams`.
"""
from __future__ import annotations

from ..elementary import tanh
from ..kernels import clip, kernel


@kernel
def amplifier(u: float, i: int, p) -> float:
    """Effort of joint ``i`` [N or N·m at the joint] for the amplifier input ``u`` [command units]."""
    return p.ratio[i] * clip(p.gain[i] * u, -p.limit[i], p.limit[i])


@kernel
def friction(qd: float, i: int, p) -> float:
    """Friction of joint ``i`` at joint rate ``qd``, opposing it [N or N·m]; the tanh is skipped where F_c = 0."""
    r = p.viscous[i] * qd
    if p.coulomb[i] != 0.0:
        r = r + p.coulomb[i] * tanh(qd / p.coulomb_velocity)
    return r
