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

"""Remark 3's β₂ for the empty SPD row of Table 2 (scripts/par4_remark3.py): raised from 0 in steps of 0.1 until the
sampled loop's least-damped mode loses damping — a criterion on the loop, not on the paper's results."""
import dataclasses
import importlib.util

from parasync_core import loop
from parasync_core.setups import load_run

from conftest import CONFIG, ROOT

SPEC = importlib.util.spec_from_file_location('par4_remark3', ROOT / 'scripts' / 'par4_remark3.py')
remark3 = importlib.util.module_from_spec(SPEC)
SPEC.loader.exec_module(remark3)
CASE1 = [str(CONFIG / 'par4_sim.yaml'), str(CONFIG / 'par4' / 'case1.yaml'), str(CONFIG / 'laws' / 'spd.yaml')]


def test_the_criterion_gives_the_configured_beta():
    cfg = load_run(CASE1)
    lines = []
    beta = remark3.remark3(cfg, 1.0, lines.append)
    assert beta == 0.4 and len(lines) == 6                       # 0 … 0.5: the step to 0.5 lowers ζ
    assert list(cfg.controller.values['beta']) == [beta] * 4    # config/par4_sim.yaml


def test_the_least_damped_mode_tells_vibration_and_instability():
    """ζ rises from PD's 0.105 (7.6 Hz) to 0.124 at β₂ = 0.4; at 0.5 a faster mode (17 Hz) is less damped; at
    1.3 that mode grows (ζ < 0) and ρ > 1: the same verdict as the spectral radius."""
    cfg = load_run(CASE1)
    z0, f0 = remark3.least_damped(cfg, 0.0)
    z4, _ = remark3.least_damped(cfg, 0.4)
    z5, f5 = remark3.least_damped(cfg, 0.5)
    assert 0.10 < z0 < z4 and z5 < z4 and 5.0 < f0 < 10.0 < f5 < 25.0
    z13, _ = remark3.least_damped(cfg, 1.3)
    values = dict(cfg.controller.values, beta=(1.3,) * 4)
    rho = loop.linearize(dataclasses.replace(cfg, controller=cfg.controller.with_gains(values))).spectral_radius
    assert z13 < 0.0 and rho > 1.0
