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

"""What every report of runs is made of, whatever the robot: written once, used by each platform's layout.

A platform's report layout (``Platform.report``: a module or object with ``write_report(runs, out_dir, figures)``)
decides the numbers, titles, paper values, figures and grouping of its paper; everything else is here:

* :class:`Run` (one analysed run as a report sees it) and :func:`make_runs` (row labels from the law registry,
  :data:`parasync_core.control.laws.LAWS`, with the layout's own wording where it has one; made unique);
* :func:`axes`: the columns of an error group in the platform's SI and display units (``Platform.units``);
* Markdown: :func:`md_table`, :func:`stats_table` (statistics × axes, display units, reduction rows),
  :func:`reductions`, and the sections every report has — the runs' provenance (:func:`runs_markdown`),
  health (:func:`health_markdown`), the servo loop of real-time runs (:func:`servo_markdown`), the cabinet's
  events (:func:`events_markdown`), warnings (:func:`warnings_markdown`) and the figures;
* figures: :func:`plot_panels` (one subplot per joint/axis, long series drawn as a min/max :func:`envelope`) and
  :func:`error_figure`; matplotlib is imported only when a figure is drawn;
* files: :func:`write_json` (NaN and ±inf → null), :func:`write_csv`, :func:`json_run` and :func:`csv_rows`
  (every statistic in SI and display units, long format).

:func:`write_report` is the generic layout, what a platform without one (``report=None``) gets: tracking,
synchronization and — where the platform reports them — task-space statistics (``Platform.stats``) in its display
units, reductions against the first run, health, provenance, figures; report.md, summary.json, summary.csv.

Layouts receive analyse() dicts (see :mod:`parasync_record.analysis`; with 'series' and 'timeseries' for the
figures) or :class:`Run` objects, all of one platform.
"""
from __future__ import annotations

import csv
import json
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from . import metrics, platforms
from . import topics as tp
from .control.laws import LAWS
from .platforms import Platform

#: the error groups of an analysis, in report order ('task' only where the platform reports task errors)
GROUPS = metrics.GROUPS
#: every statistic the analysis computes (metrics.summary)
ALL_STATS = tuple(metrics.STATISTICS)
#: Plot at most this many points per curve (min/max envelope per bin beyond it).
MAX_PLOT_POINTS = 20000
#: the provenance of a run in summary.json
RUN_KEYS = ('law', 'path', 'ticks', 'duration', 'servo_period', 'truncated', 'warnings', 'alignment', 'mode',
            'servo', 'cabinet_events', 'command_unit')


# ------------------------------------------------------------------------------------------------------ runs

@dataclass
class Run:
    """One analysed run as a report sees it."""

    label: str
    law: str
    summary: dict           # the analyse() dict (SI)
    series: Any = field(default=None, repr=False)  # metrics.ErrorSeries or None

    def values(self, group: str, stat: str) -> np.ndarray | None:
        g = self.summary.get(group)
        return None if g is None else np.asarray(g[stat], dtype=float)

    @property
    def platform(self) -> str:
        return platform_name(self.summary)


def platform_name(summary: Mapping) -> str:
    """The platform of an analysed run (runs that do not name one are the default platform's)."""
    return summary.get('platform') or platforms.DEFAULT


def platform_of(runs: Sequence[Run | Mapping]) -> Platform:
    """The one registered platform of ``runs``; ValueError for runs of several platforms or an unknown one."""
    names = {r.platform if isinstance(r, Run) else platform_name(r) for r in runs}
    if len(names) > 1:
        raise ValueError(f'runs of several platforms {sorted(names)}: write one report per platform')
    if not names:
        raise ValueError('no runs to report')
    try:
        return platforms.get(names.pop())
    except KeyError as exc:
        raise ValueError(str(exc.args[0])) from None


def label(law: str, wording: Mapping[str, str] | None = None) -> str:
    """A law's row label: the layout's own ``wording`` of it if any, else the registry's label, else its name."""
    if wording and law in wording:
        return wording[law]
    return LAWS[law].label if law in LAWS else str(law)


