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

"""Remark 3 of 001 for the empty SPD row of Table 2: β₂ "selected according to trial and error, starting from 0,
with a step size of 0.1", with K_P2 = K_P1 and K_D2 = K_D1 (the remark builds SPD on the PD gains).

    .venv/bin/python scripts/par4_remark3.py [--case config/par4/case1.yaml] [--max 2.0]

On the real robot the trial stops where vibration sets in. Here vibration is measured on the sampled loop
(:mod:`parasync_core.loop`, linearized at the path's first pose): the damping ratio ζ of its least-damped
oscillatory mode. Starting from β₂ = 0 (PD), β₂ is raised by 0.1 while the next step does not lower that ζ;
the first step that lowers it is where vibration sets in, and β₂ is the last step before it. No error of a run
and no number of the paper enters. The result is ``gains.spd.beta`` of config/par4_sim.yaml (README "The
4-DOF robot").
"""
from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np

from parasync_core import loop
from parasync_core.setups import RunConfig, load_run

ROOT = Path(__file__).resolve().parents[1]
STEP = 0.1


def least_damped(cfg: RunConfig, beta: float) -> tuple[float, float]:
    """(ζ, f [Hz]) of the least-damped mode of SPD's sampled loop with β₂ = ``beta`` on all four joints."""
    values = dict(cfg.controller.values, beta=(beta,) * len(cfg.controller.values['beta']))
    return loop.linearize(dataclasses.replace(cfg, controller=cfg.controller.with_gains(values))).least_damped()


def remark3(cfg: RunConfig, highest: float, report=print) -> float:
    """The criterion (module doc): the last β₂ on the 0.1 grid before the least-damped mode's ζ first falls."""
    betas = np.round(np.arange(0.0, highest + 1e-9, STEP), 1)
    zeta, hz = least_damped(cfg, 0.0)
    report(f'beta 0.0 (PD): least-damped mode zeta {zeta:.4f} at {hz:.1f} Hz')
    for prev, beta in zip(betas, betas[1:]):
        z, hz = least_damped(cfg, float(beta))
        report(f'beta {beta:.1f}: least-damped mode zeta {z:.4f} at {hz:.1f} Hz')
        if z < zeta:
            return float(prev)
        zeta = z
    return float(betas[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--case', default=str(ROOT / 'config/par4/case1.yaml'))
    ap.add_argument('--max', type=float, default=2.0)
    a = ap.parse_args()
    cfg = load_run([str(ROOT / 'config/par4_sim.yaml'), a.case, str(ROOT / 'config/laws/spd.yaml')])
    beta = remark3(cfg, a.max)
    print(f'Remark 3 choice: beta = {beta:.1f} (the next step lowers the damping of the least-damped mode)')


if __name__ == '__main__':
    main()
