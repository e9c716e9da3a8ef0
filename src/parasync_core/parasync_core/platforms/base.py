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

"""What a platform (a robot on its cabinet) supplies: one folder, one :class:`Platform`, one registry line.

The generic code (the servo tick, the controller, the setups, the nodes, the analysis) knows a robot only
through this object: its numbers of joints and task coordinates, units, the kernels it plugs into the slots
(:mod:`parasync_core.sim.slots`), its parameter declarations and the builders that turn validated parameters
into the NamedTuples the kernels read, and how its runs are reported.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from ..params.declare import Declarations


@dataclass(frozen=True)
class Units:
    """Units of a platform's signals and how its errors are displayed."""

    joint: str                    # 'm' or 'rad'
    command: str                  # the controller's output unit ('N', 'V')
    effort: str                   # the joint effort ('N', 'N·m')
    task: tuple[str, ...]         # per task coordinate
    display: tuple[str, float]    # error display unit and the factor from SI (('µm', 1e6), ('deg', 57.29…))
    task_display: tuple[tuple[str, float], ...] = ()   # per task coordinate, if the task errors are reported


@dataclass(frozen=True)
class Platform:
    """One robot on its cabinet (see the module doc)."""

    name: str
    title: str
    n_joints: int
    task_axes: tuple[str, ...]
    units: Units
    divergence: float                              # |e| [SI] beyond which a run counts as diverged
    kernels: dict[str, Callable]                   # slot name → implementation
    workspace: int                                 # scratch floats the kernels need
    shared: Declarations                           # keys every node sees (trajectory, geometry)
    plant: Declarations                            # the plant node's own keys
    controller: Declarations                       # the controller node's (the nominal model)
    trajectory: Declarations                       # the trajectory node's
    defaults: dict[str, Any]                       # the platform's defaults of generic keys
    plant_body: Callable                           # Reader → (body, amplifier gain, limit, gear ratio, encoder LSB)
    path: Callable                                 # Reader → the trajectory's NamedTuple
    geometry: Callable                             # Reader → the cabinet's nominal geometry (the reference)
    model: Callable                                # Reader → the controller's nominal model
    command_mass_matrix: Callable                  # (model, x) → M_q [command per joint acceleration] (eq. 25)
    check_path: Callable                           # (Reader, path) → refuse a path the robot cannot follow
    check_poses: Callable                          # path → task poses along one period (eq. 25, workspace)
    run_info: Callable                             # plant body → what the analysis needs of the rig (JSON)
    task_errors: Callable | None = None            # (x_ref, q_meas, rig info) → task errors, or None
    report: Any = None                             # the report layout of the platform's paper (or None)
    stats: tuple[str, ...] = ('std', 'mae', 'rmse')   # the error statistics its paper reports
    law_units: Callable | None = None              # Reader → the LawUnits its gains are written in (None: SI)
    drive_usage: Callable | None = None            # (applied, q_meas, Ts, rig info) → the drives' load (JSON), or None
    command_unit: Callable | None = None           # plant Reader → the command's unit (None: units.command)
    extra: dict = field(default_factory=dict)

    @property
    def task_dims(self) -> int:
        return len(self.task_axes)