def make_runs(runs: Iterable[Run | Mapping], wording: Mapping[str, str] | None = None,
              qualify: Callable[[Mapping], str] | None = None) -> list[Run]:
    """:class:`Run` objects of analyse() dicts, each with a unique label: the dict's 'label' if it has one, else
    the law's (:func:`label`) followed by ``qualify(summary)`` if given, then the bag's name (or the run's number)
    where two would be the same. Run objects are kept as they are."""
    runs = list(runs)
    summaries = [r.summary if isinstance(r, Run) else r for r in runs]
    labels = [r.label if isinstance(r, Run) else s.get('label') or label(str(s.get('law', 'unknown')), wording)
              + (qualify(s) if qualify else '') for r, s in zip(runs, summaries)]
    out = []
    for i, (r, s, lab) in enumerate(zip(runs, summaries, labels)):
        if isinstance(r, Run):
            out.append(r)
            continue
        if labels.count(lab) > 1 and not s.get('label'):
            lab = f"{lab} [{Path(s['path']).stem if s.get('path') else i + 1}]"
        out.append(Run(lab, str(s.get('law', 'unknown')), s, s.get('series')))
    return out


def reductions(runs: Sequence[Run], base: int, groups: Sequence[str] = GROUPS) -> list[dict]:
    """[{label, vs, <group>: {std: [...], mae: [...], rmse: [...]}}] for every run but the baseline:
    ``metrics.reduction_percent(baseline, run)`` [%]."""
    out = []
    b = runs[base]
    for i, r in enumerate(runs):
        if i == base:
            continue
        row: dict = {'label': r.label, 'vs': b.label}
        for g in groups:
            if b.summary.get(g) is None or r.summary.get(g) is None:
                continue
            with np.errstate(divide='ignore', invalid='ignore'):
                row[g] = {s: metrics.reduction_percent(b.values(g, s), r.values(g, s)).tolist() for s in ALL_STATS}
        out.append(row)
    return out


# ---------------------------------------------------------------------------------------------------- bases

#: where an error table's numbers come from: what a rig can know, or what only a simulation knows
BASES = {'encoders': 'the encoder readings (q_d − q, task x_d − FK(q)): the rig\'s view',
         'true': 'the true state (q_d − q_true, task x_d − x_true): only a simulation has it'}


def has_truth(runs: Sequence[Run]) -> bool:
    """Whether every run carries its true-state statistics (analyse()'s 'true')."""
    return bool(runs) and all(r.summary.get('true') for r in runs)


def on_basis(runs: Sequence[Run], basis: str) -> list[Run]:
    """The runs with their error groups taken from ``basis`` (:data:`BASES`): 'encoders' as analysed, 'true' from
    each run's true-state statistics and series (every run must have them: :func:`has_truth`)."""
    if basis not in BASES:
        raise ValueError(f'basis must be one of {sorted(BASES)}, got {basis!r}')
    if basis == 'encoders':
        return list(runs)
    if not has_truth(runs):
        raise ValueError('the true state is not known for every run')
    out = []
    for r in runs:
        true = r.summary['true']
        summary = {k: v for k, v in r.summary.items() if k not in GROUPS} | {g: true[g] for g in GROUPS if g in true}
        out.append(Run(r.label, r.law, summary, r.summary.get('true_series')))
    return out


def basis_sentence(basis: str) -> str:
    """'Errors from <what>.' for a report's text."""
    return f'Errors from {BASES[basis]}.'


# ----------------------------------------------------------------------------------------------------- units

class Axis(NamedTuple):
    """One column of an error group: its name, SI unit, display unit and the factor from SI to display."""

    name: str
    si: str
    display: str
    factor: float


