"""The comparison report of several runs, laid out like 000 Tables 1–3 and Figures 5–7.

``write_report(runs, out_dir)`` writes

report.md       Table 1 (tracking error STD/MAE per motor, µm), Table 2 (synchronization error, µm), Table 3
                (task-axis error X, Z in µm and B in µrad), one row per run plus "Reduction (%)" rows, the
                runs' provenance and warnings, and the figures
summary.json    every statistic (STD, MAE, RMSE) in SI units and display units, reductions, provenance
summary.csv     the same, one value per row (long format)
fig5_tracking_error.png, fig6_synchronization_error.png, fig7_task_error.png   (runs analysed with series)

Baseline: the first run whose law is ``apd_dc`` if some other run is ``sc_dc`` (the paper's comparison),
otherwise the first run. Every other run gets a row "Reduction (%) (<run> vs <baseline>)" =
``metrics.reduction_percent(baseline, run)`` of each STD/MAE column.
"""
from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from parasync_core import metrics
from parasync_core.control.laws import LAWS
from parasync_core import topics as tp
from parasync_core.timeseries import TimeSeries

LAW_LABELS = {name: law.label for name, law in LAWS.items()}
BASELINE_LAW, PROPOSED_LAW = 'apd_dc', 'sc_dc'
GROUPS = ('tracking', 'synchronization', 'task')
STATS = ('std', 'mae')  # the paper's columns; RMSE is in summary.json / summary.csv
TITLES = {'tracking': 'Table 1. Tracking error of each motor',
          'synchronization': 'Table 2. Synchronization error of each motor',
          'task': 'Table 3. Tracking error of each drive axis'}
FIGURES = {'tracking': ('fig5_tracking_error.png', 'Figure 5. Tracking error of each motor'),
           'synchronization': ('fig6_synchronization_error.png', 'Figure 6. Synchronization error of each motor'),
           'task': ('fig7_task_error.png', 'Figure 7. Tracking error of each drive axis')}
#: Plot at most this many points per curve (min/max envelope per bin beyond it).
MAX_PLOT_POINTS = 20000


def axes_of(group: str, n: int) -> list[tuple[str, str, str, float]]:
    """(axis name, SI unit, display unit, display factor) of each column of a group."""
    if group == 'task':
        return [('X', 'm', 'µm', 1e6), ('Z', 'm', 'µm', 1e6), ('B', 'rad', 'µrad', 1e6)][:n]
    return [(name, 'm', 'µm', 1e6) for name in tp.joint_names(n)]


@dataclass
class Run:
    """One analysed run as the report sees it."""

    label: str
    law: str
    summary: dict           # the analyse() dict (SI)
    series: Any = field(default=None, repr=False)  # metrics.ErrorSeries or None

    def values(self, group: str, stat: str) -> np.ndarray | None:
        g = self.summary.get(group)
        return None if g is None else np.asarray(g[stat], dtype=float)


def _as_summary(run: Any) -> dict:
    from .analysis import analyse, analyse_timeseries

    if isinstance(run, TimeSeries):
        return analyse_timeseries(run, series=True)
    if isinstance(run, (str, Path)):
        return analyse(run, series=True)
    if isinstance(run, dict):
        return run
    raise TypeError(f'a run must be an analyse() dict, a TimeSeries or a bag path, got {type(run).__name__}')


def make_runs(runs: Iterable[Any]) -> list[Run]:
    """Analyse paths/TimeSeries as needed and give every run a unique label (law, then bag name if needed)."""
    summaries = [_as_summary(r) for r in runs]
    labels = [s.get('label') or LAW_LABELS.get(s.get('law', ''), str(s.get('law', 'unknown'))) for s in summaries]
    out = []
    for i, (s, lab) in enumerate(zip(summaries, labels)):
        if labels.count(lab) > 1 and not s.get('label'):
            lab = f"{lab} [{Path(s['path']).stem if s.get('path') else i + 1}]"
        out.append(Run(lab, str(s.get('law', 'unknown')), s, s.get('series')))
    return out


