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

"""The fair comparison of a platform's laws: every law tuned with the same budget, plants and constraints
(``parasync-tune`` per law), then the paper gains and the tuned gains run through the node graph; one report.

    python -m parasync_tune.fair files TUNING.yaml LAW OVERLAY.yaml   the graph run's files (printed), one per line
    python -m parasync_tune.fair report RUN LAW [LAW …]                write RUN/fair.md
    (scripts/fair_job.sh calls both)

RUN holds ``tune_<law>/`` (the tunings) and ``<law>_paper/``, ``<law>_tuned/`` (the graph runs' bags: the
evidence). ``RUN/fair.md`` gets, per law, the paper and the tuned gains on the perturbed plants (from the
tunings) and on the nominal plant through the graph (from the bags, encoder readings, :mod:`parasync_core.metrics`);
then every law's best feasible candidate at the same ripple — the first law's paper ripple and twice it — so that
a law's advantage is measured at matched stiffness cost, not at whatever its paper gains happen to cost.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import yaml

from parasync_core import metrics
from parasync_core.reporting import fmt, md_table
from parasync_record import analysis


def trials(run: Path, law: str) -> list[dict]:
    return pq.read_table(run / f'tune_{law}' / 'trials.parquet').to_pylist()


def best_within(rows: list[dict], ripple: float) -> dict | None:
    ok = [r for r in rows if r['feasible'] and r['ripple'] <= ripple]
    return min(ok, key=lambda r: (r['objective'], r['trial'])) if ok else None


def shortfall(rows: list[dict]) -> str:
    """Why no candidate qualified: per constraint some candidate missed, how many met it and how many met every
    other one (those it alone kept out)."""
    names = [k.split('.', 1)[1] for k in rows[0] if k.startswith('violation.')]
    met = {n: [r[f'violation.{n}'] <= 0.0 for r in rows] for n in names}
    parts = []
    for n in names:
        if all(met[n]):
            continue
        alone = sum(all(met[m][i] for m in names if m != n) for i in range(len(rows)))
        parts.append(f'{n} met by {sum(met[n])} ({alone} met every other)')
    return f'no feasible candidate of {len(rows)}: ' + '; '.join(parts)


def bag_stats(bag: Path, stat: str) -> dict[str, list[float]]:
    """Per joint ``stat`` (mae, rmse) of the tracking and synchronization errors of a recorded run [SI]."""
    ts = analysis.load_run(bag)
    s = metrics.summary(metrics.error_series(ts.t, ts.q_ref, ts.q_meas))
    return {g: s[g][stat] for g in ('tracking', 'synchronization')}


def per_joint(row: dict, group: str, stat: str) -> list[float]:
    return [v for k, v in sorted(row.items()) if k.startswith(f'mean.{group}.{stat}.')]


def report(run: Path, laws: list[str]) -> list[str]:
    record = yaml.safe_load((run / f'tune_{laws[0]}' / 'tuning.yaml').read_text())
    stat = next(iter(record['tuning'].get('objective', {}).get('weights', {'tracking.mae': 1})), 'tracking.mae')
    stat = stat.split('.')[1]
    scale = 1e6
    lines = [f'# Fair comparison: {", ".join(laws)}', '',
             f'Every law tuned by `parasync-tune {record["path"]}` with the same budget, plants (seed '
             f'{record["seeds"]["plants"]}) and constraints; errors in µm or µrad ({stat.upper()}, ×1e6 of SI).', '',
             '## Paper gains and tuned gains', '']
    rows = []
    for law in laws:
        t = trials(run, law)
        rec = yaml.safe_load((run / f'tune_{law}' / 'tuning.yaml').read_text())
        best = t[rec['best_trial']] if rec['best_trial'] is not None else None
        for name, r in (('paper', t[0]), ('tuned', best)):
            if r is None:
                rows.append([law, name, shortfall(t)] + [''] * 6)
                continue
            bag = run / f'{law}_{name}'          # the run's bag folder
            g = bag_stats(bag, stat) if bag.exists() else None
            rows.append([law, name, fmt(r['objective'] * scale, '.3g'), fmt(r['ripple'], '.3g'),
                         f'{fmt(r["gain_margin_db"], ".1f")} / {fmt(r["phase_margin_deg"], ".0f")}',
                         'yes' if r['feasible'] else 'no',
                         _vec(g['tracking'], scale) if g else '—', _vec(g['synchronization'], scale) if g else '—',
                         bag.name if g else '—'])
    lines += md_table(['law', 'gains', 'objective, plants', 'ripple', 'min GM dB / PM °', 'feasible',
                       'tracking, graph', 'synchronization, graph', 'bag'], rows) + ['']
    reference = trials(run, laws[0])[0]['ripple']
    lines += [f'## At the same ripple ({laws[0]}\'s paper ripple R = {reference:.3g} and 2R)', '']
    rows = []
    for k in (1.0, 2.0):
        for law in laws:
            r = best_within(trials(run, law), k * reference)
            rows.append([f'{k:g}R', law, str(r['trial']) if r else '—',
                         fmt(r['objective'] * scale, '.3g') if r else '—',
                         _vec(per_joint(r, 'tracking', stat), scale) if r else '—',
                         _vec(per_joint(r, 'synchronization', stat), scale) if r else '—'])
    lines += md_table(['ripple ≤', 'law', 'trial', 'objective', 'tracking (mean over plants)',
                       'synchronization (mean over plants)'], rows) + ['']
    lines += ['## Each law against its own paper gains', '']
    rows = []
    for law in laws:
        t = trials(run, law)
        base = t[0]
        for k in (1.0, 2.0):
            r = best_within(t, k * base['ripple'])
            pairs = zip(per_joint(r, 'tracking', stat), per_joint(base, 'tracking', stat)) if r else []
            red = [100 * (1 - a / b) for a, b in pairs]
            rows.append([law, f'{k:g}× its own', str(r['trial']) if r else '—',
                         ', '.join(f'{x:.0f} %' for x in red) or '—',
                         'yes' if red and min(red) > 0 else 'no'])
    lines += md_table(['law', 'ripple ≤', 'trial', 'tracking reduction per joint vs paper', 'better on every joint'],
                      rows)
    return lines


def _vec(v, scale: float) -> str:
    return ', '.join(fmt(x * scale, '.3g') if math.isfinite(x) else '—' for x in np.asarray(v, dtype=float))


def run_files(tuning_path: str, law: str, overlay: Path) -> list[str]:
    """The parameter files of ``law``'s graph run with its paper gains: the tuning's base files and a new overlay
    with the tuning's fixed keys and the law (add ``tune_<law>/tuned.yaml`` for the tuned gains)."""
    from parasync_record import outputs

    from .tune_spec import load
    from .variation import parse_key
    t = load(tuning_path, law)
    fixed = {**t.plants.fixed, 'controller.law': law}
    doc = t.plants.base.overlay(str(overlay), {parse_key(k): v for k, v in fixed.items()}, {})
    with open(outputs.new_file(overlay, 'overlay'), 'x') as f:
        f.write(doc.yaml())
    return [f.name for f in t.plants.base.files] + [str(overlay)]


