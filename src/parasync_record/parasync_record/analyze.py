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

"""``parasync-analyze BAG [BAG ...] [-o OUT_DIR]``: Tables 1–3 of several bags on stdout, plus a report directory.

Exit status: 0 on success; 2 (:data:`EXIT_REFUSED`, bad input, one line) for a bag that cannot be read or analysed
(the message names the file), for usage errors (argparse), for runs that cannot be compared (different platforms,
servo periods or lengths, e.g. a killed run beside a complete one) unless ``--unequal`` is given, and for an ``-o``
that cannot be a writable directory (checked before any bag is read). Nothing is written when it refuses.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from parasync_core import bagpaths

from . import analysis, bag_reader, outputs, report

EXIT_REFUSED = 2


def _reader_errors() -> tuple[type[BaseException], ...]:
    errs: list[type[BaseException]] = [analysis.AnalysisError, OSError, ValueError, EOFError]
    if hasattr(bag_reader, 'BagError'):
        errs.insert(0, bag_reader.BagError)
    try:
        from mcap.exceptions import McapError
        errs.append(McapError)
    except ImportError:  # pragma: no cover
        pass
    return tuple(errs)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog='parasync-analyze',
        description='Tracking, synchronization and task-space error statistics (000 Tables 1–3) of ParaSync '
                    'bags, from encoder readings and references only. The first bag is the baseline of the '
                    '"Reduction (%)" rows, unless an apd_dc bag is compared with an sc_dc bag.')
    p.add_argument('bags', nargs='+', metavar='BAG', help='MCAP bag file(s) (graph-recorded or exported)')
    p.add_argument('-o', '--out-dir', default='parasync_report', metavar='OUT_DIR',
                   help='where report.md, summary.json, summary.csv and the figures go (default: %(default)s)')
    p.add_argument('--no-figures', action='store_true', help='skip the PNG figures')
    p.add_argument('--unequal', action='store_true',
                   help='compare runs of different platforms, servo periods or durations (refused otherwise)')
    return p


def unequal_runs(runs: list[dict]) -> str:
    """'' if the runs can be compared (one platform, one servo period, one duration), else what differs."""
    kinds = {(r['platform'], r['servo_period'], r['ticks']) for r in runs}
    if len(kinds) <= 1:
        return ''
    return '; '.join(f"{r.get('path')}: {r['platform']}, {r['ticks']} ticks of {r['servo_period']:g} s "
                     f"({r.get('ended', 'complete')})" for r in runs)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        outputs.report_dir(args.out_dir, '-o')
    except outputs.OutputError as exc:
        print(f'parasync-analyze: error: {exc}', file=sys.stderr)
        return EXIT_REFUSED
    errors = _reader_errors()
    runs = []
    for bag in args.bags:
        path = Path(bag)
        t0 = time.perf_counter()
        try:
            file = bagpaths.storage(path)
            if not file.exists():
                raise FileNotFoundError('no such bag' if path.is_dir() or file != path else 'no such file')
            if file.stat().st_size == 0:
                raise analysis.AnalysisError('empty file')
            run = analysis.analyse(path, series=not args.no_figures)
        except errors as e:
            msg = getattr(e, 'strerror', None) or str(e) or type(e).__name__
            if msg.startswith(f'{path}: '):  # the bag reader already names the file
                msg = msg[len(f'{path}: '):]
            print(f'parasync-analyze: error: {path}: {msg}', file=sys.stderr)
            return EXIT_REFUSED
        except Exception as e:  # noqa: BLE001 - a corrupt file can fail deep inside the readers
            print(f'parasync-analyze: error: {path}: cannot read bag ({type(e).__name__}: {e})', file=sys.stderr)
            return EXIT_REFUSED
        print(f"{path}: law {run['law']}, {run['ticks']} ticks, {run['duration']:g} s "
              f"(analysed in {time.perf_counter() - t0:.2f} s)")
        for w in run['warnings']:
            print(f'  warning: {w}')
        runs.append(run)
    differ = unequal_runs(runs) if not args.unequal else ''
    if differ:
        print(f'parasync-analyze: error: runs of different length, servo period or platform are not compared '
              f'(--unequal compares them anyway): {differ}', file=sys.stderr)
        return EXIT_REFUSED
    out = report.write_report(runs, args.out_dir, figures=not args.no_figures)
    print()
    print(out['markdown_tables'])
    print(f"Report: {out['report']} (also {out['json'].name}, {out['csv'].name}"
          + (', ' + ', '.join(p.name for p in out['figures']) if out['figures'] else '') + ')')
    return 0


if __name__ == '__main__':
    sys.exit(main())
