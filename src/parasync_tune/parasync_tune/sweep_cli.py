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

"""``parasync-sweep``: run a sweep described in YAML on Dask distributed and keep one row per run.

    parasync-sweep SWEEP.yaml -o OUT [--workers N | --scheduler tcp://host:8786 | --serial]
    parasync-sweep SWEEP.yaml --check          validate the description and every run's configuration

OUT gets ``sweep.yaml`` (the record), ``rows/part-*.parquet`` (rows as batches finish; read the whole table with
``pyarrow.parquet.read_table('OUT/rows')``) and ``plots/*.png``. Running again on the same OUT resumes: only the
runs not yet in the table are computed. Exit status: 0 every run computed (runs whose cabinet stopped are rows
too: see the ``stopped`` column), 2 refused before any run (the message names the file and key, or the path).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from parasync_core.params.reader import ConfigError

from . import cluster, plots, spec, sweep
from .table import ResultDir, TableError


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='parasync-sweep', description=__doc__.split('\n')[0])
    ap.add_argument('sweep', help='the sweep description (YAML)')
    ap.add_argument('-o', '--out', help='output directory (new, empty, or this sweep\'s to resume)')
    a = cluster.parse(ap, argv)
    try:
        sw = spec.load(a.sweep)
        points = sweep.check(sw)
        if a.check:
            print(f'parasync-sweep: {a.sweep} OK: {len(points)} runs, digest {sw.digest}')
            return 0
        out = ResultDir(a.out, spec.dump(sw), sw.digest)
    except (ConfigError, TableError, OSError) as exc:
        print(f'parasync-sweep: {exc}', file=sys.stderr)
        return 2
    with cluster.chosen(a) as c:
        outcome = sweep.run(sw, out, c)
    table = out.table()
    figures = Path(a.out) / 'plots'
    for p in sw.plots:
        figures.mkdir(exist_ok=True)
        plots.figure(table, p, figures / plots.file_name(p))
    print(f'parasync-sweep: {table.num_rows} rows in {out.rows} ({outcome.computed} computed, {outcome.skipped} '
          f'resumed); {len(sw.plots)} plot(s) in {figures}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
