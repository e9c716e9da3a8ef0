"""The Par4 comparison report: 001 Tables 3–8 (RMSE, degrees) and Figures 7–14, one section per case study.

``write_report(runs, out_dir)`` (called by :func:`parasync_record.report.write_report` when every run is a Par4
run) writes

report.md       per case (the run's ``scenario``): tracking-error RMSE per joint (Tables 3, 5, 7) and
                synchronization-error RMSE per adjacent pair 1-2, 2-3, 3-4, 4-1 (Tables 4, 6, 8), in degrees,
                rows PD, SPD, SPD–TDE (then any other law), the paper's value in brackets; a health table
                (divergence, largest error, command saturation, cabinet trips) so an unstable run is never
                silent; the runs' provenance and cabinet events
summary.json    every RMSE in rad and degrees, the paper's values, health, provenance
summary.csv     the same, one value per row
fig*.png        Figure 7 (desired and measured joint angles), 8/11/13 (tracking errors), 9/12/14
                (synchronization errors), 10 (control signals), for the runs analysed with series

Tables 7–8 of the paper repeat Tables 5–6 digit for digit (a copy error in 001); they are quoted as printed.
"""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from parasync_core import platforms
from parasync_core.control.laws import LAWS

LAW_ORDER = ('pd', 'spd', 'spd_tde')
LABELS = {name: law.label for name, law in LAWS.items()}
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


def _order(runs: list) -> list:
    rank = {law: i for i, law in enumerate(LAW_ORDER)}
    return sorted(runs, key=lambda r: rank.get(r.law, len(rank)))


def by_case(runs: list) -> dict[str, list]:
    """Runs grouped by scenario (the paper's cases first), each group in the paper's row order."""
    cases: dict[str, list] = {}
    for r in runs:
        cases.setdefault(r.summary.get('scenario') or 'unlabelled', []).append(r)
    keys = [c for c in CASES if c in cases] + sorted(c for c in cases if c not in CASES)
    return {c: _order(cases[c]) for c in keys}


def rmse_deg(run, group: str) -> np.ndarray:
    return np.degrees(np.asarray(run.summary[group]['rmse'], dtype=float))


def _cell(v: float, paper: float | None) -> str:
    s = f'{v:.4f}' if math.isfinite(v) else '—'
    return s if paper is None else f'{s} [{paper:.4f}]'


