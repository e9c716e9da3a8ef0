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

"""What ``parasync-calibrate --targets`` writes in OUT: ``calibrated.yaml`` (the fitted values, an overlay for the
base files), ``calibration.json`` (every number, the command that made it, and the fitted metrics a rerun must
reproduce) and ``report.md`` (fitted factors, standard errors, sensitivities, plausibility, every cell printed
beside the simulated one)."""
from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

from parasync_core.reporting import json_safe, md_table

from .calibrate_targets import TargetFit, TargetTwin, plausibility


def write(out: Path, twin: TargetTwin, result: TargetFit, command: str) -> None:
    out.mkdir(parents=True, exist_ok=True)
    t = twin.targets
    head = (f'# ParaSync twin fitted to the published numbers of {t.path} ({t.source})\n'
            f'# base files: {", ".join(map(str, twin.base.files))}\n# made by: {command}\n')
    (out / 'calibrated.yaml').write_text(head + twin.overlay(result.values).yaml(), encoding='utf-8')
    record = {'command': command, 'targets': t.path, 'source': t.source, 'basis': t.basis,
              'base_files': list(map(str, twin.base.files)), **asdict(result),
              'plausibility': plausibility(t, result)}
    (out / 'calibration.json').write_text(json.dumps(json_safe(record), indent=2, ensure_ascii=False) + '\n',
                                          encoding='utf-8')
    (out / 'report.md').write_text('\n'.join(markdown(twin, result, command)) + '\n', encoding='utf-8')


def markdown(twin: TargetTwin, r: TargetFit, command: str) -> list[str]:
    t = twin.targets
    rows = [[k, f'{r.base[k]:.6g}', f'{v:.6g}', f'{r.stderr[k]:.2g}', f'{r.sensitivity[k]:.3g}']
            for k, v in r.values.items()]
    md = [f'# Twin fitted to {t.source}', '', f'Command: `{command}`', '',
          f'Base files: {", ".join(f"`{f}`" for f in twin.base.files)}; targets `{t.path}` ({len(t.cells)} cells, '
          f'basis: {t.basis}); {r.evaluations} closed-loop runs. RMS of ln(simulated / printed): '
          f'{r.base_rms_log_ratio:.3f} at the base values, {r.rms_log_ratio:.3f} fitted.', '',
          *md_table(['Factor', 'Base', 'Fitted', '± std. error', 'Sensitivity [ln/ln]'], rows)]
    checks = plausibility(t, r)
    if checks:
        md += ['', '## Plausible for the named hardware?', '',
               *md_table(['Factor', 'Fitted', 'Plausible range', 'Inside', 'Why'],
                         [[c['key'], f"{c['value']:.4g}", f"{c['range'][0]:g} … {c['range'][1]:g}",
                           'yes' if c['inside'] else '**no**', c['why']] for c in checks])]
    cells = [[c['cite'], c['axis'], f"{c['printed'] * 1e6:.3g}", f"{c['base'] * 1e6:.3g}",
              f"{c['fitted'] * 1e6:.3g}", f"{c['fitted'] / c['printed']:.2f}"] for c in r.cells]
    return md + ['', '## Every cell (×10⁶ of SI: µm, µrad)', '',
                 *md_table(['Cell', 'Axis', 'Printed', 'Base', 'Fitted', 'Fitted / printed'], cells)]
