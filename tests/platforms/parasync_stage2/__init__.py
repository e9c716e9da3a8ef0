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

"""A test-only ParaSync platform: a dual-drive gantry (one beam, two linear motors, a classic synchronization rig).

It lives outside ``src/`` and registers itself through the entry-point group ``parasync.platforms`` (the
``parasync_stage2-1.0.dist-info`` beside this folder): ``tests/test_platform_registry.py`` proves that a robot is
one folder plus one registration, run in-process and through the node graph without editing a file of ``src/``.

Task x = (Y, θ): beam position [m] and yaw [rad]; joints q = (q1, q2): the two motors [m], w apart along the beam,
small angles: q1 = Y + (w/2) θ, q2 = Y − (w/2) θ. Energy ½ m Ẏ² + ½ I θ̇² + ½ m_c (q̇1² + q̇2²) gives the constant
M = diag(m, I) + Jᵀ diag(m_c, m_c) J = diag(m + 2 m_c, I + m_c w²/2); horizontal, so no gravity, no Coriolis.
Commands are motor forces [N], as on the TAPMP.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from parasync_core.elementary import cos, sin
from parasync_core.kernels import kernel
from parasync_core.params.declare import JOINTS, Declarations, Param
from parasync_core.platforms import Platform, Units
from parasync_core.sim.actuation import friction
from parasync_core.structs import Struct


class Sines(NamedTuple):
    amplitude: float            # m
    frequency: float            # Hz
    yaw_amplitude: float        # rad
    yaw_frequency: float        # Hz


class Geometry(NamedTuple):
    w: float                    # m, motor spacing


def body(m: float, I: float, w: float, mc: float) -> Struct:
    return Struct('Stage2Body', m=float(m), I=float(I), w=float(w), mc=float(mc))


@kernel
def joint_positions(x, b, q) -> None:
    q[0] = x[0] + 0.5 * b.w * x[1]
    q[1] = x[0] - 0.5 * b.w * x[1]


@kernel
def derivative(ps, p, y, out) -> None:
    """ẍ = M⁻¹ Jᵀ (f − friction(q̇) − damping q̇), q̇ = J ẋ."""
    b = p.body
    h = 0.5 * b.w
    qd0 = y[2] + h * y[3]
    qd1 = y[2] - h * y[3]
    f0 = ps.effort[0] - friction(qd0, 0, p) - ps.damping[0] * qd0
    f1 = ps.effort[1] - friction(qd1, 1, p) - ps.damping[1] * qd1
    out[0], out[1] = y[2], y[3]
    out[2] = (f0 + f1) / (b.m + 2.0 * b.mc)
    out[3] = h * (f0 - f1) / (b.I + b.mc * b.w * b.w * 0.5)


@kernel
def path(t, tp, x, xd, xdd) -> None:
    w, v = 2.0 * math.pi * tp.frequency, 2.0 * math.pi * tp.yaw_frequency
    s, c, sv, cv = sin(w * t), cos(w * t), sin(v * t), cos(v * t)
    x[0], xd[0], xdd[0] = tp.amplitude * s, tp.amplitude * w * c, -tp.amplitude * (w * w) * s
    x[1], xd[1], xdd[1] = tp.yaw_amplitude * sv, tp.yaw_amplitude * v * cv, -tp.yaw_amplitude * (v * v) * sv


@kernel
def joint_motion(x, xd, xdd, geometry, q, qd, qdd, ws) -> None:
    h = 0.5 * geometry.w
    q[0], q[1] = x[0] + h * x[1], x[0] - h * x[1]
    qd[0], qd[1] = xd[0] + h * xd[1], xd[0] - h * xd[1]
    qdd[0], qdd[1] = xdd[0] + h * xdd[1], xdd[0] - h * xdd[1]


@kernel
def dynamics_compensation(model, cs, q, ref, out) -> None:
    """u_d = J⁻ᵀ M ẍ_d (000 eq. 26 for this rig: constant M, no C, no G)."""
    b = model
    uY = (b.m + 2.0 * b.mc) * ref.xdd[0]
    uT = (b.I + b.mc * b.w * b.w * 0.5) * ref.xdd[1]
    out[0] = 0.5 * uY + uT / b.w
    out[1] = 0.5 * uY - uT / b.w


BODY = {'m': ('kg', 'beam mass', 8.0), 'I': ('kg·m²', 'beam yaw inertia', 0.6), 'w': ('m', 'motor spacing', 0.8),
        'mc': ('kg', 'carriage mass per motor', 1.5)}


def _body(prefix: str) -> list[Param]:
    return [Param(f'{prefix}.{k}', 'double', d, u, f'{prefix}: {meaning}', low=0.0, open_low=True)
            for k, (u, meaning, d) in BODY.items()]


SHARED = Declarations.of([
    Param('trajectory.amplitude', 'double', 0.05, 'm', 'beam stroke amplitude', low=0.0),
    Param('trajectory.frequency', 'double', 0.5, 'Hz', 'beam frequency', low=0.0),
    Param('trajectory.yaw_amplitude_deg', 'double', 0.05, 'deg', 'yaw amplitude', low=0.0, high=5.0),
    Param('trajectory.yaw_frequency', 'double', 1.0, 'Hz', 'yaw frequency', low=0.0),
])
PLANT = Declarations.of(_body('body') + [
    Param('force_limit', 'double_array', math.inf, 'N', 'amplifier saturation', low=0.0, open_low=True, size=JOINTS,
          finite=False),
    Param('encoder_lsb', 'double', 0.0, 'm', 'encoder resolution', low=0.0)])
CONTROLLER = Declarations.of(_body('model'))
TRAJECTORY = Declarations.of([Param('w', 'double', 0.8, 'm', 'nominal motor spacing of q_d = IK(x_d)', low=0.0,
                                    open_low=True)])


def plant_body(r):
    return body(*(r(f'body.{k}') for k in BODY)), (1.0, 1.0), r('force_limit'), (1.0, 1.0), r('encoder_lsb')


def path_from(r) -> Sines:
    return Sines(r('trajectory.amplitude'), r('trajectory.frequency'), math.radians(r('trajectory.yaw_amplitude_deg')),
                 r('trajectory.yaw_frequency'))


def command_mass_matrix(model: Struct, x) -> np.ndarray:
    J = np.array([[1.0, 0.5 * model.w], [1.0, -0.5 * model.w]])
    M = np.diag([model.m + 2 * model.mc, model.I + model.mc * model.w ** 2 / 2])
    Ji = np.linalg.inv(J)
    return Ji.T @ M @ Ji


def check_poses(tp: Sines) -> list[np.ndarray]:
    out = []
    for t in np.linspace(0.0, 2.0, 16).tolist():
        x = np.zeros(2)
        path(t, tp, x, np.zeros(2), np.zeros(2))
        out.append(x)
    return out


def task_errors(x_ref, q_meas, info) -> np.ndarray:
    q = np.asarray(q_meas)
    return np.asarray(x_ref) - np.stack([(q[:, 0] + q[:, 1]) / 2, (q[:, 0] - q[:, 1]) / info['w']], -1)


PLATFORM = Platform(
    name='stage2', title='Dual-drive gantry (test platform)', n_joints=2, task_axes=('Y', 'theta'),
    units=Units(joint='m', command='N', effort='N', task=('m', 'rad'), display=('µm', 1e6),
                task_display=(('µm', 1e6), ('µrad', 1e6))),
    divergence=1e-3,
    kernels={'joint_positions': joint_positions, 'derivative': derivative, 'path': path,
             'joint_motion': joint_motion, 'dynamics_compensation': dynamics_compensation},
    workspace=1, shared=SHARED, plant=PLANT, controller=CONTROLLER, trajectory=TRAJECTORY,
    defaults={'servo_period': 1e-3, 'chunk_points': 100},
    plant_body=plant_body, path=path_from, geometry=lambda r: Geometry(r('w')),
    model=lambda r: body(*(r(f'model.{k}') for k in BODY)), command_mass_matrix=command_mass_matrix,
    check_path=lambda r, tp: None, check_poses=check_poses, run_info=lambda b: {'w': b.w},
    task_errors=task_errors,
)
