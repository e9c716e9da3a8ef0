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

"""What ``parasync-calibrate`` writes: the calibrated twin as a parameter file, the fit's record and a report.

Files, in the output directory OUT:

    OUT/calibrated.yaml    the fitted values and the estimated encoder noise, an overlay for the base files
                           (``scripts/run_experiment.sh BASE… OUT/calibrated.yaml``, ``parasync-sim``)
    OUT/calibration.json   every number of the fit (values, standard errors, stages, integer choices, check)
    OUT/report.md          the same for a reader, with the closed-loop check: the bag's error statistics against
                           those of the twin run through the whole experiment (base files + calibrated.yaml)
"""
from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import numpy as np

from parasync_core.reporting import fmt, json_safe, md_table
from parasync_core.setups import load_run
from parasync_core.sim import runner
from parasync_record import analysis

from .calibrate import Calibration, Twin, overlay_of
from .variation import parse_key

GROUPS = ('tracking', 'synchronization', 'task')


def closed_loop_check(twin: Twin, cal: Calibration, bag_summary: dict) -> dict:
    """MAE per group of the bag, of the calibrated twin and of the uncalibrated base, each run in closed loop over
    the bag's length (the twin's own noise stream: a rig's realization is not in the bag)."""
    length = {parse_key('shared.duration'): cal.horizon_ticks * cal.servo_period}
    out: dict = {'bag': {g: bag_summary[g]['mae'] for g in GROUPS if bag_summary.get(g)}}
    for name, ov in (('twin', overlay_of(twin, cal)), ('base', None)):
        files = [*twin.base.files, twin.base.overlay('length', length, {})] + ([ov] if ov is not None else [])
        s = analysis.analyse_timeseries(runner.run(load_run(files), twin.engine))
        out[name] = {g: s[g]['mae'] for g in out['bag']}
    out['twin_vs_bag_percent'] = {g: (100.0 * (np.array(out['twin'][g]) / np.array(v) - 1.0)).tolist()
                                  for g, v in out['bag'].items()}
    return out


def write(out: Path, twin: Twin, cal: Calibration, check: dict, bag: str) -> None:
    out.mkdir(parents=True, exist_ok=True)
    head = (f'# ParaSync calibrated twin of {bag}\n# base files: {", ".join(map(str, twin.base.files))}\n'
            '# written by parasync-calibrate (see calibration.json, report.md)\n')
    (out / 'calibrated.yaml').write_text(head + overlay_of(twin, cal).yaml(), encoding='utf-8')
    record = {'bag': bag, 'base_files': list(map(str, twin.base.files)), **asdict(cal), 'follows': cal.follows,
              'closed_loop': check}
    (out / 'calibration.json').write_text(json.dumps(json_safe(record), indent=2, ensure_ascii=False) + '\n',
                                          encoding='utf-8')
    (out / 'report.md').write_text('\n'.join(markdown(twin, cal, check, bag)) + '\n', encoding='utf-8')


def markdown(twin: Twin, cal: Calibration, check: dict, bag: str) -> list[str]:
    rows = [[k, f'{cal.base[k]:.6g}', f'{v:.6g}', '—' if not np.isfinite(cal.stderr[k]) else f'{cal.stderr[k]:.2g}',
             fmt(100.0 * (v / cal.base[k] - 1.0)) if cal.base[k] else '—'] for k, v in cal.values.items()]
    floor = cal.lsb / np.sqrt(12.0)
    md = [f'# Calibrated twin of `{bag}`', '',
          f'Base files: {", ".join(f"`{f}`" for f in twin.base.files)}. Open-loop output error over '
          f'{cal.horizon_ticks} ticks ({cal.horizon_ticks * cal.servo_period:g} s), {cal.evaluations} replays.', '',
          *md_table(['Parameter', 'Base', 'Fitted', '± std. error', 'Change [%]'], rows), '',
          f'Encoder noise σ̂ = {cal.noise_std:.3g} (from the residual, quantization LSB = {cal.lsb:.3g} removed). '
          f'Residual RMS per joint: {", ".join(f"{r:.3g}" for r in cal.residual_rms)} (quantization alone: '
          f'{floor:.3g}).', '',
          ('**The twin follows the rig**: the mean squared residual stays flat as the horizon grows (what is left is '
           'the readings\' noise).' if cal.follows else
           '**The twin does not follow the rig**: the mean squared residual grows with the horizon (open-loop drift):'
           ' its model lacks something (an unknown not fitted, a range too narrow, an effect it does not have); the '
           'values above are not a calibration.'), '',
          '## Stages', '', *md_table(['Horizon [ticks]', 'Mean r² [LSB²]', 'Replays'],
                                     [[s['horizon_ticks'], f"{s['cost']:.4g}", s['evaluations']] for s in cal.stages])]
    if cal.integers:
        md += ['', '## Integer unknowns tried', '',
               *md_table(['Values', 'Mean r² [LSB²]'], [[', '.join(f'{k} = {v}' for k, v in t['values'].items()),
                                                         f"{t['cost']:.4g}"] for t in cal.integers])]
    md += ['', '## Closed-loop check', '', 'MAE of the bag, of the calibrated twin and of the uncalibrated base, '
           'each the whole experiment over the bag\'s length (encoder readings).', '']
    rows = []
    for g, bag_v in check['bag'].items():
        for i, v in enumerate(bag_v):
            rows.append([g, i + 1, f'{v:.6g}', f"{check['twin'][g][i]:.6g}", fmt(check['twin_vs_bag_percent'][g][i]),
                         f"{check['base'][g][i]:.6g}"])
    return md + md_table(['Group', 'Axis', 'Bag', 'Twin', 'Twin vs bag [%]', 'Base'], rows)
