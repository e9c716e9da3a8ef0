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

"""The three-axis parallel motion platform (TAPMP) of Zhou, Gao & Zhang, Actuators 2024, 13, 166 (seed 000):
three linear motors on a common stator, a PMAC cabinet closing the loop at 10 kHz, a 100 nm grating.

kinematics (eq. 1–4), dynamics (eq. 5–14, 26), trajectory (Section 5.2), params (its keys), report (Tables 1–3).
"""
from __future__ import annotations

import numpy as np

from ... import kernels
from ..base import Platform, Units
from . import dynamics, kinematics, params, report, trajectory


def run_info(body) -> dict:
    """What the analysis needs of the rig (``body``: the plant's): the platform width for FK(q) (eq. 1)."""
    return {'L1': body.L1}


def task_errors(x_ref: np.ndarray, q_meas: np.ndarray, info: dict) -> np.ndarray:
    """x_d − FK(q) per tick [m, m, rad] (the pose the encoders imply; NaN where they admit none). FK runs compiled
    (:func:`kinematics.forward_all`; the same numbers as in CPython, :mod:`parasync_core.kernels`): ≈ 1 µs a
    tick instead of ≈ 14 µs, most of a sweep run's time otherwise."""
    q = np.ascontiguousarray(q_meas, dtype=float).reshape(-1, 3)
    x = np.empty_like(q)
    kernels.build('numba', {'forward_all': kinematics.forward_all}, {}, 'tapmp_fk')['forward_all'](q, info['L1'], x)
    return np.asarray(x_ref) - x


PLATFORM = Platform(
    name='tapmp',
    title='TAPMP (000): three linear motors on a common stator, PMAC at 10 kHz',
    n_joints=3,
    task_axes=('X', 'Z', 'B'),
    units=Units(joint='m', command='N', effort='N', task=('m', 'm', 'rad'), display=('µm', 1e6),
                task_display=(('µm', 1e6), ('µm', 1e6), ('µrad', 1e6))),
    divergence=1e-3,
    kernels={'joint_positions': kinematics.joint_positions, 'derivative': dynamics.derivative,
             'path': trajectory.path, 'joint_motion': kinematics.joint_motion,
             'dynamics_compensation': dynamics.dynamics_compensation},
    workspace=dynamics.WORKSPACE,
    shared=params.SHARED, plant=params.PLANT, controller=params.CONTROLLER, trajectory=params.TRAJECTORY,
    defaults={'servo_period': 1e-4, 'substeps': 1, 'coulomb_velocity': 1e-4, 'chunk_points': 500},
    plant_body=params.plant_body, path=params.path_from, geometry=params.geometry_from, model=params.model_from,
    command_mass_matrix=params.command_mass_matrix, check_path=params.check_path, check_poses=params.check_poses,
    run_info=run_info, report=report, task_errors=task_errors, stats=('std', 'mae'), law_units=params.law_units,
    command_unit=params.command_unit,
)