def axes(platform: Platform, group: str, n: int | None = None) -> list[Axis]:
    """The columns of ``group`` (the joints q1 … qn, or the task axes) in the platform's units."""
    u = platform.units
    if group == 'task':
        shown = u.task_display or tuple((si, 1.0) for si in u.task)
        return [Axis(name, si, d, f) for name, si, (d, f) in zip(platform.task_axes, u.task, shown)][:n]
    return [Axis(name, u.joint, *u.display) for name in tp.joint_names(platform.n_joints if n is None else n)]


def display_units(platform: Platform, group: str) -> str:
    """The display unit of a group ('µm'), or of each of its columns where they differ ('µm, µm, µrad')."""
    shown = [a.display for a in axes(platform, group)]
    return shown[0] if len(set(shown)) == 1 else ', '.join(shown)


def width(runs: Sequence[Run], group: str) -> int:
    """The number of columns of ``group`` (0 if no run has it)."""
    return max((len(r.summary[group]['std']) for r in runs if r.summary.get(group)), default=0)


# -------------------------------------------------------------------------------------------------- markdown

def fmt(v: float, spec: str = '.2f') -> str:
    """A table cell: ``v`` formatted by ``spec``, '—' if it is not finite; a value that rounds to zero is '0…', not
    '-0…' (a reduction of −0.001 % is no reduction either way)."""
    if not math.isfinite(v):
        return '—'
    text = format(v, spec)
    return text[1:] if text.startswith('-') and float(text) == 0.0 else text


def md_table(head: Sequence[str], rows: Iterable[Sequence[Any]], align: str | None = None) -> list[str]:
    """A Markdown table's lines; ``align``: one 'l' or 'r' per column (default: the first left, the rest right)."""
    align = align or 'l' + 'r' * (len(head) - 1)
    return (['| ' + ' | '.join(head) + ' |', '|' + ''.join('---:|' if a == 'r' else '---|' for a in align)]
            + ['| ' + ' | '.join(str(c) for c in row) + ' |' for row in rows])


#: a table's printed values beside a row's: (the row — a Run, or a reduction of :func:`reductions` —, the statistic)
#: → the published values in display units (or %), None where the paper has none
Beside = Callable[[Any, str], 'Sequence[float] | None']


def cells(values: Sequence[float] | None, n: int, factors: Sequence[float], spec: str,
          printed: Sequence[float] | None = None, beside: bool = False) -> list[str]:
    """A row's cells of one statistic: ``values`` × ``factors`` formatted ('—' if None); with ``beside``,
    'printed / **ours**' ('—' where nothing is printed)."""
    ours = ['—'] * n if values is None else [fmt(x * f, spec) for x, f in zip(values, factors)]
    if not beside:
        return ours
    theirs = ['—'] * n if printed is None else [fmt(float(p), spec) for p in printed]
    return [f'{p} / **{o}**' for p, o in zip(theirs, ours)]


def stats_table(runs: Sequence[Run], group: str, platform: Platform, stats: Sequence[str], title: str,
                first: str = 'Control strategy', reds: Sequence[dict] = (), spec: str = '.2f',
                beside: Beside | None = None) -> str:
    """One error group as a Markdown table: a row per run and per reduction, a column per statistic and axis, in
    display units (the unit in the title when the columns share it, else in each column); with ``beside`` each
    cell is 'printed / **ours**'; '' if no run has the group."""
    n = width(runs, group)
    if n == 0:
        return ''
    ax = axes(platform, group, n)
    unit = ax[0].display if len({a.display for a in ax}) == 1 else None
    head = [first] + [f'{s.upper()} {a.name}' + ('' if unit else f' ({a.display})') for s in stats for a in ax]
    factors, ones = [a.factor for a in ax], [1.0] * n
    shown = beside is not None
    rows = [[r.label] + [c for s in stats
                         for c in cells(r.values(group, s), n, factors, spec, beside(r, s) if shown else None, shown)]
            for r in runs]
    rows += [[f"Reduction (%) ({red['label']} compared with {red['vs']})"]
             + [c for s in stats for c in cells(red.get(group, {}).get(s), n, ones, spec,
                                                beside(red, s) if shown else None, shown)] for red in reds]
    note = (' STD with N − 1.' if 'std' in stats else '') + (' Printed / **ParaSync**.' if shown else '')
    lines = [f'**{title}**' + (f' ({unit})' if unit else '') + '.' + note, '', *md_table(head, rows)]
    return '\n'.join(lines) + '\n'


