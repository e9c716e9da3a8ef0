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

"""Figures of a sweep: a metric against one varied parameter (points, and the mean per value where values
repeat), or against two (points coloured by the metric). PNG, SI units as in the table."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow as pa

from .spec import Plot


def figure(table: pa.Table, plot: Plot, path: Path) -> Path:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    for name in (plot.metric, plot.x, plot.y):
        if name and name not in table.column_names:
            raise KeyError(f'{name!r} is not a column of the sweep table')
    m = np.asarray(table.column(plot.metric).to_pylist(), dtype=float)
    x = np.asarray(table.column(plot.x).to_pylist(), dtype=float)
    fig, ax = plt.subplots(figsize=(6.4, 4.4), layout='constrained')
    if plot.y is None:
        ax.plot(x, m, '.', alpha=0.6, label='runs')
        xs = np.unique(x)
        if len(xs) < len(x):
            ax.plot(xs, [m[x == v].mean() for v in xs], '-', label='mean per value')
        ax.set_ylabel(plot.metric)
        ax.legend(loc='best')
    else:
        y = np.asarray(table.column(plot.y).to_pylist(), dtype=float)
        sc = ax.scatter(x, y, c=m, cmap='viridis')
        fig.colorbar(sc, ax=ax, label=plot.metric)
        ax.set_ylabel(plot.y)
    ax.set_xlabel(plot.x)
    ax.set_title(f'{plot.metric} over {len(m)} runs')
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def file_name(plot: Plot) -> str:
    return '__'.join(p for p in (plot.metric, plot.x, plot.y) if p).replace('/', '_') + '.png'
