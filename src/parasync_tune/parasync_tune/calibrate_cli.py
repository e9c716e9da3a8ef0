"""``parasync-calibrate``: fit named unknowns of a twin to a recorded bag (:mod:`.calibrate`).

    parasync-calibrate BAG --base FILE [FILE …] --fit KEY [--fit KEY …] [--bound KEY=LO:HI …]
                       [--first S] [--horizon S] [--engine numba|numpy] -o OUT

KEY: a plant parameter as a varied key (``plant.body.m2``, ``plant.viscous[2]``, ``plant.command_delay``). OUT must
be new; it gets calibrated.yaml, calibration.json and report.md (:mod:`.calibrate_report`). Exit status: 0
calibrated, 3 fitted but the twin does not follow the rig (its residual grows with the horizon: the model lacks
something; the files are written all the same), 2 refused before any replay (the message names the file, key or
path).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from parasync_core.params.reader import ConfigError
from parasync_core.sim.runner import ENGINES
from parasync_record import analysis, bag_reader, outputs

from . import calibrate, calibrate_report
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
    ap.add_argument('bag', help='the recorded bag (MCAP)')
    ap.add_argument('--base', nargs='+', required=True, metavar='FILE', help='the twin\'s parameter files')
    ap.add_argument('--fit', action='append', required=True, metavar='KEY', help='a plant parameter to fit')
    ap.add_argument('--bound', action='append', default=[], type=bound, metavar='KEY=LO:HI',
                    help='the range searched for KEY (default: base/5 … 5·base; integers base ± 1)')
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
        if a.first <= 0 or (a.horizon is not None and a.horizon <= 0):
            raise ConfigError('--first and --horizon: expected seconds > 0')
        bag = analysis.load_run(a.bag)
        base = Base(a.base)
        twin = calibrate.Twin(base, calibrate.unknowns(base, a.fit, dict(a.bound)), bag, a.engine)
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


if __name__ == '__main__':
    raise SystemExit(main())
