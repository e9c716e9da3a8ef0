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

"""The TAPMP's parameters: declarations and the builders of its kernels' NamedTuples (SI)."""
from __future__ import annotations

import math

import numpy as np

from ...control.laws import LawUnits
from ...params.declare import JOINTS, Declarations, Param
from ...params.reader import Reader
from ...structs import Struct
from . import dynamics
from .dynamics import MODELS, mass_coriolis
from .kinematics import Geometry, jacobian
from . import trajectory
from .trajectory import CircleSine

#: the identified parameters of 000 Section 5.1 (the controller's model by default)
IDENTIFIED = {'mp': 1.835, 'm1': 4.776, 'm2': 1.946, 'm3': 4.775, 'Iy': 77.68e-4, 'L1': 0.090, 'g': 9.8}
BODY_MEANING = {'mp': ('kg', 'platform mass'), 'm1': ('kg', 'left auxiliary block + motor mover'),
                'm2': ('kg', 'middle auxiliary block'), 'm3': ('kg', 'right auxiliary block'),
                'Iy': ('kg·m²', 'platform inertia about Y (000: 77.68 kg·cm²)'), 'L1': ('m', 'platform width'),
                'g': ('m/s²', 'gravity')}
CHECK_POINTS = 64       # poses along one period of the path at which eq. 25 is checked


def _body(prefix: str, whose: str) -> list[Param]:
    return [Param(f'{prefix}.{k}', 'double', IDENTIFIED[k], unit, f'{whose} {meaning}', low=0.0, open_low=True)
            for k, (unit, meaning) in BODY_MEANING.items()]


SHARED = Declarations.of([
    Param('trajectory.center', 'double_array', (0.0, -0.01), 'm', 'circle centre (X, Z)', size=2),
    Param('trajectory.radius', 'double', 0.01, 'm', 'XZ circle radius', low=0.0),
    Param('trajectory.frequency', 'double', 0.4, 'Hz', 'circle frequency', low=0.0, high=1e4),
    Param('trajectory.circle_phase_deg', 'double', 0.0, 'deg', 'circle start angle θ0; X = cX + r sin θ, '
          'Z = cZ + r cos θ'),
    Param('trajectory.b_amplitude_deg', 'double', 5.0, 'deg', 'B sine amplitude', low=-80.0, high=80.0),
    Param('trajectory.b_frequency', 'double', 0.4, 'Hz', 'B sine frequency', low=0.0, high=1e4),
    Param('trajectory.b_phase_deg', 'double', 0.0, 'deg', 'B sine phase'),
])
PLANT = Declarations.of(_body('body', 'true') + [
    Param('model', 'string', 'exact', '', "mass matrix of the plant's physics", choices=MODELS),
    Param('force_limit', 'double_array', math.inf, 'N', 'amplifier saturation per motor', low=0.0, open_low=True,
          size=JOINTS, finite=False),
    Param('force_per_command_unit', 'double', 1.0, 'N', 'amplifier gain κ per command unit', low=0.0,
          open_low=True, high=1e12),
    Param('encoder_lsb', 'double', 0.0, 'm', 'encoder resolution (0: ideal)', low=0.0, high=1.0),
    Param('drive_chain.volts_per_unit', 'double', 0.0, 'V', 'DAC output per command unit (PMAC 16 bit: 10 V / '
          '32767 counts); 0: no DAC-volts stage, κ = force_per_command_unit', low=0.0, high=1e6),
    Param('drive_chain.amps_per_volt', 'double', 1.0, 'A/V', 'current amplifier gain (torque mode)', low=0.0,
          open_low=True, high=1e6),
    Param('drive_chain.newtons_per_amp', 'double', 1.0, 'N/A', 'motor force constant K_f', low=0.0, open_low=True,
          high=1e6),
])
CONTROLLER = Declarations.of(_body('model', "controller's identified") + [
    Param('model_form', 'string', 'eq13', '', "mass matrix form of the controller's model", choices=MODELS),
    Param('units.counts_per_metre', 'double', 1.0, 'counts/m', "the law's position unit: readings e' = s·e in "
          'counts (1: metres; the 100 nm grating: 1e7)', low=0.0, open_low=True, high=1e12),
    Param('units.velocity_time', 'double', 1.0, 's', "the law's velocity unit: ė' = s·τ_v·ė in counts per τ_v "
          '(1: per second; 1e-4: per servo cycle)', low=0.0, open_low=True, high=1e3),
])
TRAJECTORY = Declarations.of([
    Param('L1', 'double', 0.09, 'm', 'platform width of the inverse kinematics q_d = IK(x_d) (000 eq. 2)',
          low=0.0, open_low=True),
])