Item = tuple[Sequence[str], Any]   # (the row's key cells, e.g. (label,) or (case, controller); its payload)


def runs_markdown(items: Sequence[Item], keys: Sequence[str]) -> list[str]:
    """'## Runs': per run (payload: its analyse() dict) the bag, ticks, servo period, duration, what one command
    is (its unit: the plant's configuration's) and how it ended (complete, stopped and why, truncated at a tick)."""
    head = [*keys, 'Bag', 'Ticks', 'Ts [s]', 'Duration [s]', 'Command unit', 'Ended']
    rows = [[*k, s.get('path') or '—', s.get('ticks'), f"{s.get('servo_period'):g}", f"{s.get('duration'):g}",
             s.get('command_unit') or '—', s.get('ended') or ('truncated' if s.get('truncated') else 'complete')]
            for k, s in items]
    return ['## Runs', '', *md_table(head, rows, 'l' * len(keys) + 'lrrrll')]


def health_markdown(items: Sequence[Item], keys: Sequence[str], platform: Platform) -> str:
    """Per run (payload: its analyse() dict): divergence, largest |e| (display unit), saturated commands, trips."""
    unit, f = platform.units.display
    rows = []
    for k, s in items:
        h = s.get('health')
        if not h:
            continue
        rows.append([*k, '**YES**' if h['diverged'] else 'no', f"{max(h['max_abs_error']) * f:.4f}",
                     f"{100.0 * h['saturation_total']:.2f}", ', '.join(h['trips']) or '—'])
    head = [*keys, 'Diverged', f'max abs(e) [{unit}]', 'Saturated commands [%]', 'Cabinet trips']
    return '\n'.join(md_table(head, rows, 'l' * len(keys) + 'lrrl')) + '\n'


def health_note(platform: Platform, unit_text: str | None = None) -> str:
    """What the health table's columns mean (``unit_text``: how the divergence level's unit is written)."""
    unit, f = platform.units.display
    return (f'Diverged: a non-finite error or |e| > {platform.divergence * f:.0f}{unit_text or " " + unit} at some '
            'tick. Saturated: share of commands at the controller\'s limit (the amplifier input range). Trips: the '
            'cabinet disabled the amplifiers.')


SERVO_COLUMNS = (('Ticks', 'ticks', '{}'), ('Overruns', 'overruns', '{}'), ('Late commands', 'late_commands', '{}'),
                 ('Missed commands', 'missed_commands', '{}'), ('Jitter mean [µs]', 'jitter_mean_us', '{:.1f}'),
                 ('Jitter max [µs]', 'jitter_max_us', '{:.1f}'), ('Longest tick [µs]', 'busy_max_us', '{:.1f}'))


def servo_markdown(items: Sequence[Item], keys: Sequence[str], columns=SERVO_COLUMNS) -> list[str]:
    """'## Servo loop (real-time runs)' (payload: the run's servo statistics); [] if no run has them."""
    items = [(k, v) for k, v in items if v]
    if not items:
        return []
    rows = [[*k, *(form.format(v[key]) for _, key, form in columns)] for k, v in items]
    return ['', '## Servo loop (real-time runs)', '',
            *md_table([*keys, *(name for name, _, _ in columns)], rows, 'l' * len(keys) + 'r' * len(columns))]