def table_markdown(case: str, runs: list, group: str) -> str:
    """Tables 3–8 of 001: rows = controllers, columns = joints (tracking) or adjacent pairs (synchronization)."""
    number = CASES.get(case, (None, (None, None)))[1][GROUPS.index(group)]
    what = 'tracking error at each joint' if group == 'tracking' else 'synchronous error among two adjacent joints'
    title = f'Table {number}. ' if number else ''
    paper = PAPER.get((case, group), {})
    head = ['Controllers', *(JOINTS if group == 'tracking' else PAIRS)]
    lines = [f'**{title}Root-mean-square error of the {what}** (deg; 001 in brackets).', '',
             '| ' + ' | '.join(head) + ' |', '|---|' + '---:|' * 4]
    for r in runs:
        ref = paper.get(r.law)
        cells = [_cell(v, None if ref is None else ref[i]) for i, v in enumerate(rmse_deg(r, group))]
        lines.append(f'| {LABELS.get(r.law, r.law)} | ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines) + '\n'


def health_markdown(cases: dict[str, list]) -> str:
    """One row per run: divergence, largest |e|, command saturation, cabinet trips."""
    lines = ['| Case | Controller | Diverged | max abs(e) [deg] | Saturated commands [%] | Cabinet trips |',
             '|---|---|---|---:|---:|---|']
    for case, runs in cases.items():
        for r in runs:
            h = r.summary['health']
            sat = 100.0 * h['saturation_total']
            lines.append(f"| {case} | {LABELS.get(r.law, r.law)} | {'**YES**' if h['diverged'] else 'no'} | "
                         f"{np.degrees(max(h['max_abs_error'])):.4f} | {sat:.2f} | "
                         f"{', '.join(h['trips']) or '—'} |")
    return '\n'.join(lines) + '\n'


def _plot(runs: list, values, names: tuple[str, ...], ylabel: str, title: str, path: Path, reference=None) -> Path:
    """One subplot per joint/pair: ``values(run, i) -> (t, y)``; ``reference(i)`` drawn solid black if given."""
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(len(names), 1, figsize=(8, 2.2 * len(names) + 0.6), sharex=True, squeeze=False)
    for i, name in enumerate(names):
        ax = axs[i, 0]
        if reference is not None:
            ax.plot(*reference(i), 'k-', lw=1.0, label='desired')
        for r in runs:
            ax.plot(*values(r, i), lw=0.8, ls='--' if reference is not None else '-', label=LABELS.get(r.law, r.law))
        ax.set_title(f'({chr(97 + i)}) {name}', fontsize=10, loc='left')
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
    axs[-1, 0].set_xlabel('time t [s]')
    axs[0, 0].legend(loc='upper right', fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def figures(case: str, runs: list, out: Path) -> list[Path]:
    """Figures 8/9 (11/12, 13/14) of a case; Figures 7 and 10 for case 1 (runs analysed with series)."""
    runs = [r for r in runs if r.series is not None and r.summary.get('timeseries') is not None]
    if not runs:
        return []
    n_track, n_sync = CASES[case][2] if case in CASES else (None, None)
    file = lambda n, what: out / (f'fig{n}_{what}_{case}.png' if n else f'{what}_{case}.png')  # noqa: E731
    title = lambda n, text: f'Figure {n}. {text} ({case})' if n else f'{text} ({case})'  # noqa: E731
    err = lambda g: lambda r, i: (r.series.t, np.degrees(getattr(r.series, g)[:, i]))  # noqa: E731
    ts = lambda r: r.summary['timeseries']  # noqa: E731
    made = [_plot(runs, err('tracking'), JOINTS, 'e [deg]', title(n_track, 'Tracking error at each joint'),
                  file(n_track, 'tracking')),
            _plot(runs, err('synchronization'), PAIRS, 'e_s [deg]', title(n_sync, 'Synchronous errors among the '
                  'joints'), file(n_sync, 'synchronization'))]
    if case == 'case1':
        made.append(_plot(runs, lambda r, i: (ts(r).t, np.degrees(ts(r).q_meas[:, i])), JOINTS, 'q [deg]',
                          title(7, 'Desired and response signals at the joints'), file(7, 'joint_angles'),
                          reference=lambda i: (ts(runs[0]).t, np.degrees(ts(runs[0]).q_ref[:, i]))))
        made.append(_plot(runs, lambda r, i: (ts(r).t, ts(r).command[:, i]), JOINTS, 'u [V]',
                          title(10, 'Signal control input at each joint'), file(10, 'control')))
    return made


def _json(r) -> dict:
    s = r.summary
    d = {k: s.get(k) for k in ('law', 'scenario', 'path', 'ticks', 'duration', 'servo_period', 'truncated',
                               'warnings', 'health', 'cabinet_events')}
    d['label'] = LABELS.get(r.law, r.law)
    d['rmse_rad'] = {g: s[g]['rmse'] for g in GROUPS}
    d['rmse_deg'] = {g: rmse_deg(r, g).tolist() for g in GROUPS}
    d['paper_deg'] = {g: PAPER.get((s.get('scenario'), g), {}).get(r.law) for g in GROUPS}
    return d


def _finite(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    return x


def write_report(runs: list, out_dir: str | Path, with_figures: bool = True) -> dict[str, Any]:
    """Write report.md, summary.json, summary.csv and the figures; ``runs`` are report.Run objects."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cases = by_case(runs)
    tables, figs = [], []
    for case, rs in cases.items():
        tables += [f'### {CASES.get(case, (case,))[0]}', '', table_markdown(case, rs, 'tracking'),
                   table_markdown(case, rs, 'synchronization')]
        if with_figures:
            figs += figures(case, rs, out)
    md_tables = '\n'.join(tables)
    md = ['# ParaSync run comparison: the 4-DOF parallel robot (001)', '',
          'Errors rebuilt from the bags\' primary data only: joint reference q_d(t_k) and encoder readings q(t_k) '
          '(arm angles); synchronization errors e_i − e_(i+1) in the ring 1-2, 2-3, 3-4, 4-1 (001 eq. 11). RMSE '
          'as 001 eq. 39 over the whole run. Tables 7–8 of 001 repeat Tables 5–6 (a copy error in the paper); '
          'they are quoted as printed.', '', md_tables, '## Health of the runs', '',
          'Diverged: a non-finite error or |e| > '
          f'{np.degrees(platforms.get("par4").divergence):.0f}° at some tick. Saturated: share of commands at the '
          'controller\'s limit (the amplifier input range). Trips: the cabinet disabled the amplifiers.', '',
          health_markdown(cases), '## Runs', '', '| Case | Controller | Bag | Ticks | Ts [s] | Duration [s] |',
          '|---|---|---|---:|---:|---:|']
    for case, rs in cases.items():
        for r in rs:
            s = r.summary
            md.append(f"| {case} | {LABELS.get(r.law, r.law)} | {s.get('path') or '—'} | {s.get('ticks')} | "
                      f"{s.get('servo_period'):g} | {s.get('duration'):g} |")
    servo = [(case, r, r.summary['servo']) for case, rs in cases.items() for r in rs if r.summary.get('servo')]
    if servo:
        md += ['', '## Servo loop (real-time runs)', '',
               '| Case | Controller | Ticks | Overruns | Late commands | Missed commands | Jitter mean [µs] | '
               'Jitter max [µs] |', '|---|---|---:|---:|---:|---:|---:|---:|']
        md += [f"| {case} | {LABELS.get(r.law, r.law)} | {v['ticks']} | {v['overruns']} | {v['late_commands']} | "
               f"{v['missed_commands']} | {v['jitter_mean_us']:.1f} | {v['jitter_max_us']:.1f} |"
               for case, r, v in servo]
    events = [(case, r, e) for case, rs in cases.items() for r in rs for e in r.summary.get('cabinet_events', [])]
    if events:
        md += ['', '## Cabinet events', ''] + [
            f"- {case} {LABELS.get(r.law, r.law)}: t = {e.get('t', float('nan')):.3f} s {e.get('event')} "
            f"{e.get('fault', '') or e.get('reason', '')}" for case, r, e in events]
    warns = [(case, r, w) for case, rs in cases.items() for r in rs for w in r.summary.get('warnings', [])]
    if warns:
        md += ['', '## Warnings', ''] + [f'- {case} {LABELS.get(r.law, r.law)}: {w}' for case, r, w in warns]
    if figs:
        md += ['', '## Figures', ''] + [f'![{p.stem}]({p.name})\n' for p in figs]
    (out / 'report.md').write_text('\n'.join(md) + '\n', encoding='utf-8')
    summary = {'platform': 'par4', 'units': {'rmse_rad': 'rad', 'rmse_deg': 'deg'},
               'runs': [_json(r) for rs in cases.values() for r in rs], 'figures': [p.name for p in figs]}
    (out / 'summary.json').write_text(json.dumps(_finite(summary), indent=2, ensure_ascii=False) + '\n',
                                      encoding='utf-8')
    with open(out / 'summary.csv', 'w', newline='', encoding='utf-8') as fh:
        w = csv.writer(fh)
        w.writerow(['scenario', 'law', 'bag', 'group', 'axis', 'rmse_rad', 'rmse_deg', 'paper_deg'])
        for case, rs in cases.items():
            for r in rs:
                for g in GROUPS:
                    paper = PAPER.get((case, g), {}).get(r.law)
                    for i, (v, name) in enumerate(zip(r.summary[g]['rmse'], JOINTS if g == 'tracking' else PAIRS)):
                        w.writerow([case, r.law, r.summary.get('path') or '', g, name, repr(v),
                                    repr(math.degrees(v)), '' if paper is None else paper[i]])
    return {'report': out / 'report.md', 'json': out / 'summary.json', 'csv': out / 'summary.csv',
            'figures': figs, 'markdown_tables': md_tables, 'baseline': None}