def main(argv: list[str] | None = None) -> int:
    from parasync_core.params.reader import ConfigError
    from parasync_record.outputs import OutputError
    ap = argparse.ArgumentParser(prog='python -m parasync_tune.fair', description=__doc__.split('\n')[0])
    sub = ap.add_subparsers(dest='what', required=True)
    f = sub.add_parser('files')
    f.add_argument('tuning')
    f.add_argument('law')
    f.add_argument('overlay', type=Path)
    r = sub.add_parser('report')
    r.add_argument('run', type=Path)
    r.add_argument('laws', nargs='+')
    a = ap.parse_args(argv)
    if a.what == 'files':
        try:
            print('\n'.join(run_files(a.tuning, a.law, a.overlay)))
        except (ConfigError, OutputError) as exc:
            print(f'parasync_tune.fair: {exc}', file=sys.stderr)
            return 2
        return 0
    missing = [law for law in a.laws if not (a.run / f'tune_{law}' / 'trials.parquet').exists()]
    if missing:
        print(f'parasync_tune.fair: {a.run}: no tuning of {", ".join(missing)}', file=sys.stderr)
        return 2
    out = a.run / 'fair.md'
    if out.exists():
        print(f'parasync_tune.fair: {out}: exists (never overwritten)', file=sys.stderr)
        return 2
    out.write_text('\n'.join(report(a.run, a.laws)) + '\n')
    print(f'fair comparison: {out}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