def baseline_index(runs: list[Run]) -> int:
    """The paper's baseline (APD–DC) when the proposed law is also present, else the first run."""
    laws = [r.law for r in runs]
    if BASELINE_LAW in laws and PROPOSED_LAW in laws:
        return laws.index(BASELINE_LAW)
    return 0


def reductions(runs: list[Run], base: int) -> list[dict]:
    """[{label, vs, <group>: {std: [...], mae: [...], rmse: [...]}}] for every run but the baseline (%)."""
    out = []
    b = runs[base]
    for i, r in enumerate(runs):
        if i == base:
            continue
        row: dict = {'label': r.label, 'vs': b.label}
        for g in GROUPS:
            if b.summary.get(g) is None or r.summary.get(g) is None:
                continue
            with np.errstate(divide='ignore', invalid='ignore'):
                row[g] = {s: metrics.reduction_percent(b.values(g, s), r.values(g, s)).tolist()
                          for s in ('std', 'mae', 'rmse')}
        out.append(row)
    return out


def _fmt(v: float) -> str:
    return f'{v:.2f}' if math.isfinite(v) else '—'


def _width(runs: list[Run], group: str) -> int:
    return max((len(r.summary[group]['std']) for r in runs if r.summary.get(group)), default=0)


def table_markdown(runs: list[Run], group: str, base: int | None = None) -> str:
    """One of Tables 1–3 as a Markdown table (display units), '' if no run has that group."""
    n = _width(runs, group)
    if n == 0:
        return ''
    base = baseline_index(runs) if base is None else base
    axes = axes_of(group, n)
    unit = axes[0][2] if group != 'task' else None
    head = ['Control strategy'] + [f"{s.upper()} {a}" + (f' ({u})' if group == 'task' else '')
                                   for s in STATS for a, _, u, _ in axes]
    lines = [f"**{TITLES[group]}**" + (f' ({unit})' if unit else '') + '. STD with N − 1.', '',
             '| ' + ' | '.join(head) + ' |', '|' + '---|' + '---:|' * (len(head) - 1)]
    for r in runs:
        cells = []
        for s in STATS:
            v = r.values(group, s)
            cells += ['—'] * n if v is None else [_fmt(x * f) for x, (_, _, _, f) in zip(v, axes)]
        lines.append(f'| {r.label} | ' + ' | '.join(cells) + ' |')
    for red in reductions(runs, base):
        cells = []
        for s in STATS:
            v = red.get(group, {}).get(s)
            cells += ['—'] * n if v is None else [_fmt(x) for x in v]
        lines.append(f"| Reduction (%) ({red['label']} compared with {red['vs']}) | " + ' | '.join(cells) + ' |')
    return '\n'.join(lines) + '\n'


def tables_markdown(runs: list[Run], base: int | None = None) -> str:
    """Tables 1–3 (those with data), separated by blank lines."""
    return '\n'.join(t for t in (table_markdown(runs, g, base) for g in GROUPS) if t)


# ---------------------------------------------------------------------------------------------------- figures

