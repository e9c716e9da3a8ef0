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

"""The slots: what a platform and a control law plug into the generic per-tick code.

Each stub documents one signature; :func:`parasync_core.kernels.bind` replaces it by the implementation of the
platform or law being run. Structs (:mod:`parasync_core.structs`) carry the state and the parameters; buffers
are 1-D float64 arrays; n is the number of joints, m the number of task coordinates, y = (x, ẋ) the plant's state
of length 2m. SI units.
"""
from __future__ import annotations

from ..kernels import slot


# --- platform ---------------------------------------------------------------------------------------------

@slot
def joint_positions(x, body, q) -> None:
    """q ← IK(x): the joint positions [m or rad] of task pose ``x`` (the first m entries are read) with the
    geometry in ``body`` (the plant's true rig; the encoders read these)."""
    raise NotImplementedError


@slot
def derivative(ps, p, y, out) -> None:
    """out ← ẏ at y = (x, ẋ): the equations of motion under the constant joint efforts ``ps.effort`` [N or N·m],
    the drive-train friction of ``p`` (:func:`parasync_core.sim.actuation.friction`) and the extra joint damping
    ``ps.damping`` [N·s/m or N·m·s/rad; zero unless the amplifiers brake]. ``p``: the plant parameters (``p.body``
    the platform's); ``ps.ws``: the platform's scratch."""
    raise NotImplementedError


@slot
def path(t, tp, x, xd, xdd) -> None:
    """x, ẋ, ẍ ← the desired task motion at time ``t`` [s] of trajectory parameters ``tp``."""
    raise NotImplementedError


@slot
def joint_motion(x, xd, xdd, geometry, q, qd, qdd, ws) -> None:
    """q, q̇, q̈ ← IK(x), K(x) ẋ, K(x) ẍ + κ(x, ẋ): the joint motion of a task motion, with the cabinet's
    nominal ``geometry``."""
    raise NotImplementedError


@slot
def dynamics_compensation(model, cs, q, ref, out) -> None:
    """out ← u_d = J⁻ᵀ(x) (M(x) ẍ_d + C(x, ẋ) ẋ_d + G(x)) in command units at the pose x the encoders ``q`` imply
    (000 eq. 26; the platform's form of it), with the controller's nominal ``model``; ẋ from the backward
    differences ``cs.qd``, the reference row ``ref`` (task ``ref.x``, ``ref.xd``, ``ref.xdd``). ``cs.pose``,
    ``cs.ws``: the controller's scratch (a platform may keep its forward-kinematics warm start there)."""
    raise NotImplementedError


# --- control law ------------------------------------------------------------------------------------------

@slot
def shape(g, cs, dt) -> None:
    """cs.E, cs.Ed, cs.c ← the shaped errors of the tracking errors cs.e, cs.ed (the law's error shaping)."""
    raise NotImplementedError


@slot
def feedback(g, cs, u) -> None:
    """u ← the feedback command of the shaped errors cs.E, cs.Ed, cs.c (gains ``g``)."""
    raise NotImplementedError


@slot
def compensate(g, model, cs, ref, q, u) -> None:
    """u ← u + the law's compensation term (none, model-based dynamics, time-delay estimation): ``cs`` holds the
    backward differences ``cs.qd``, ``cs.qdd`` and the previous command ``cs.u_prev``, ``ref`` this tick's
    reference row."""
    raise NotImplementedError
