"""``parasync-sim``: validate configurations, or run them in-process and print the error statistics.

000 Tables 1–3 statistics on the TAPMP, 001 Tables 3–8 (RMSE in degrees) on the Par4.

    parasync-sim --check CONFIG.yaml [...]           validate only (exit 2 with the offending file/node/key)
    parasync-sim CONFIG.yaml [...] [--save RUN.npz] [--bag RUN.mcap] [--engine numpy|numba]

``--bag`` writes the run as a bag with the node graph's topics (needs parasync_record), so that
``parasync-analyze`` evaluates in-process and graph runs the same way.
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from . import metrics, runner
from .config import ConfigError, load_run


def _table(summary: dict) -> str:
    """TAPMP: STD and MAE in µm (000's tables)."""
    rows = []
    for group, unit in (('tracking', 'µm'), ('synchronization', 'µm'), ('task', 'µm, µm, µrad')):
        s = summary[group]
        rows.append(f'{group:16s} STD {np.round(np.array(s["std"]) * 1e6, 3)}  '
                    f'MAE {np.round(np.array(s["mae"]) * 1e6, 3)}  [{unit}]')
    return '\n'.join(rows)


def _table_par4(summary: dict) -> str:
    """Par4: RMSE in degrees (001's tables), joints and adjacent pairs 1-2, 2-3, 3-4, 4-1."""
    return '\n'.join(f'{group:16s} RMSE {np.round(np.degrees(summary[group]["rmse"]), 4)}  [deg]'
                     for group in ('tracking', 'synchronization'))


def summary_table(ts) -> str:
    """The run's error statistics in its platform's layout."""
    if ts.meta.get('platform') == 'par4':
        return _table_par4(metrics.summary(metrics.error_series(ts.t, ts.q_ref, ts.q_meas)))
    return _table(metrics.summary(metrics.error_series(ts.t, ts.q_ref, ts.q_meas, ts.x_ref, ts.meta['L1'])))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='parasync-sim', description=__doc__.split('\n')[0])
    ap.add_argument('configs', nargs='+', help='ROS 2 parameter files, merged in order')
    ap.add_argument('--check', action='store_true', help='validate the configuration and exit')
    ap.add_argument('--save', help='write the time series to this .npz')
    ap.add_argument('--bag', help='write the run as an MCAP bag with the graph topics')
    ap.add_argument('--engine', choices=('numpy', 'numba'), default='numpy',
                    help='numpy: the reference path; numba: the compiled TAPMP engine (same numbers bit for bit)')
    a = ap.parse_args(argv)
    try:
        cfg = load_run(a.configs)
    except (ConfigError, OSError) as exc:
        print(f'parasync-sim: configuration error: {exc}', file=sys.stderr)
        return 2
    if a.check:
        print(f'parasync-sim: {len(a.configs)} file(s) OK: law {cfg.controller.law}, {cfg.plant.ticks} ticks')
        return 0
    t0 = time.perf_counter()
    ts = runner.run(cfg, engine=a.engine)
    wall = time.perf_counter() - t0
    sim = cfg.plant.ticks * cfg.plant.params.servo_period
    print(f'{cfg.controller.law}: {cfg.plant.ticks} ticks, {sim:.3f} s simulated in {wall:.2f} s '
          f'({sim / wall:.2f}× real time)')
    print(summary_table(ts))
    if a.save:
        ts.save(a.save)
    if a.bag:
        from parasync_record.export import write_timeseries_bag
        write_timeseries_bag(ts, a.bag, cfg.controller.law, cfg.sources)
        print(f'bag: {a.bag}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
