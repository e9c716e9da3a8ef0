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

"""The Par4's parameters: declarations and the builders of its kernels' structs (SI).

shared ``/**``  ``geometry.{L1, L2, r, d, h, hi, di}`` (Table 1), ``trajectory.{center, radius,
                angular_frequency, phase_deg, theta_deg}`` (:mod:`.trajectory`)
``plant``       ``body.*`` (:data:`.dynamics.BODY`), ``drive.*`` (:data:`.dynamics.DRIVE_TRAIN`); the generic
                ``viscous``, ``coulomb`` [per joint, at the arm], ``coulomb_velocity``, ``command_delay``,
                ``substeps``, ``start``, ``seed``, ``safety.*``/``dac.*``/``faults.*`` (the cabinet)
``controller``  ``model.body.*``, ``model.drive.*``: the nominal robot of the dynamics compensation and of the
                eq. 25 check (:func:`parasync_core.setups.check_tde`)
``trajectory``  nothing of its own (the nominal geometry is the shared one)
"""
from __future__ import annotations

import math

import numpy as np

from ...params.declare import Declarations, Param
from ...params.reader import Reader
from ...structs import Struct
from . import dynamics as dyn
from . import kinematics as kin
from .trajectory import Circle, path

N = kin.N_ARMS
#: poses per turn at which eq. 25 and the workspace are checked along the path
CHECK_POINTS = 24

GEOMETRY_MEANING = {'L1': 'active arm length', 'L2': 'passive arm length (forearm)', 'r': 'base radius',
                    'd': 'platform length', 'h': 'parallelogram bar length'}
BODY_MEANING = {
    'arm_mass': ('kg', 'upper-arm mass'),
    'arm_com': ('m', 'upper-arm centre of mass from the motor axis'),
    'arm_inertia': ('kg·m²', 'upper-arm inertia about the motor axis (without motor and gear)'),
    'forearm_mass': ('kg', 'forearm pair mass per chain'),
    'elbow_fraction': ('1', 'share of the forearm mass lumped at the elbow (the rest at the platform)'),
    'plate_mass': ('kg', 'travelling plate mass (its two bars and the end effector)'),
    'bar_fraction': ('1', 'share of the plate mass on bar B (arms 1–2, moved by θ; the rest on the bar of P)'),
    'plate_inertia': ('kg·m²', 'inertia of the parallelogram links for θ'),
    'payload': ('kg', 'payload at the platform (001 case 2: 2)'),
    'g': ('m/s²', 'gravity'),
}
DRIVE_MEANING = {
    'gear_ratio': ('1', 'gear ratio n (001: 25; arm torque = η n · motor torque, arm angle = motor angle / n)',
                   True),
    'rotor_inertia': ('kg·m²', 'motor rotor inertia (HG-KN43: 0.371e-4)', False),
    'gear_inertia': ('kg·m²', 'gear inertia at its input', False),
    'torque_per_volt': ('N·m/V', 'amplifier: motor torque per volt of analog input (MR-JE torque mode)', True),
    'torque_limit': ('N·m', 'amplifier saturation, motor torque', True),
    'counts_per_rev': ('1/rev', 'encoder counts per motor revolution', True),
    'efficiency': ('1', 'gear efficiency η (2-stage planetary), in both directions of the power flow', True),
    'rated_torque': ('N·m', 'motor rated (continuous) torque (HG-KN43: 1.3), for the report', True),
    'rated_speed': ('r/min', 'motor rated speed (HG-KN43: 3000), for the report', True),
    'max_speed': ('r/min', 'motor maximum speed (HG-KN43: 6000), for the report', True),
}
#: parameters that are fractions (0 … 1)
FRACTIONS = ('elbow_fraction', 'bar_fraction', 'efficiency')


def _body(prefix: str, whose: str) -> list[Param]:
    return [Param(f'{prefix}.{k}', 'double', dyn.BODY[k], unit, f'Par4 {whose} {meaning}', low=0.0,
                  high=1.0 if k in FRACTIONS else math.inf)
            for k, (unit, meaning) in BODY_MEANING.items()]


def _drive(prefix: str, whose: str) -> list[Param]:
    return [Param(f'{prefix}.{k}', 'double', dyn.DRIVE_TRAIN[k], unit, f'Par4 {whose} {meaning}', low=0.0,
                  open_low=positive, high=1.0 if k in FRACTIONS else math.inf)
            for k, (unit, meaning, positive) in DRIVE_MEANING.items()]


