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

"""The Par4-like 4-DOF parallel robot of Tran et al., *SPD–TDE*, Machines 2023, 11, 831 (seed 001): four 400 W
Mitsubishi servos (MR-JE-40A in torque mode) with 1:25 gears, two STM32F407 boards closing the loop at 200 Hz.

kinematics (Section 2.1, eq. 1–8, Appendix A), dynamics (eq. 9 in task space; 000's dynamics compensation),
trajectory (Section 4.2's circle), params (its keys). 001 reports joint-space errors only (Tables 3–8), so there
is no task-error function.
"""
from __future__ import annotations

import math

from ..base import Platform, Units
from . import dynamics, kinematics, params, report, trajectory


def run_info(body) -> dict:
    """What the analysis needs of the rig (``body``: the plant's, :func:`.dynamics.model`): the active-arm length
    of its true geometry and the drive's ratings (:func:`.report.drive_usage`)."""
    dr = body.drive
    return {'L1': float(body.geometry.L1), 'gear_ratio': float(dr.gear_ratio),
            'torque_ratio': float(dynamics.torque_ratio(dr)), 'rated_torque': float(dr.rated_torque),
            'torque_limit': float(dr.torque_limit), 'rated_speed': float(dr.rated_speed),
            'max_speed': float(dr.max_speed)}


PLATFORM = Platform(
    name='par4',
    title='Par4-like 4-DOF robot (001): four MR-JE servos with 1:25 gears, STM32 at 200 Hz',
    n_joints=kinematics.N_ARMS,
    task_axes=('X', 'Y', 'Z', 'theta'),
    units=Units(joint='rad', command='V', effort='N·m', task=('m', 'm', 'm', 'rad'),
                display=('deg', 180.0 / math.pi)),
    divergence=math.radians(5.0),
    kernels={'joint_positions': kinematics.joint_positions, 'derivative': dynamics.derivative,
             'path': trajectory.path, 'joint_motion': kinematics.joint_motion,
             'dynamics_compensation': dynamics.dynamics_compensation},
    workspace=dynamics.WORKSPACE,
    shared=params.SHARED, plant=params.PLANT, controller=params.CONTROLLER, trajectory=params.TRAJECTORY,
    defaults={'servo_period': 0.005, 'substeps': 2, 'coulomb_velocity': 0.05, 'chunk_points': 200,
              **dict(zip(('coulomb', 'viscous'), dynamics.arm_friction()))},    # the drive train's, at the arm
    plant_body=params.plant_body, path=params.path_from, geometry=params.geometry_from, model=params.model_from,
    command_mass_matrix=params.command_mass_matrix, check_path=params.check_path, check_poses=params.check_poses,
    run_info=run_info, report=report, task_errors=None, stats=('rmse',),      # 001 Tables 3–8: RMSE only
    drive_usage=report.drive_usage,
)
