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

"""The Par4 comparison report: 001 Tables 3–8 (RMSE, degrees) and Figures 7–14, one section per case study.

``write_report(runs, out_dir)`` (called by ``parasync_record.report.write_report`` for this platform's runs)
writes

report.md       per case (the run's ``scenario``): tracking-error RMSE per joint (Tables 3, 5, 7) and
                synchronization-error RMSE per adjacent pair 1-2, 2-3, 3-4, 4-1 (Tables 4, 6, 8), in degrees,
                rows PD, SPD, SPD–TDE (then any other law), the paper's value in brackets; a health table
                (divergence, largest error, command saturation, cabinet trips) so an unstable run is never
                silent; the drives' load (:func:`drive_usage`: RMS motor torque against the rated torque, peak
                torque and speed against the limits); the runs' provenance and cabinet events
summary.json    every RMSE in rad and degrees (from the encoders, as 001's experiment; of the true state too where
                the runs have it), the paper's values, health, provenance
summary.csv     the same, one value per row
fig*.png        Figure 7 (desired and measured joint angles), 8/11/13 (tracking errors), 9/12/14
                (synchronization errors), 10 (control signals), for the runs analysed with series

Tables 7–8 of the paper repeat Tables 5–6 digit for digit (a copy error in 001); they are quoted as printed.

Only the layout is here (numbers, titles, the paper's values, the figures, the case grouping); the machinery is
:mod:`parasync_core.reporting`.
"""
from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from ... import reporting
from ...reporting import Run

LAW_ORDER = ('pd', 'spd', 'spd_tde')
GROUPS = ('tracking', 'synchronization')
PAIRS = ('Joints 1 and 2', 'Joints 2 and 3', 'Joints 3 and 4', 'Joints 4 and 1')
JOINTS = ('Joint 1', 'Joint 2', 'Joint 3', 'Joint 4')
#: case → (title, (tracking table, synchronization table), (tracking figure, synchronization figure))
CASES = {'case1': ('Case study 1: nominal, α = I', (3, 4), (8, 9)),
         'case2': ('Case study 2: 2 kg load, α = I', (5, 6), (11, 12)),
         'case3': ('Case study 3: loss of efficiency at 10, 15 and 30 s', (7, 8), (13, 14))}
_T5 = {'pd': [0.3590, 0.3525, 0.3062, 0.3618], 'spd': [0.3400, 0.3452, 0.3032, 0.3602],
       'spd_tde': [0.0271, 0.0253, 0.0260, 0.0285]}
_T6 = {'pd': [0.2308, 0.2408, 0.1512, 0.1767], 'spd': [0.1837, 0.1975, 0.1310, 0.1704],
       'spd_tde': [0.0337, 0.0305, 0.0324, 0.0364]}
#: 001 Tables 3–8 [deg]; Tables 7–8 as printed (= Tables 5–6)
PAPER = {('case1', 'tracking'): {'pd': [0.2493, 0.2590, 0.2393, 0.2357], 'spd': [0.2397, 0.2537, 0.2333, 0.2355],
                                 'spd_tde': [0.0216, 0.0207, 0.0218, 0.0270]},
         ('case1', 'synchronization'): {'pd': [0.1781, 0.1834, 0.1233, 0.1437],
                                        'spd': [0.1328, 0.1530, 0.1100, 0.1342],
                                        'spd_tde': [0.0264, 0.0275, 0.0271, 0.0297]},
         ('case2', 'tracking'): _T5, ('case2', 'synchronization'): _T6,
         ('case3', 'tracking'): _T5, ('case3', 'synchronization'): _T6}
#: the keys of a run in summary.json
RUN_KEYS = ('law', 'scenario', 'path', 'ticks', 'duration', 'servo_period', 'truncated', 'warnings', 'health',
            'drive', 'cabinet_events')


