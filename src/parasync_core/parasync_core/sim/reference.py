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

"""The reference every run tracks: task and joint motion at every tick t_k = k Ts, computed by the kernels (the
trajectory node streams exactly these arrays, so graph and in-process runs track identical numbers)."""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .. import kernels
from ..kernels import kernel
from .slots import joint_motion, path


class Reference(NamedTuple):
    """(N, ·) arrays: t_k, task x, ẋ, ẍ and joint q, q̇, q̈ of every tick."""

    t: np.ndarray
    x: np.ndarray
    xd: np.ndarray
    xdd: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray


@kernel
def reading_before(q: float, qd: float, qdd: float, t: float) -> float:
    """q − t q̇ + ½ t² q̈: where a joint at ``q`` moving with q̇, q̈ was ``t`` seconds earlier (second-order
    Taylor polynomial; what a flying start assumes of the readings before the first)."""
    return q - t * qd + 0.5 * (t * t) * qdd


@kernel
def fill(tp, geometry, servo_period: float, ref, ws) -> None:
    """Every row of ``ref``: t_k = k Ts, the path at t_k and its joint motion with the nominal geometry."""
    for k in range(ref.t.shape[0]):
        t = k * servo_period
        ref.t[k] = t
        path(t, tp, ref.x[k], ref.xd[k], ref.xdd[k])
        joint_motion(ref.x[k], ref.xd[k], ref.xdd[k], geometry, ref.q[k], ref.qd[k], ref.qdd[k], ws)


def reference_arrays(setup, engine: str = 'numpy') -> Reference:
    """The reference of a :class:`~parasync_core.setups.ReferenceSetup` (either engine: the same numbers)."""
    p = setup.platform
    N, n, m = setup.ticks, p.n_joints, p.task_dims
    ref = Reference(np.zeros(N), *(np.zeros((N, m)) for _ in range(3)), *(np.zeros((N, n)) for _ in range(3)))
    k = kernels.build(engine, {'fill': fill}, p.kernels, f'{p.name}_reference')['fill']
    k(setup.trajectory, setup.geometry, setup.servo_period, ref, np.zeros(max(p.workspace, 1)))
    return ref
