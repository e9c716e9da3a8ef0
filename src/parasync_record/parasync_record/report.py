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

"""The comparison report of several runs of one platform, in that platform's layout.

``write_report(runs, out_dir)`` analyses the runs (bag paths, loaded TimeSeries, or analyse() dicts), finds
their platform in the registry (:func:`parasync_core.platforms.get`, through
:func:`parasync_core.reporting.platform_of`) and hands them to its layout,
``Platform.report`` (a module or object with ``write_report(runs, out_dir, figures)``: its paper's tables,
figures and grouping). A platform without one gets the generic layout of :mod:`parasync_core.reporting`
(tracking, synchronization and task-space statistics in the platform's display units). One report covers one
platform: runs of several are refused.

Every layout writes report.md, summary.json and summary.csv (and, for runs analysed with series, its figures) into
``out_dir`` and returns {'report', 'json', 'csv', 'figures', 'markdown_tables', 'baseline'}.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Iterable

from parasync_core import reporting
from parasync_core.platforms import Platform
from parasync_core.reporting import MAX_PLOT_POINTS, Run  # noqa: F401 - re-exported
from parasync_core.reporting import envelope as _envelope  # noqa: F401 - re-exported
from parasync_core.timeseries import TimeSeries


def _as_summary(run: Any) -> dict | Run:
    from .analysis import analyse, analyse_timeseries

    if isinstance(run, TimeSeries):
        return analyse_timeseries(run, series=True)
    if isinstance(run, (str, Path)):
        return analyse(run, series=True)
    if isinstance(run, (dict, Run)):
        return run
    raise TypeError(f'a run must be an analyse() dict, a TimeSeries or a bag path, got {type(run).__name__}')


def layout(platform: Platform) -> Any:
    """The platform's report layout, or the generic one."""
    return reporting if platform.report is None else platform.report


def write_report(runs: Iterable[Any], out_dir: str | Path, figures: bool = True) -> dict[str, Any]:
    """Write the report of ``runs`` (one platform's) into ``out_dir`` in that platform's layout (module doc).

    ``runs``: analyse() dicts (``analyse(path, series=True)`` for figures), bag paths, or loaded TimeSeries; an
    optional 'label' key in a dict overrides the row label where the layout labels runs individually.
    """
    summaries = [_as_summary(r) for r in runs]
    if not summaries:
        raise ValueError('no runs to report')
    return layout(reporting.platform_of(summaries)).write_report(summaries, out_dir, figures)