def drive_usage(applied: np.ndarray, q_meas: np.ndarray, Ts: float, rig: dict) -> dict | None:
    """How hard a run drove the motors: motor torque τ_m = τ / (η n) from the applied arm torques ``applied``
    [N·m], its RMS over the run (the continuous, thermal load) as a share of the rated torque, its peak; the motor
    speed n |Δq| / Ts from the encoder readings [r/min], its peak. None for a rig that does not state its drive."""
    if 'torque_ratio' not in rig:
        return None
    tau = np.asarray(applied, dtype=float) / rig['torque_ratio']
    with np.errstate(invalid='ignore'):
        rms = np.sqrt(np.nanmean(tau * tau, axis=0))
        speed = np.abs(np.diff(np.asarray(q_meas, dtype=float), axis=0)) / Ts * rig['gear_ratio'] * 60.0 / (2 * math.pi)
        peak_speed = np.nanmax(speed, axis=0) if len(speed) else np.zeros(tau.shape[1])
    return {'rms_torque': rms.tolist(), 'rms_of_rated': (rms / rig['rated_torque']).tolist(),
            'peak_torque': np.nanmax(np.abs(tau), axis=0).tolist(), 'peak_speed': peak_speed.tolist(),
            'rated_torque': rig['rated_torque'], 'torque_limit': rig['torque_limit'],
            'rated_speed': rig['rated_speed'], 'max_speed': rig['max_speed']}


def drive_markdown(cases: dict[str, list[Run]]) -> list[str]:
    """'## Drive usage': per run and joint the RMS motor torque [% of rated], the peak torque [N·m] and the peak
    motor speed [r/min]; [] when no run states its drive."""
    rows, d = [], None
    for case, rs in cases.items():
        for r in rs:
            d = r.summary.get('drive') or d
            u = r.summary.get('drive')
            if u:
                rows.append([case, r.label, *(f'{100 * v:.1f}' for v in u['rms_of_rated']),
                             f"{max(u['peak_torque']):.2f}", f"{max(u['peak_speed']):.0f}"])
    if not rows:
        return []
    head = ['Case', 'Controller', *(f'RMS τ_m {j} [%]' for j in range(1, len(rows[0]) - 3)), 'peak τ_m [N·m]',
            'peak speed [r/min]']
    return ['## Drive usage', '', f"Motor torque τ_m = τ / (η n) from the applied torque: its RMS over the run against "
            f"the rated {d['rated_torque']:g} N·m (continuous duty needs ≤ 100 %), its peak against the maximum "
            f"{d['torque_limit']:g} N·m; the motor speed from the encoders against the rated {d['rated_speed']:g} and "
            f"maximum {d['max_speed']:g} r/min.", '',
            *reporting.md_table(head, rows, 'll' + 'r' * (len(head) - 2)), '']


def _labelled(runs: list[Run]) -> list[Run]:
    """Each run of one case labelled by its controller (law registry; the case is a column, so a law may repeat
    across cases), with its bag's name where the case has the law twice (e.g. paper and tuned gains)."""
    laws = [r.law for r in runs]

    def name(i: int, r: Run) -> str:
        path = r.summary.get('path')
        return f' [{Path(path).stem if path else i + 1}]' if laws.count(r.law) > 1 else ''
    return [replace(r, label=reporting.label(r.law) + name(i, r)) for i, r in enumerate(runs)]


def _order(runs: list[Run]) -> list[Run]:
    rank = {law: i for i, law in enumerate(LAW_ORDER)}
    return sorted(runs, key=lambda r: rank.get(r.law, len(rank)))


def by_case(runs: list[Run]) -> dict[str, list[Run]]:
    """Runs grouped by scenario (the paper's cases first), each group in the paper's row order."""
    cases: dict[str, list] = {}
    for r in runs:
        cases.setdefault(r.summary.get('scenario') or 'unlabelled', []).append(r)
    keys = [c for c in CASES if c in cases] + sorted(c for c in cases if c not in CASES)
    return {c: _labelled(_order(cases[c])) for c in keys}


def rmse_deg(run: Run, group: str) -> np.ndarray:
    return np.degrees(np.asarray(run.summary[group]['rmse'], dtype=float))


def _cell(v: float, paper: float | None) -> str:
    s = reporting.fmt(v, '.4f')
    return s if paper is None else f'{s} [{paper:.4f}]'


