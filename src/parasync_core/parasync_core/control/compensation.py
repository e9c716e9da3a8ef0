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

"""Compensation terms added to the feedback (the compensation parts of the laws): none, the platform's model-based
dynamics compensation, or time-delay estimation."""
from __future__ import annotations

import numpy as np

from ..kernels import kernel
from ..structs import Struct
from ..sim.slots import dynamics_compensation


def no_gains() -> Struct:
    return Struct('NoGains', none=0.0)


def dynamics_gains(K) -> Struct:
    """K_T, the feedforward gain [1] (000 eq. 25, 38)."""
    return Struct('Dynamics', K=np.asarray(K, dtype=float))


def time_delay_gains(M_bar) -> Struct:
    """M̄ [command unit per m/s² or rad/s²] (001 eq. 19)."""
    return Struct('TimeDelay', M_bar=np.asarray(M_bar, dtype=float))


@kernel
def none(g, model, cs, ref, q, u) -> None:
    """u_comp = 0 (PD, SPD)."""
    for i in range(len(u)):
        u[i] = u[i] + 0.0


@kernel
def dynamics(g, model, cs, ref, q, u) -> None:
    """u_comp = K_T u_d with the platform's u_d = J⁻ᵀ(x)(M(x) ẍ_d + C(x, ẋ) ẋ_d + G(x)) at x = FK(q)
    (000 eq. 25–26, 38–39; the ``dynamics_compensation`` slot)."""
    dynamics_compensation(model, cs, q, ref, cs.comp)
    for i in range(len(u)):
        u[i] = u[i] + g.K[i] * cs.comp[i]


@kernel
def time_delay(g, model, cs, ref, q, u) -> None:
    """u_comp = M̄ q̈_d + N̂, N̂ = τ_(t−L) − M̄ q̈_(t−L) with L = Ts (001 eq. 19, 22).

    τ_(t−L) is the previous command after the controller's own saturation, q̈_(t−L) the backward second
    difference (q_k − 2 q_(k−1) + q_(k−2)) / Ts². Eq. 23 as printed multiplies the TDE term by M̄ a second time;
    eq. 19 and 22 (τ = M̄ u + N̂) show that is a typo, and this follows eq. 19/22. With the feedback gains set to
    M̄ K_P*, M̄ K_D*, this compensation completes SPD–TDE: τ = M̄ (q̈_d + K_D* Ė + K_P* E) + N̂.

    001 does not say what τ_(t−L) is on the first tick. From rest it is 0 (nothing was commanded). On a flying
    start (``cs.counters[2]``, :mod:`.controller`) it is the command that holds the controller's nominal model on
    the reference: the platform's u_d = J⁻ᵀ(x)(M(x) ẍ_d + C(x, ẋ) ẋ_d + G(x)) at the first reading (the
    ``dynamics_compensation`` slot; it reads the task reference, so these laws need it). N̂ then starts at the
    model's estimate of what gravity and the motion need instead of 0; friction and the model's errors are left
    for the estimation to pick up, from tick 1 on.
    """
    if cs.counters[2] == 1:
        dynamics_compensation(model, cs, q, ref, cs.u_prev)
    for i in range(len(u)):
        u[i] = u[i] + (g.M_bar[i] * ref.qdd[i] + cs.u_prev[i] - g.M_bar[i] * cs.qdd[i])


def tde_condition(M: np.ndarray, M_bar) -> float:
    """‖I − M⁻¹ M̄‖₂ (001 eq. 25, the stability condition of Hsia and Gao [37]; the TDE needs it < 1).

    Eq. 25 as printed reads ‖I − M⁻¹M‖, which is 0 for any M: the bar of M̄ is lost, restored here. ``M`` is
    the robot's joint-space inertia in command units (command per rad/s² or m/s²), ``M_bar`` the diagonal of M̄;
    the norm is the spectral norm (largest singular value). A start-up check, not per-tick code.
    """
    return float(np.linalg.norm(np.eye(len(M_bar)) - np.linalg.solve(M, np.diag(M_bar)), 2))