def events_markdown(items: Sequence[Item], keys: Sequence[str], style: str = 'table') -> list[str]:
    """'## Cabinet events' (payload: one event dict): a table with every detail, or (``style='list'``) one line
    per event; [] if there are none."""
    if not items:
        return []
    md = ['', '## Cabinet events', '']
    if style == 'list':
        return md + [f"- {' '.join(k)}: t = {e.get('t', float('nan')):.3f} s {e.get('event')} "
                     f"{e.get('fault', '') or e.get('reason', '')}" for k, e in items]
    rows = [[*k, e.get('tick', ''), f"{e.get('t', float('nan')):.4f}", e.get('event'),
             ', '.join(f'{n}={v}' for n, v in e.items() if n not in ('tick', 't', 'event', 'node'))]
            for k, e in items]
    return md + md_table([*keys, 'Tick', 't [s]', 'Event', 'Details'], rows, 'l' * len(keys) + 'rrll')


def warnings_markdown(items: Sequence[Item]) -> list[str]:
    """'## Warnings' (payload: one warning), one line each; [] if there are none."""
    return ['', '## Warnings', ''] + [f"- {' '.join(k)}: {w}" for k, w in items] if items else []


def figures_markdown(entries: Sequence[tuple[str, str]]) -> list[str]:
    """'## Figures' of (caption, file name) pairs; [] if there are none."""
    if not entries:
        return []
    md = ['', '## Figures', '']
    for caption, name in entries:
        md += [f'![{caption}]({name})', '']
    return md


# --------------------------------------------------------------------------------------------------- figures