SHARED = Declarations.of(
    [Param(f'geometry.{k}', 'double', kin.TABLE_1[k], 'm', f'Par4 {meaning} (001 Table 1)', low=0.0, open_low=True)
     for k, meaning in GEOMETRY_MEANING.items()] + [
        Param('geometry.hi', 'double_array', kin.TABLE_1['hi'], 'm', 'Par4 offsets C_i → D_i along P_Y, per arm '
              '(001 Table 1)', low=0.0, size=N),
        Param('geometry.di', 'double_array', kin.TABLE_1['di'], 'm', 'Par4 offsets C_i → D_i along P_X, per arm '
              '(001 Table 1)', low=0.0, size=N),
        Param('trajectory.center', 'double_array', (0.0, -0.04, -0.5), 'm', 'circle centre (X, Y, Z); Y = −h/2 '
              'centres the four ball pairs on the base axis', size=3),
        Param('trajectory.radius', 'double', 0.1, 'm', 'circle radius (001: 100 mm)', low=0.0),
        Param('trajectory.angular_frequency', 'double', 0.2 * math.pi, 'rad/s', 'circle angular frequency ω '
              '(001: 0.2π)'),
        Param('trajectory.phase_deg', 'double', 0.0, 'deg', 'circle start angle φ; X = cX + r cos(ωt + φ), '
              'Y = cY + r sin(ωt + φ)'),
        Param('trajectory.theta_deg', 'double', 0.0, 'deg', 'platform angle θ along the circle (constant)'),
    ])
PLANT = Declarations.of(_body('body', 'true') + _drive('drive', 'true'))
CONTROLLER = Declarations.of(_body('model.body', 'nominal') + _drive('model.drive', 'nominal'))
TRAJECTORY = Declarations()


def geometry_struct(r: Reader) -> Struct:
    """``geometry.*`` (shared) → :func:`.kinematics.geometry`."""
    return kin.geometry(*(r(f'geometry.{k}') for k in GEOMETRY_MEANING), hi=r('geometry.hi'), di=r('geometry.di'))


def body_from(r: Reader, prefix: str) -> Struct:
    return dyn.body(**{k: r(f'{prefix}.{k}') for k in BODY_MEANING})


def drive_from(r: Reader, prefix: str) -> Struct:
    return dyn.drive_train(**{k: r(f'{prefix}.{k}') for k in DRIVE_MEANING})


def plant_body(r: Reader) -> tuple:
    """(the rig :func:`.dynamics.model`, amplifier gain k_V, limit τ_max [at the motor], torque ratio η n of the
    gear (:func:`.dynamics.torque_ratio`), encoder LSB 2π / (cpr · n) [rad at the arm]), the drive values the same
    on the four joints."""
    rig = dyn.model(geometry_struct(r), body_from(r, 'body'), drive_from(r, 'drive'))
    dr = rig.view.drive
    return rig, (dr.torque_per_volt,) * N, (dr.torque_limit,) * N, (dyn.torque_ratio(dr),) * N, dyn.lsb(dr)


def path_from(r: Reader) -> Circle:
    cx, cy, cz = r('trajectory.center')
    return Circle(cx, cy, cz, r('trajectory.radius'), r('trajectory.angular_frequency'),
                  math.radians(r('trajectory.phase_deg')), math.radians(r('trajectory.theta_deg')))


def geometry_from(r: Reader) -> kin.Geometry:
    """The cabinet's nominal geometry for q_d = IK(P_d), as a value (:class:`.kinematics.Geometry`: the generic
    reference code hands it to the kernels as it is, and sweeps key shared references by it)."""
    return kin.Geometry.of(geometry_struct(r))


def model_from(r: Reader) -> Struct:
    """The controller's nominal robot: the shared geometry, ``model.body.*``, ``model.drive.*``."""
    return dyn.model(geometry_struct(r), body_from(r, 'model.body'), drive_from(r, 'model.drive'))


def check_poses(path_: Circle, points: int = CHECK_POINTS) -> list[np.ndarray]:
    """Poses along one turn of the circle (``points`` equally spaced in time)."""
    poses = []
    for t in np.linspace(0.0, path_.period, points, endpoint=False).tolist():
        x = np.zeros(4)
        path(t, path_, x, np.zeros(4), np.zeros(4))
        poses.append(x)
    return poses


def check_path(r: Reader, path_: Circle) -> None:
    """The whole circle must be reachable: IK finite at every checked pose (eq. 3's root real) with the shared
    geometry; refused naming ``trajectory.center``."""
    g = geometry_struct(r).view
    q = np.zeros(N)
    ok = True
    for x in check_poses(path_):
        kin.inverse(x, g, q)
        ok = ok and bool(np.all(np.isfinite(q)))
    r.require('trajectory.center', ok, 'a circle inside the workspace (IK defined)',
              [path_.center_x, path_.center_y, path_.center_z])


def command_mass_matrix(model: Struct, x: np.ndarray) -> np.ndarray:
    """M(q) / (η n k_V) at pose x [V·s²/rad] (001 eq. 25's M in command units;
    :func:`.dynamics.command_mass_matrix`)."""
    return dyn.command_mass_matrix(model, x)