def _envelope(t: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """At most ~MAX_PLOT_POINTS points: per bin, the min and the max (keeps peaks visible)."""
    N = len(t)
    if N <= MAX_PLOT_POINTS:
        return t, y
    size = -(-N // (MAX_PLOT_POINTS // 2))          # ceil: every sample lands in a bin, none is dropped
    bins = -(-N // size)
    yb = np.pad(y, (0, bins * size - N), mode='edge').reshape(bins, size)
    tb = t[::size]
    return np.repeat(tb, 2), np.stack([yb.min(axis=1), yb.max(axis=1)], axis=1).ravel()


def _figure(runs: list[Run], group: str, path: Path) -> Path | None:
    plotted = [r for r in runs if r.series is not None and getattr(r.series, group, None) is not None]
    if not plotted:
        return None
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    n = getattr(plotted[0].series, group).shape[1]
    axes = axes_of(group, n)
    fig, axs = plt.subplots(n, 1, figsize=(8, 2.4 * n + 0.6), sharex=True, squeeze=False)
    for i, (name, _, unit, f) in enumerate(axes):
        ax = axs[i, 0]
        for r in plotted:
            e = getattr(r.series, group)
            tt, yy = _envelope(np.asarray(r.series.t), e[:, i] * f)
            ax.plot(tt, yy, lw=0.8, label=r.label)
        what = 'motor' if group != 'task' else 'axis'
        ax.set_title(f'({chr(97 + i)}) {what} {name}', fontsize=10, loc='left')
        ax.set_ylabel(f'{"e_s" if group == "synchronization" else "e"} {name} [{unit}]')
        ax.grid(True, alpha=0.3)
        ax.axhline(0.0, color='k', lw=0.5)
    axs[-1, 0].set_xlabel('time t [s]')
    axs[0, 0].legend(loc='upper right', fontsize=8)
    fig.suptitle(FIGURES[group][1])
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


# ----------------------------------------------------------------------------------------- machine-readable

def _display(group: str, values: dict) -> dict:
    axes = axes_of(group, len(values['std']))
    return {s: [v * f for v, (_, _, _, f) in zip(values[s], axes)] for s in ('std', 'mae', 'rmse')}


def _json_run(r: Run) -> dict:
    s = r.summary
    d = {k: s.get(k) for k in ('law', 'path', 'ticks', 'duration', 'servo_period', 'truncated', 'warnings',
                               'alignment', 'mode', 'servo', 'cabinet_events')}
    d['label'] = r.label
    d['metrics_si'] = {g: s[g] for g in GROUPS if s.get(g)}
    d['metrics_display'] = {g: _display(g, s[g]) for g in GROUPS if s.get(g)}
    d['units'] = {g: {'si': [a[1] for a in axes_of(g, len(s[g]['std']))],
                      'display': [a[2] for a in axes_of(g, len(s[g]['std']))],
                      'axes': [a[0] for a in axes_of(g, len(s[g]['std']))]} for g in GROUPS if s.get(g)}
    return d


def _nan_to_none(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _nan_to_none(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_nan_to_none(v) for v in x]
    return x


def _csv_rows(runs: list[Run], reds: list[dict], base: Run) -> list[list]:
    rows = [['kind', 'label', 'law', 'bag', 'baseline', 'group', 'statistic', 'axis', 'value_si', 'si_unit',
             'value_display', 'display_unit']]
    for r in runs:
        for g in GROUPS:
            if not r.summary.get(g):
                continue
            axes = axes_of(g, len(r.summary[g]['std']))
            for s in ('std', 'mae', 'rmse'):
                for v, (a, su, du, f) in zip(r.summary[g][s], axes):
                    rows.append(['metric', r.label, r.law, r.summary.get('path') or '', '', g, s, a, repr(v), su,
                                 repr(v * f), du])
    for red in reds:
        r = next(x for x in runs if x.label == red['label'])
        for g in GROUPS:
            if g not in red:
                continue
            axes = axes_of(g, len(red[g]['std']))
            for s in ('std', 'mae', 'rmse'):
                for v, (a, _, _, _) in zip(red[g][s], axes):
                    rows.append(['reduction_percent', r.label, r.law, r.summary.get('path') or '', base.label, g, s,
                                 a, repr(v), '%', repr(v), '%'])
    return rows


# ------------------------------------------------------------------------------------------------------ main

def cabinet_markdown(rs: list[Run]) -> list[str]:
    """Servo-loop statistics of real-time runs and every cabinet event (faults, trips, e-stops, gain changes)."""
    md: list[str] = []
    servo = [(r.label, r.summary.get('servo')) for r in rs if r.summary.get('servo')]
    if servo:
        md += ['', '## Servo loop (real-time runs)', '',
               '| Run | Ticks | Overruns | Late commands | Missed commands | Jitter mean [µs] | Jitter max [µs] | '
               'Longest tick [µs] |', '|---|---:|---:|---:|---:|---:|---:|---:|']
        md += [f"| {lab} | {s['ticks']} | {s['overruns']} | {s['late_commands']} | {s['missed_commands']} | "
               f"{s['jitter_mean_us']:.1f} | {s['jitter_max_us']:.1f} | {s['busy_max_us']:.1f} |" for lab, s in servo]
    events = [(r.label, e) for r in rs for e in r.summary.get('cabinet_events') or []]
    if events:
        md += ['', '## Cabinet events', '', '| Run | Tick | t [s] | Event | Details |', '|---|---:|---:|---|---|']
        for lab, e in events:
            details = ', '.join(f'{k}={v}' for k, v in e.items() if k not in ('tick', 't', 'event', 'node'))
            md.append(f"| {lab} | {e.get('tick', '')} | {e.get('t', float('nan')):.4f} | {e.get('event')} | "
                      f'{details} |')
    return md


def write_report(runs: Iterable[Any], out_dir: str | Path, figures: bool = True) -> dict[str, Any]:
    """Write report.md, summary.json, summary.csv and (for runs with series) the figures into ``out_dir``.

    ``runs``: analyse() dicts (``analyse(path, series=True)`` for figures), bag paths, or loaded TimeSeries;
    an optional 'label' key in a dict overrides the row label. Returns {'report', 'json', 'csv', 'figures',
    'markdown_tables', 'baseline'}. Runs of the Par4 (001) get that paper's layout instead
    (:mod:`parasync_record.par4_report`); one report covers one platform.
    """
    rs = make_runs(runs)
    if not rs:
        raise ValueError('no runs to report')
    platforms = {r.summary.get('platform') or 'tapmp' for r in rs}
    if len(platforms) > 1:
        raise ValueError(f'runs of several platforms {sorted(platforms)}: write one report per platform')
    if platforms == {'par4'}:
        from . import par4_report
        return par4_report.write_report(rs, out_dir, figures)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    base = baseline_index(rs)
    reds = reductions(rs, base)
    tables = tables_markdown(rs, base)

    figs: list[Path] = []
    if figures:
        for g in GROUPS:
            p = _figure(rs, g, out / FIGURES[g][0])
            if p is not None:
                figs.append(p)

    md = ['# ParaSync run comparison', '',
          'Errors rebuilt from the bags\' primary data only: joint reference q_d(t_k) and encoder readings q(t_k); '
          'task errors are x_d(t_k) − FK(q(t_k)). Layout of Zhou et al. (2024), Tables 1–3 and Figures 5–7.', '',
          f'Baseline for the reduction rows: **{rs[base].label}**.', '', tables, '## Runs', '',
          '| Run | Law | Bag | Ticks | Ts [s] | Duration [s] | Truncated |', '|---|---|---|---:|---:|---:|---|']
    for r in rs:
        s = r.summary
        md.append(f"| {r.label} | {r.law} | {s.get('path') or '—'} | {s.get('ticks')} | {s.get('servo_period'):g} | "
                  f"{s.get('duration'):g} | {'yes' if s.get('truncated') else 'no'} |")
    md += cabinet_markdown(rs)
    warns = [(r.label, w) for r in rs for w in r.summary.get('warnings', [])]
    if warns:
        md += ['', '## Warnings', ''] + [f'- {lab}: {w}' for lab, w in warns]
    if figs:
        md += ['', '## Figures', '']
        for g in GROUPS:
            if out / FIGURES[g][0] in figs:
                md += [f'![{FIGURES[g][1]}]({FIGURES[g][0]})', '']
    (out / 'report.md').write_text('\n'.join(md) + '\n', encoding='utf-8')

    summary = {'baseline': rs[base].label, 'runs': [_json_run(r) for r in rs], 'reductions_percent': reds,
               'display_units': {'tracking': 'µm', 'synchronization': 'µm', 'task': 'µm, µm, µrad'},
               'notes': 'metrics_si in m (task B in rad); metrics_display in µm (B in µrad); STD with ddof = 1',
               'figures': [p.name for p in figs]}
    (out / 'summary.json').write_text(json.dumps(_nan_to_none(summary), indent=2, ensure_ascii=False) + '\n',
                                      encoding='utf-8')
    with open(out / 'summary.csv', 'w', newline='', encoding='utf-8') as fh:
        csv.writer(fh).writerows(_csv_rows(rs, reds, rs[base]))
    return {'report': out / 'report.md', 'json': out / 'summary.json', 'csv': out / 'summary.csv',
            'figures': figs, 'markdown_tables': tables, 'baseline': rs[base].label}
