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

"""The comparison report of several runs, laid out like 000 Tables 1–3 and Figures 5–7 (its experiment's: Tables 4–6
and Figures 10–12).

``write_report(runs, out_dir)`` (called by ``parasync_record.report.write_report`` for this platform's runs)
writes

report.md       Table 1 (tracking error STD/MAE per motor, µm), Table 2 (synchronization error, µm), Table 3
                (task-axis error X, Z in µm and B in µrad), one row per run plus "Reduction (%)" rows, the
                runs' provenance and warnings, and the figures
summary.json    every statistic (STD, MAE, RMSE) in SI units and display units, reductions, provenance
summary.csv     the same, one value per row (long format)
fig5_tracking_error.png, fig6_synchronization_error.png, fig7_task_error.png   (runs analysed with series)

Basis: 000's Tables 1–3 and Figures 5–7 are its simulation's (Section 5, no grating named), so they are computed
from the true state (q_d − q_true, x_d − x_true) when every run has it (in-process runs; bags with
/parasync/truth); the same tables from the encoder readings follow ("as the rig sees it": what Tables 4–6, the
experiment's, are made of). Runs without the true state get the encoder tables only, and the report says so.

Experiment runs: when every run's reference is the one of 000 Section 6.2 (:func:`.paper.is_experiment` of the
reference in its run_info), the tables are Tables 4–6 and the figures Figures 10–12 instead, computed from the
encoder readings (what the experiment measured with), each cell "printed / **ParaSync**" with the printed
values of :mod:`.paper` (one source, also the targets of ``parasync-calibrate``); the same tables from the true
state follow where every run has it.

Baseline: the first run whose law is ``apd_dc`` if some other run is ``sc_dc`` (the paper's comparison),
otherwise the first run. Every other run gets a row "Reduction (%) (<run> vs <baseline>)" =
``metrics.reduction_percent(baseline, run)`` of each STD/MAE column.

Only the layout is here (numbers, titles, the baseline rule, the paper's wording); the machinery is
:mod:`parasync_core.reporting`.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Iterable

from ... import reporting
from ...reporting import Run
from . import paper
from .paper import PUBLISHED  # noqa: F401 - the table sets a targets file may name (parasync-calibrate)

BASELINE_LAW, PROPOSED_LAW = 'apd_dc', 'sc_dc'
#: 000 names its own law "Proposed" (Tables 1–6); every other row label is the law registry's
WORDING = {PROPOSED_LAW: 'Proposed (SC–DC)'}
GROUPS = ('tracking', 'synchronization', 'task')
STATS = ('std', 'mae')  # the paper's columns; RMSE is in summary.json / summary.csv
TITLES = {'tracking': 'Table 1. Tracking error of each motor',
          'synchronization': 'Table 2. Synchronization error of each motor',
          'task': 'Table 3. Tracking error of each drive axis'}
FIGURES = {'tracking': ('fig5_tracking_error.png', 'Figure 5. Tracking error of each motor'),
           'synchronization': ('fig6_synchronization_error.png', 'Figure 6. Synchronization error of each motor'),
           'task': ('fig7_task_error.png', 'Figure 7. Tracking error of each drive axis')}
#: an experiment run's (000 Section 6): Tables 4–6 and Figures 10–12, from the encoders
EXPERIMENT_TITLES = {'tracking': 'Table 4. Experimental comparison of the tracking error for each motor',
                     'synchronization': 'Table 5. Experimental comparison of the synchronization error for each motor',
                     'task': 'Table 6. Experimental comparison of the tracking error for each axis'}
EXPERIMENT_FIGURES = {
    'tracking': ('fig10_tracking_error.png', 'Figure 10. Experimental tracking error of each motor'),
    'synchronization': ('fig11_synchronization_error.png',
                        'Figure 11. Experimental synchronization error of each motor'),
    'task': ('fig12_task_error.png', 'Figure 12. Experimental tracking error of each drive axis')}
PANELS = {'tracking': 'motor', 'synchronization': 'motor', 'task': 'axis'}
NOTES = ('metrics_si in m (task B in rad), from the encoder readings; metrics_true_si from the true state; '
         'metrics_display / metrics_true_display in µm (B in µrad); STD with ddof = 1')
#: 000 Tables 1–3 come from its simulation (Section 5): the model's state, not a grating's readings
BASIS = 'true'
ENCODERS = ' (encoder readings)'
TRUE = ' (true state)'


def make_runs(runs: Iterable[Any]) -> list[Run]:
    """Runs with this paper's row labels (unique: law, then bag name if needed)."""
    return reporting.make_runs(runs, WORDING)