def table_markdown(case: str, runs: list[Run], group: str) -> str:
    """Tables 3–8 of 001: rows = controllers, columns = joints (tracking) or adjacent pairs (synchronization)."""
    number = CASES.get(case, (None, (None, None)))[1][GROUPS.index(group)]
    what = 'tracking error at each joint' if group == 'tracking' else 'synchronous error among two adjacent joints'
    title = f'Table {number}. ' if number else ''
    paper = PAPER.get((case, group), {})
    rows = []
    for r in runs:
        ref = paper.get(r.law)
        rows.append([r.label, *(_cell(v, None if ref is None else ref[i]) for i, v in enumerate(rmse_deg(r, group)))])
    lines = [f'**{title}Root-mean-square error of the {what}** (deg; 001 in brackets).', '',
             *reporting.md_table(['Controllers', *(JOINTS if group == 'tracking' else PAIRS)], rows)]
    return '\n'.join(lines) + '\n'


def true_markdown(cases: dict[str, list[Run]]) -> list[str]:
    """The tracking and synchronization RMSE of the true state per case (runs that all have it), [] otherwise."""
    runs = [r for rs in cases.values() for r in rs]
    if not reporting.has_truth(runs):
        return []
    md = ['## The true state (simulation only)', '', reporting.basis_sentence('true') + ' 001 measured with the '
          'encoders, so the tables above are the comparable ones; these show what the encoders add.', '']
    for case, rs in cases.items():
        true = reporting.on_basis(rs, 'true')
        md += [f'### {CASES.get(case, (case,))[0]} (true state)', '', table_markdown(case, true, 'tracking'),
               table_markdown(case, true, 'synchronization')]
    return md


def health_markdown(cases: dict[str, list[Run]]) -> str:
    """One row per run: divergence, largest |e|, command saturation, cabinet trips."""
    platform = reporting.platform_of([r for rs in cases.values() for r in rs])
    return reporting.health_markdown([((case, r.label), r.summary) for case, rs in cases.items() for r in rs],
                                     ('Case', 'Controller'), platform)


def case_figures(case: str, runs: list[Run], out: Path) -> list[Path]:
    """Figures 8/9 (11/12, 13/14) of a case; Figures 7 and 10 for case 1 (runs analysed with series)."""
    runs = [r for r in runs if r.series is not None and r.summary.get('timeseries') is not None]
    if not runs:
        return []
    n_track, n_sync = CASES[case][2] if case in CASES else (None, None)
    file = lambda n, what: out / (f'fig{n}_{what}_{case}.png' if n else f'{what}_{case}.png')  # noqa: E731
    title = lambda n, text: f'Figure {n}. {text} ({case})' if n else f'{text} ({case})'  # noqa: E731
    ts = lambda r: r.summary['timeseries']  # noqa: E731

    def plot(names, ylabel, text, n, what, curve, reference=None):
        return reporting.plot_panels(file(n, what), title(n, text), [(name, ylabel) for name in names],
                                     [(r.label, *curve(r)) for r in runs], reference=reference, height=2.2,
                                     dpi=110)

    made = [plot(JOINTS, '$e$ [deg]', 'Tracking error at each joint', n_track, 'tracking',
                 lambda r: (r.series.t, np.degrees(r.series.tracking))),
            plot(PAIRS, '$e_s$ [deg]', 'Synchronous errors among the joints', n_sync, 'synchronization',
                 lambda r: (r.series.t, np.degrees(r.series.synchronization)))]
    if case == 'case1':
        made.append(plot(JOINTS, 'q [deg]', 'Desired and response signals at the joints', 7, 'joint_angles',
                         lambda r: (ts(r).t, np.degrees(ts(r).q_meas)),
                         reference=(ts(runs[0]).t, np.degrees(ts(runs[0]).q_ref))))
        made.append(plot(JOINTS, 'u [V]', 'Signal control input at each joint', 10, 'control',
                         lambda r: (ts(r).t, ts(r).command)))
    return made


