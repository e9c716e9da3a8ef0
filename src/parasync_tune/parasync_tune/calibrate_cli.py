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

"""``parasync-calibrate``: fit named unknowns of a twin to a recorded bag (:mod:`.calibrate`) or to published
numbers (``--targets``, :mod:`.calibrate_targets`).

    parasync-calibrate BAG --base FILE [FILE …] --fit KEY [--fit KEY …] [--bound KEY=LO:HI …]
                       [--start-from-bag] [--first S] [--horizon S] [--engine numba|numpy] -o OUT
    parasync-calibrate --targets FILE --base FILE [FILE …] --fit KEY [--fit KEY …] [--bound KEY=LO:HI …] -o OUT

KEY: a plant parameter as a varied key (``plant.body.m2``, ``plant.viscous[2]``, ``plant.command_delay``; with
``--targets`` also a controller one, e.g. ``controller.units.velocity_time``, and decimal only).
``--start-from-bag``: the twin's initial joint positions and velocities are unknowns too, started from the bag's
first readings (``plant.start_offset[j]``, ``plant.start_velocity_offset[j]``; :func:`.calibrate.start_unknowns`).
OUT must be new;
it gets calibrated.yaml, calibration.json and report.md (:mod:`.calibrate_report`, :mod:`.calibrate_targets_report`).
Exit status: 0 calibrated, 3 fitted but the twin does not follow the rig (its residual grows with the horizon: the
model lacks something; the files are written all the same), 2 refused before any replay (the message names the
file, key or path).
"""
from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from parasync_core.params.reader import ConfigError
from parasync_core.sim.runner import ENGINES
from parasync_record import analysis, bag_reader, outputs

from . import calibrate, calibrate_report, calibrate_targets, calibrate_targets_report
from .variation import Base

EXIT_DOES_NOT_FOLLOW = 3


def bound(text: str) -> tuple[str, tuple[float, float]]:
    key, sep, span = text.partition('=')
    lo, sep2, hi = span.partition(':')
    try:
        if not (sep and sep2):
            raise ValueError
        return key, (float(lo), float(hi))
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not KEY=LO:HI') from None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='parasync-calibrate', description=__doc__.split('\n')[0])
    ap.add_argument('bag', nargs='?', help='the recorded bag (MCAP)')
    ap.add_argument('--targets', metavar='FILE', help='fit to the published numbers of FILE instead of a bag')
    ap.add_argument('--base', nargs='+', required=True, metavar='FILE', help='the twin\'s parameter files')
    ap.add_argument('--fit', action='append', default=[], metavar='KEY', help='a plant parameter to fit')
    ap.add_argument('--bound', action='append', default=[], type=bound, metavar='KEY=LO:HI',
                    help='the range searched for KEY (default: base/5 … 5·base; integers base ± 1)')
    ap.add_argument('--start-from-bag', action='store_true',
                    help='fit the initial joint positions and velocities too, from the bag\'s first readings')
    ap.add_argument('--first', type=float, default=calibrate.FIRST_HORIZON, help='first horizon [s]')
    ap.add_argument('--horizon', type=float, help='last horizon [s] (default: the whole bag)')
    ap.add_argument('--engine', choices=ENGINES, default='numba')
    ap.add_argument('-o', '--out', required=True, help='output directory (must not exist)')
    a = ap.parse_args(argv)
    try:
        out = Path(a.out)
        if out.exists():
            raise outputs.OutputError(f'-o {out.absolute()}: exists (a calibration never overwrites; choose a new '
                                      'path)')
        outputs.report_dir(out, '-o')
        if (a.bag is None) == (a.targets is None):
            raise ConfigError('give a bag or --targets FILE, one of them')
        if not a.fit and not (a.start_from_bag and a.bag):
            raise ConfigError('--fit KEY: name at least one unknown (or --start-from-bag with a bag)')
        if a.start_from_bag and a.targets is not None:
            raise ConfigError('--start-from-bag: only with a bag (--targets runs the configured start)')
        if a.targets is not None:
            return _targets(a, out, argv)
        if a.first <= 0 or (a.horizon is not None and a.horizon <= 0):
            raise ConfigError('--first and --horizon: expected seconds > 0')
        bag = analysis.load_run(a.bag)
        base = Base(a.base)
        fitted = calibrate.unknowns(base, a.fit, dict(a.bound))
        if a.start_from_bag:
            start = calibrate.start_unknowns(base, bag)
            twice = {u.name for u in fitted} & {u.name for u in start}
            if twice:
                raise ConfigError(f'--fit {sorted(twice)[0]}: --start-from-bag fits the start already')
            fitted += start
        twin = calibrate.Twin(base, fitted, bag, a.engine)
    except (ConfigError, outputs.OutputError, bag_reader.BagError, analysis.AnalysisError, OSError) as exc:
        print(f'parasync-calibrate: {exc}', file=sys.stderr)
        return 2
    cal = calibrate.fit(twin, a.first, a.horizon)
    check = calibrate_report.closed_loop_check(twin, cal, analysis.analyse_timeseries(bag))
    calibrate_report.write(out, twin, cal, check, a.bag)
    fitted = ', '.join(f'{k} = {v:.6g}' for k, v in cal.values.items())
    print(f'parasync-calibrate: {fitted}; noise σ̂ = {cal.noise_std:.3g}; report in {out / "report.md"}')
    if not cal.follows:
        print('parasync-calibrate: the twin does not follow the rig (its residual grows with the horizon): the '
              'model lacks something; see the report', file=sys.stderr)
        return EXIT_DOES_NOT_FOLLOW
    return 0


def _targets(a: argparse.Namespace, out: Path, argv: list[str] | None) -> int:
    """The ``--targets`` mode: refuse before any run (ConfigError to the caller), then fit and write."""
    base = Base(a.base)
    fitted = calibrate.unknowns(base, a.fit, dict(a.bound), sections=('plant', 'controller'))
    if any(u.integer or u.low <= 0 for u in fitted):
        raise ConfigError(f'--fit: {[u.name for u in fitted]}: --targets fits decimal factors with a range > 0')
    twin = calibrate_targets.TargetTwin(base, fitted, calibrate_targets.load_targets(a.targets), a.engine)
    result = calibrate_targets.fit(twin)
    command = shlex.join(['parasync-calibrate', *(sys.argv[1:] if argv is None else argv)])
    calibrate_targets_report.write(out, twin, result, command)
    fitted_text = ', '.join(f'{k} = {v:.6g}' for k, v in result.values.items())
    print(f'parasync-calibrate: {fitted_text}; RMS ln ratio {result.base_rms_log_ratio:.3f} → '
          f'{result.rms_log_ratio:.3f}; report in {out / "report.md"}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