def baseline_index(runs: list[Run]) -> int:
    """The paper's baseline (APD–DC) when the proposed law is also present, else the first run."""
    laws = [r.law for r in runs]
    if BASELINE_LAW in laws and PROPOSED_LAW in laws:
        return laws.index(BASELINE_LAW)
    return 0


def is_experiment(runs: list[Run]) -> bool:
    """Whether every run is 000's experiment: its reference (run_info's rig) is Section 6.2's."""
    return bool(runs) and all(paper.is_experiment((r.summary.get('rig') or {}).get('reference')) for r in runs)


def printed_beside(runs: list[Run], group: str) -> reporting.Beside:
    """The printed values of Tables 4–6 beside a row: a run's by its law, a reduction's if it is the paper's
    (the proposed law compared with APD–DC)."""
    law = {r.label: r.law for r in runs}

    def beside(row: Run | dict, stat: str) -> list[float] | None:
        if isinstance(row, Run):
            return paper.printed(row.law, group, stat)
        paired = (law.get(row['label']), law.get(row['vs'])) == (PROPOSED_LAW, BASELINE_LAW)
        return paper.REDUCTIONS_4_6[group][stat] if paired else None
    return beside


def table_markdown(runs: list[Run], group: str, base: int | None = None, suffix: str = '',
                   experiment: bool = False, printed: bool | None = None) -> str:
    """One of Tables 1–3 (``experiment``: of Tables 4–6, each cell 'printed / **ParaSync**' unless ``printed`` is
    False) as a Markdown table (display units; ``suffix`` appended to its title), '' if no run has that group."""
    base = baseline_index(runs) if base is None else base
    title = (EXPERIMENT_TITLES if experiment else TITLES)[group] + suffix
    return reporting.stats_table(runs, group, reporting.platform_of(runs), STATS, title,
                                 reds=reporting.reductions(runs, base, GROUPS),
                                 beside=printed_beside(runs, group) if experiment and printed is not False else None)


def tables_markdown(runs: list[Run], base: int | None = None, suffix: str = '', experiment: bool = False,
                    printed: bool | None = None) -> str:
    """Tables 1–3 (or 4–6, ``experiment``; those with data), separated by blank lines."""
    return '\n'.join(t for t in (table_markdown(runs, g, base, suffix, experiment, printed) for g in GROUPS) if t)


def basis_of(runs: list[Run], experiment: bool = False) -> str:
    """The paper's basis (:data:`BASIS`; the encoders for its experiment) if every run has it, else the encoders."""
    return BASIS if reporting.has_truth(runs) and not experiment else 'encoders'


def basis_markdown(runs: list[Run], basis: str, base: int, experiment: bool = False) -> list[str]:
    """What the tables are computed from; after them the other basis' tables where every run has it."""
    if experiment:
        if not reporting.has_truth(runs):
            return []
        return ['## The true state', '', f'{reporting.basis_sentence("true")} The experiment\'s rig could not '
                'measure it, so nothing printed is beside these.', '',
                tables_markdown(reporting.on_basis(runs, 'true'), base, TRUE, experiment, printed=False)]
    if basis == 'encoders':
        return [f'{reporting.basis_sentence(basis)} The true state is not known for every run, so the tables '
                'that 000 computed from its simulation\'s state are shown from the encoders here.', '']
    return ['## As the rig sees it: the encoder readings', '',
            f'{reporting.basis_sentence("encoders")} With a grating of resolution LSB the readings carry '
            'quantization of up to LSB / 2 per motor (and the configured encoder noise); 000\'s experiment '
            '(Tables 4–6) measured with its grating.', '', tables_markdown(runs, base, ENCODERS)]


