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

"""The comparison matrix: controller × platform × case, every cell analysed from a bag.

    python -m parasync_record.matrix BAG [BAG ...] -o OUT_DIR

Per bag: its law (controller_info), platform and scenario (run_info); per cell the mean over joints of the
tracking- and synchronization-error RMSE (in the platform's display unit, ``Platform.units.display``) and the
run's health (:func:`parasync_core.metrics.health`: divergence, saturated commands, cabinet trips). Writes
``matrix.md`` (one table per error group, rows = controllers, columns = platform/case, platforms in registry order),
``matrix.json`` and ``matrix.csv``.
``scripts/matrix_job.sh`` records the bags and calls this.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from pathlib import Path

import numpy as np

from parasync_core import platforms, reporting
from parasync_core.control.laws import LAWS

from .analysis import analyse

GROUPS = ('tracking', 'synchronization')


def cell(summary: dict) -> dict:
    """One matrix cell of an analyse() dict."""
    platform = summary.get('platform') or platforms.DEFAULT
    unit, f = platforms.get(platform).units.display
    h = summary['health']
    return {'platform': platform, 'case': summary.get('scenario') or 'default', 'law': summary['law'],
            'unit': unit, 'path': summary.get('path'),
            **{g: float(np.mean(summary[g]['rmse'])) * f for g in GROUPS},
            'diverged': h['diverged'], 'saturation': h['saturation_total'], 'trips': h['trips']}


def _text(c: dict | None, group: str) -> str:
    if c is None:
        return '—'
    v = c[group]
    s = f'{v:.4g}' if math.isfinite(v) else 'NaN'
    flags = (['**diverged**'] if c['diverged'] else []) + ([f"trip: {', '.join(c['trips'])}"] if c['trips'] else [])
    if c['saturation'] > 0:
        flags.append(f"{100 * c['saturation']:.1f} % saturated")
    return s + (f" ({'; '.join(flags)})" if flags else '')


def markdown(cells: list[dict]) -> str:
    """Two tables (tracking, synchronization): rows = controllers, columns = platform/case."""
    order = platforms.names()
    columns = sorted({(c['platform'], c['case']) for c in cells},
                     key=lambda pc: (order.index(pc[0]) if pc[0] in order else len(order), pc))
    laws = [law for law in LAWS if any(c['law'] == law for c in cells)] + sorted(
        {c['law'] for c in cells} - set(LAWS))
    at = {(c['law'], c['platform'], c['case']): c for c in cells}
    out = []
    for g in GROUPS:
        head = [f'{p} {case} [{platforms.get(p).units.display[0]}]' for p, case in columns]
        out += [f'**Mean {g}-error RMSE per controller, platform and case**', '',
                '| Controller | ' + ' | '.join(head) + ' |', '|---|' + '---:|' * len(columns)]
        out += [f'| {reporting.label(law)} | ' + ' | '.join(_text(at.get((law, p, case)), g) for p, case in columns)
                + ' |' for law in laws]
        out.append('')
    return '\n'.join(out)


def write_matrix(bags: list[str | Path], out_dir: str | Path) -> dict:
    """Analyse ``bags`` and write matrix.md, matrix.json, matrix.csv into ``out_dir``."""
    cells = [cell(analyse(b)) for b in bags]
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    md = ['# ParaSync comparison matrix: every controller on every platform', '',
          'Each cell: the mean over joints of the RMSE of the tracking error e = q_d − q or of the synchronization '
          'error e_i − e_(i+1), from the bag\'s encoder readings and references, in each platform\'s display unit '
          '(in the column head). Flags: diverged (non-finite or above the platform\'s divergence level), cabinet '
          'trips, share of commands at the controller\'s limit.', '', markdown(cells),
          '| Bag | Platform | Case | Controller |', '|---|---|---|---|']
    md += [f"| {c['path']} | {c['platform']} | {c['case']} | {c['law']} |" for c in cells]
    (out / 'matrix.md').write_text('\n'.join(md) + '\n', encoding='utf-8')
    (out / 'matrix.json').write_text(json.dumps(cells, indent=2, ensure_ascii=False, default=str) + '\n',
                                     encoding='utf-8')
    with open(out / 'matrix.csv', 'w', newline='', encoding='utf-8') as fh:
        w = csv.DictWriter(fh, fieldnames=list(cells[0]) if cells else ['law'])
        w.writeheader()
        for c in cells:
            w.writerow({**c, 'trips': ';'.join(c['trips'])})
    return {'markdown': markdown(cells), 'cells': cells, 'report': out / 'matrix.md'}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='python -m parasync_record.matrix', description=__doc__.split('\n')[0])
    ap.add_argument('bags', nargs='+')
    ap.add_argument('-o', '--out-dir', default='matrix_report')
    a = ap.parse_args(argv)
    res = write_matrix(a.bags, a.out_dir)
    print(res['markdown'])
    print(f"Matrix: {res['report']}")
    return 0


if __name__ == '__main__':
    sys.exit(main())