def body_from(r: Reader, prefix: str, form: str) -> Struct:
    return dynamics.body(*(r(f'{prefix}.{k}') for k in BODY_MEANING), exact=form == 'exact')


def force_per_unit(r: Reader) -> float:
    """κ [N per command unit]: ``force_per_command_unit``, or with a DAC-volts stage the drive chain
    κ = (V per unit) · (A/V) · K_f [N/A] (a PMAC's DAC count → volts → amplifier current → motor force)."""
    volts = r('drive_chain.volts_per_unit')
    if volts == 0.0:
        return r('force_per_command_unit')
    r.require('force_per_command_unit', r('force_per_command_unit') == 1.0,
              '1 when drive_chain.volts_per_unit > 0 (κ is the drive chain\'s, set it once)',
              r('force_per_command_unit'))
    return volts * r('drive_chain.amps_per_volt') * r('drive_chain.newtons_per_amp')


def command_unit(r: Reader) -> str:
    """'DAC counts' with a DAC-volts stage in the drive chain (``drive_chain.volts_per_unit`` > 0), else 'N'."""
    return 'DAC counts' if r('drive_chain.volts_per_unit') > 0.0 else 'N'


def plant_body(r: Reader) -> tuple:
    """(body, amplifier gain κ, limit f_max, gear ratio 1, encoder LSB): a linear motor takes force commands."""
    kappa = force_per_unit(r)
    return body_from(r, 'body', r('model')), (kappa,) * 3, r('force_limit'), (1.0,) * 3, r('encoder_lsb')


def law_units(r: Reader) -> LawUnits:
    """The units the controller's gains are written in (:class:`~parasync_core.control.laws.LawUnits`)."""
    return LawUnits(r('units.counts_per_metre'), r('units.velocity_time'))


def path_from(r: Reader) -> CircleSine:
    cx, cz = r('trajectory.center')
    return CircleSine(cx, cz, r('trajectory.radius'), r('trajectory.frequency'),
                      math.radians(r('trajectory.circle_phase_deg')), math.radians(r('trajectory.b_amplitude_deg')),
                      r('trajectory.b_frequency'), math.radians(r('trajectory.b_phase_deg')))


def geometry_from(r: Reader) -> Geometry:
    return Geometry(r('L1'))


def model_from(r: Reader) -> Struct:
    return body_from(r, 'model', r('model_form'))


def check_path(r: Reader, path: CircleSine) -> None:
    """Every pose of the TAPMP's path is reachable (|B| < 80° keeps J(x) regular): nothing to refuse here beyond
    the declared ranges."""


def check_poses(path: CircleSine, points: int = CHECK_POINTS) -> list[np.ndarray]:
    """Task poses along one period of the path (the slower of circle and sine)."""
    period = 1.0 / max(min(path.frequency, path.b_frequency), 1e-12)
    poses = []
    for t in np.linspace(0.0, period, points, endpoint=False).tolist():
        x = np.zeros(3)
        trajectory.path(t, path, x, np.zeros(3), np.zeros(3))
        poses.append(x)
    return poses


def command_mass_matrix(model: Struct, x: np.ndarray) -> np.ndarray:
    """M_q = J⁻ᵀ M(x) J⁻¹ [kg = N per m/s²]: the mass matrix the motors see (½ q̇ᵀ M_q q̇ = ½ ẋᵀ M ẋ); with
    force commands it is the inertia in command units that time-delay estimation's M̄ is compared with
    (001 eq. 25)."""
    c, s = math.cos(x[2]), math.sin(x[2])
    J, M = np.zeros(9), np.zeros(9)
    jacobian(c, s, model.L1, J)
    mass_coriolis(c, s, 0.0, model.view, J, M)
    J_inv = np.linalg.inv(J.reshape(3, 3))
    return J_inv.T @ M.reshape(3, 3) @ J_inv