def layout_sentence(experiment: bool) -> str:
    """Which of the paper's tables and figures the report follows."""
    if experiment:
        return ('Layout of Zhou et al. (2024), Tables 4–6 and Figures 10–12 (the experiment of Section 6: every '
                'run follows the reference of Section 6.2), beside the printed values')
    return 'Layout of Zhou et al. (2024), Tables 1–3 and Figures 5–7'


def write_report(runs: Iterable[Any], out_dir: str | Path, figures: bool = True) -> dict[str, Any]:
    """Write report.md, summary.json, summary.csv and (for runs analysed with series) the figures into ``out_dir``.

    ``runs``: analyse() dicts (with 'series' for figures) or :class:`~parasync_core.reporting.Run` objects; an
    optional 'label' key in a dict overrides the row label. Returns {'report', 'json', 'csv', 'figures',
    'markdown_tables', 'baseline'}.
    """
    rs = make_runs(runs)
    if not rs:
        raise ValueError('no runs to report')
    platform = reporting.platform_of(rs)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    base = baseline_index(rs)
    experiment = is_experiment(rs)
    basis = basis_of(rs, experiment)
    shown = reporting.on_basis(rs, basis)
    reds = reporting.reductions(shown, base, GROUPS)
    tables = tables_markdown(shown, base, experiment=experiment)
    names = EXPERIMENT_FIGURES if experiment else FIGURES

    figs: list[Path] = []
    if figures:
        for g in GROUPS:
            p = reporting.error_figure(shown, g, platform, out / names[g][0], names[g][1], PANELS[g])
            if p is not None:
                figs.append(p)

    md = ['# ParaSync run comparison', '',
          f'{reporting.PRIMARY_DATA}. {layout_sentence(experiment)}: {reporting.basis_sentence(basis)}', '',
          f'Baseline for the reduction rows: **{rs[base].label}**.', '', tables,
          *basis_markdown(rs, basis, base, experiment),
          *reporting.runs_markdown([((r.label, r.law), r.summary) for r in rs], ('Run', 'Law'))]
    md += reporting.servo_markdown([((r.label,), r.summary.get('servo')) for r in rs], ('Run',))
    md += reporting.events_markdown([((r.label,), e) for r in rs for e in r.summary.get('cabinet_events') or []],
                                    ('Run',))
    md += reporting.warnings_markdown([((r.label,), w) for r in rs for w in r.summary.get('warnings', [])])
    md += reporting.figures_markdown([names[g][::-1] for g in GROUPS if out / names[g][0] in figs])
    (out / 'report.md').write_text('\n'.join(md) + '\n', encoding='utf-8')

    reporting.write_json(out / 'summary.json', {
        'baseline': rs[base].label, 'basis': basis,
        'paper_tables': 'Tables 4–6' if experiment else 'Tables 1–3',
        'printed': printed_json(rs) if experiment else None,
        'runs': [reporting.json_run(r, platform, groups=GROUPS) for r in rs],
        'reductions_percent': reds, 'display_units': {g: reporting.display_units(platform, g) for g in GROUPS},
        'notes': NOTES, 'figures': [p.name for p in figs]})
    reporting.write_csv(out / 'summary.csv', reporting.csv_rows(rs, reds, rs[base], platform, GROUPS))
    return reporting.result(out, tables, figs, rs[base].label)


def printed_json(runs: list[Run]) -> dict:
    """The printed values of Tables 4–6 for the laws of the runs (display units) and the printed reductions."""
    laws = {r.law for r in runs}
    return {'source': paper.TABLES_4_6['source'],
            'values': {g: {law: v for law, v in ls.items() if law in laws}
                       for (g, _, _), ls in paper.PRINTED_4_6.items()},
            'reductions_percent': paper.REDUCTIONS_4_6}