def envelope(t: np.ndarray, y: np.ndarray, max_points: int = MAX_PLOT_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """At most ~``max_points`` points: per bin, the min and the max (keeps peaks visible)."""
    N = len(t)
    if N <= max_points:
        return t, y
    size = -(-N // (max_points // 2))          # ceil: every sample lands in a bin, none is dropped
    bins = -(-N // size)
    yb = np.pad(y, (0, bins * size - N), mode='edge').reshape(bins, size)
    tb = t[::size]
    return np.repeat(tb, 2), np.stack([yb.min(axis=1), yb.max(axis=1)], axis=1).ravel()


def plot_panels(path: Path, title: str, panels: Sequence[tuple[str, str]],
                curves: Sequence[tuple[str, np.ndarray, np.ndarray]], *, reference=None, height: float = 2.4,
                dpi: int = 120, zero_line: bool = False) -> Path:
    """One subplot per panel ((title, y label)), one curve per (legend label, t, Y (N, panels)) in each;
    ``reference`` = (t, Y) is drawn solid black as 'desired' (the curves then dashed). Writes ``path``."""
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(len(panels), 1, figsize=(8, height * len(panels) + 0.6), sharex=True, squeeze=False)
    for i, (name, ylabel) in enumerate(panels):
        ax = axs[i, 0]
        if reference is not None:
            ax.plot(*envelope(np.asarray(reference[0]), np.asarray(reference[1])[:, i]), 'k-', lw=1.0,
                    label='desired')
        for lab, t, y in curves:
            ax.plot(*envelope(np.asarray(t), np.asarray(y)[:, i]), lw=0.8, ls='--' if reference is not None else '-',
                    label=lab)
        ax.set_title(f'({chr(97 + i)}) {name}', fontsize=10, loc='left')
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        if zero_line:
            ax.axhline(0.0, color='k', lw=0.5)
    axs[-1, 0].set_xlabel('time t [s]')
    axs[0, 0].legend(loc='upper right', fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def error_figure(runs: Sequence[Run], group: str, platform: Platform, path: Path, title: str,
                 panel: str | None = None) -> Path | None:
    """The errors of ``group`` of the runs analysed with series, one subplot per joint/axis (display units), each
    titled '<panel> <axis>'; None if no run has that series."""
    plotted = [r for r in runs if r.series is not None and getattr(r.series, group, None) is not None]
    if not plotted:
        return None
    ax = axes(platform, group, getattr(plotted[0].series, group).shape[1])
    panel = panel or ('axis' if group == 'task' else 'joint')
    symbol = '$e_s$' if group == 'synchronization' else '$e$'          # matplotlib mathtext: a subscript s
    factors = np.array([a.factor for a in ax])
    return plot_panels(path, title, [(f'{panel} {a.name}', f'{symbol} {a.name} [{a.display}]') for a in ax],
                       [(r.label, r.series.t, getattr(r.series, group) * factors) for r in plotted], zero_line=True)


# ----------------------------------------------------------------------------------------- machine-readable

def json_safe(x):
    """``x`` with every non-finite float as None (JSON null), tuples as lists."""
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [json_safe(v) for v in x]
    return x


def write_json(path: Path, obj) -> Path:
    path.write_text(json.dumps(json_safe(obj), indent=2, ensure_ascii=False) + '\n', encoding='utf-8')
    return path


def write_csv(path: Path, rows: Iterable[Sequence]) -> Path:
    with open(path, 'w', newline='', encoding='utf-8') as fh:
        csv.writer(fh).writerows(rows)
    return path


def json_run(r: Run, platform: Platform, keys: Sequence[str] = RUN_KEYS, groups: Sequence[str] = GROUPS) -> dict:
    """A run in summary.json: provenance, label, every statistic in SI and display units, the units."""
    s = r.summary
    d = {k: s.get(k) for k in keys}
    d['label'] = r.label
    present = [g for g in groups if s.get(g)]
    d['metrics_si'] = {g: s[g] for g in present}
    d['metrics_display'] = {g: _display(platform, g, s[g]) for g in present}
    d['units'] = {}
    for g in present:
        ax = axes(platform, g, len(s[g]['std']))
        d['units'][g] = {'si': [a.si for a in ax], 'display': [a.display for a in ax], 'axes': [a.name for a in ax]}
    true = s.get('true') or {}
    d['true_ticks'] = true.get('ticks')
    d['metrics_true_si'] = {g: true[g] for g in groups if g in true}
    d['metrics_true_display'] = {g: _display(platform, g, true[g]) for g in groups if g in true}
    return d


def _display(platform: Platform, group: str, stats: Mapping) -> dict:
    """Every statistic of one error group in display units."""
    ax = axes(platform, group, len(stats['std']))
    return {st: [v * a.factor for v, a in zip(stats[st], ax)] for st in ALL_STATS}


def csv_rows(runs: Sequence[Run], reds: Sequence[dict], base: Run, platform: Platform,
             groups: Sequence[str] = GROUPS) -> list[list]:
    """summary.csv, long format: one statistic of one axis per row (metrics, then reductions)."""
    rows = [['kind', 'label', 'law', 'bag', 'baseline', 'group', 'statistic', 'axis', 'value_si', 'si_unit',
             'value_display', 'display_unit']]
    for r in runs:
        for kind, stats in (('metric', r.summary), ('metric_true', r.summary.get('true') or {})):
            for g in groups:
                if not stats.get(g):
                    continue
                ax = axes(platform, g, len(stats[g]['std']))
                for s in ALL_STATS:
                    for v, a in zip(stats[g][s], ax):
                        rows.append([kind, r.label, r.law, r.summary.get('path') or '', '', g, s, a.name, repr(v),
                                     a.si, repr(v * a.factor), a.display])
    for red in reds:
        r = next(x for x in runs if x.label == red['label'])
        for g in groups:
            if g not in red:
                continue
            ax = axes(platform, g, len(red[g]['std']))
            for s in ALL_STATS:
                for v, a in zip(red[g][s], ax):
                    rows.append(['reduction_percent', r.label, r.law, r.summary.get('path') or '', base.label, g, s,
                                 a.name, repr(v), '%', repr(v), '%'])
    return rows


def result(out: Path, tables: str, figures: Sequence[Path], baseline: str | None) -> dict[str, Any]:
    """What ``write_report`` returns."""
    return {'report': out / 'report.md', 'json': out / 'summary.json', 'csv': out / 'summary.csv',
            'figures': list(figures), 'markdown_tables': tables, 'baseline': baseline}


PRIMARY_DATA = ('Errors rebuilt from primary data only: the joint reference q_d(t_k) and the encoder readings q(t_k) '
                '(or, where a simulation recorded it, the true state of /parasync/truth)')


# ------------------------------------------------------------------------------------ the generic layout

TITLES = {'tracking': 'Tracking error of each joint', 'synchronization': 'Synchronization error of each joint',
          'task': 'Tracking error of each task axis'}
FIGURES = {'tracking': 'tracking_error.png', 'synchronization': 'synchronization_error.png',
           'task': 'task_error.png'}


def write_report(runs: Iterable[Run | Mapping], out_dir: str | Path, figures: bool = True) -> dict[str, Any]:
    """The generic layout: report.md, summary.json, summary.csv and (runs with series) tracking_error.png,
    synchronization_error.png, task_error.png in ``out_dir``. The first run is the baseline of the reduction rows;
    runs of several scenarios have theirs in their labels. Returns {'report', 'json', 'csv', 'figures',
    'markdown_tables', 'baseline'}."""
    runs = list(runs)
    scenarios = {(r.summary if isinstance(r, Run) else r).get('scenario') or '' for r in runs}
    rs = make_runs(runs, qualify=(lambda s: f" ({s.get('scenario') or '—'})") if len(scenarios) > 1 else None)
    if not rs:
        raise ValueError('no runs to report')
    platform = platform_of(rs)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    reds = reductions(rs, 0)
    tables = '\n'.join(t for t in (stats_table(rs, g, platform, platform.stats, TITLES[g], 'Run', reds, '.4g')
                                   for g in GROUPS) if t)
    if has_truth(rs):
        true = on_basis(rs, 'true')
        tables += '\n## The true state (simulation only)\n\n' + basis_sentence('true') + '\n\n' + '\n'.join(
            t for t in (stats_table(true, g, platform, platform.stats, TITLES[g] + ' (true state)', 'Run',
                                    reductions(true, 0), '.4g') for g in GROUPS) if t)
    figs = [p for p in (error_figure(rs, g, platform, out / FIGURES[g], TITLES[g]) for g in GROUPS)
            if p is not None] if figures else []
    keyed = [((r.label,), r.summary) for r in rs]
    md = [f'# ParaSync run comparison: {platform.title}', '',
          f'{PRIMARY_DATA}. ' + basis_sentence('encoders') + ' STD, MAE and RMSE over the whole run; '
          'synchronization errors e_i − e_(i+1) in the ring of the joints.', '',
          f'Baseline for the reduction rows: **{rs[0].label}**.', '', tables,
          '## Health of the runs', '', health_note(platform), '', health_markdown(keyed, ('Run',), platform),
          *runs_markdown([((r.label, r.law, r.summary.get('scenario') or '—'), r.summary) for r in rs],
                         ('Run', 'Law', 'Scenario'))]
    md += servo_markdown([((r.label,), r.summary.get('servo')) for r in rs], ('Run',))
    md += events_markdown([((r.label,), e) for r in rs for e in r.summary.get('cabinet_events') or []], ('Run',))
    md += warnings_markdown([((r.label,), w) for r in rs for w in r.summary.get('warnings', [])])
    md += figures_markdown([(TITLES[g], FIGURES[g]) for g in GROUPS if out / FIGURES[g] in figs])
    (out / 'report.md').write_text('\n'.join(md) + '\n', encoding='utf-8')
    present = [g for g in GROUPS if any(r.summary.get(g) for r in rs)]
    write_json(out / 'summary.json', {
        'platform': platform.name, 'baseline': rs[0].label,
        'runs': [dict(json_run(r, platform), scenario=r.summary.get('scenario'), health=r.summary.get('health'))
                 for r in rs],
        'reductions_percent': reds, 'display_units': {g: display_units(platform, g) for g in present},
        'notes': 'metrics_si in SI units; metrics_display in the platform\'s display units; STD with ddof = 1',
        'figures': [p.name for p in figs]})
    write_csv(out / 'summary.csv', csv_rows(rs, reds, rs[0], platform))
    return result(out, tables, figs, rs[0].label)