def _json(r: Run) -> dict:
    s = r.summary
    d = {k: s.get(k) for k in RUN_KEYS}
    d['label'] = r.label
    d['rmse_rad'] = {g: s[g]['rmse'] for g in GROUPS}
    d['rmse_deg'] = {g: rmse_deg(r, g).tolist() for g in GROUPS}
    d['paper_deg'] = {g: PAPER.get((s.get('scenario'), g), {}).get(r.law) for g in GROUPS}
    d['true_rmse_rad'] = {g: s['true'][g]['rmse'] for g in GROUPS} if s.get('true') else None
    return d


def write_report(runs: Iterable[Any], out_dir: str | Path, figures: bool = True) -> dict[str, Any]:
    """Write report.md, summary.json, summary.csv and the figures; ``runs``: analyse() dicts (with 'series' and
    'timeseries' for the figures) or :class:`~parasync_core.reporting.Run` objects."""
    rs_all = reporting.make_runs(runs)
    if not rs_all:
        raise ValueError('no runs to report')
    platform = reporting.platform_of(rs_all)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cases = by_case(rs_all)
    tables, figs = [], []
    for case, rs in cases.items():
        tables += [f'### {CASES.get(case, (case,))[0]}', '', table_markdown(case, rs, 'tracking'),
                   table_markdown(case, rs, 'synchronization')]
        if figures:
            figs += case_figures(case, rs, out)
    md_tables = '\n'.join(tables)
    ordered = [(case, r) for case, rs in cases.items() for r in rs]
    keyed = lambda what: [((case, r.label), what(r)) for case, r in ordered]  # noqa: E731
    md = ['# ParaSync run comparison: the 4-DOF parallel robot (001)', '',
          f'{reporting.PRIMARY_DATA} (arm angles); synchronization errors e_i − e_(i+1) in the ring 1-2, 2-3, 3-4, '
          '4-1 (001 eq. 11). RMSE as 001 eq. 39 over the whole run. ' + reporting.basis_sentence('encoders')
          + ' (001\'s Tables 3–8 are its experiments.) Tables 7–8 of 001 repeat Tables 5–6 (a copy error in the '
          'paper); they are quoted as printed.', '', md_tables, *true_markdown(cases), '## Health of the runs', '',
          reporting.health_note(platform, '°'), '', health_markdown(cases), *drive_markdown(cases),
          *reporting.runs_markdown(keyed(lambda r: r.summary), ('Case', 'Controller'))]
    md += reporting.servo_markdown(keyed(lambda r: r.summary.get('servo')), ('Case', 'Controller'),
                                   reporting.SERVO_COLUMNS[:-1])
    md += reporting.events_markdown([((case, r.label), e) for case, r in ordered
                                     for e in r.summary.get('cabinet_events', [])], ('Case', 'Controller'), 'list')
    md += reporting.warnings_markdown([((case, r.label), w) for case, r in ordered
                                       for w in r.summary.get('warnings', [])])
    md += reporting.figures_markdown([(p.stem, p.name) for p in figs])
    (out / 'report.md').write_text('\n'.join(md) + '\n', encoding='utf-8')
    reporting.write_json(out / 'summary.json', {
        'platform': platform.name, 'units': {'rmse_rad': 'rad', 'rmse_deg': 'deg'},
        'runs': [_json(r) for _, r in ordered], 'figures': [p.name for p in figs]})
    rows = [['scenario', 'law', 'bag', 'group', 'axis', 'rmse_rad', 'rmse_deg', 'paper_deg', 'true_rmse_rad']]
    for case, r in ordered:
        true = r.summary.get('true') or {}
        for g in GROUPS:
            paper = PAPER.get((case, g), {}).get(r.law)
            for i, (v, name) in enumerate(zip(r.summary[g]['rmse'], JOINTS if g == 'tracking' else PAIRS)):
                rows.append([case, r.law, r.summary.get('path') or '', g, name, repr(v), repr(math.degrees(v)),
                             '' if paper is None else paper[i], repr(true[g]['rmse'][i]) if g in true else ''])
    reporting.write_csv(out / 'summary.csv', rows)
    return reporting.result(out, md_tables, figs, None)
