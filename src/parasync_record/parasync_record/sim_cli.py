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

"""``parasync-sim``: validate configurations, or run them in-process and print the error statistics.

    parasync-sim --check CONFIG.yaml [...]           validate only (exit 2 with the offending file/node/key)
    parasync-sim CONFIG.yaml [...] [--save RUN.npz] [--bag RUN_DIR] [--engine numpy|numba]

Statistics in the layout of the platform's paper (000: STD and MAE in µm; 001: RMSE in degrees). ``--bag`` writes
the run as a bag with the node graph's topics, so that ``parasync-analyze`` evaluates in-process and graph runs
the same way. ``--check`` validates every node's section, the recorder's and the ``graph.*`` keys included: what
it accepts, the nodes accept; it also prints the spectral radius of the run's linearized sampled loop
(:mod:`parasync_core.loop`: the configured delays, L = Ts of a time-delay law, the zero-order hold — what eq. 25
of 001 cannot see), and the verdict, without refusing anything. ``--save`` and ``--bag`` must name new files:
they are checked before the simulation starts (exit 2 naming the path), and nothing is ever overwritten. Exit
status 4: the run completed but the cabinet disabled the amplifiers (its first stop is printed).
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from parasync_core import loop, metrics
from parasync_core.params.reader import ConfigError
from parasync_core.sim import runner
from parasync_core.sim.cabinet import EXIT_CABINET_STOPPED, first_stop
from parasync_core.timeseries import TimeSeries

from . import outputs
from .recorder_params import check_run


def summary_table(ts: TimeSeries, platform) -> str:
    """The run's error statistics in its platform's units and its paper's statistics."""
    task = platform.task_errors(ts.x_ref, ts.q_meas, ts.meta['rig']) if platform.task_errors else None
    summary = metrics.summary(metrics.error_series(ts.t, ts.q_ref, ts.q_meas, task))
    unit, f = platform.units.display
    rows = []
    for group, values in summary.items():
        if group == 'task':
            scale = np.array([s for _, s in platform.units.task_display])
            units = ', '.join(u for u, _ in platform.units.task_display)
        else:
            scale, units = f, unit
        stats = '  '.join(f'{s.upper()} {np.round(np.array(values[s]) * scale, 4)}' for s in platform.stats)
        rows.append(f'{group:16s} {stats}  [{units}]')
    return '\n'.join(rows)


def npz_name(path: str) -> str:
    """The file numpy's ``savez`` writes for ``path`` (it appends ``.npz`` where the name lacks it)."""
    return path if path.endswith('.npz') else path + '.npz'


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='parasync-sim', description=__doc__.split('\n')[0])
    ap.add_argument('configs', nargs='+', help='ROS 2 parameter files, merged in order')
    ap.add_argument('--check', action='store_true', help='validate the configuration and exit')
    ap.add_argument('--save', help='write the time series to this .npz')
    ap.add_argument('--bag', help='write the run as an MCAP bag with the graph topics')
    ap.add_argument('--engine', choices=runner.ENGINES, default='numpy',
                    help='numpy: the kernels in CPython (the reference path); numba: compiled (same numbers)')
    a = ap.parse_args(argv)
    try:
        cfg = check_run(a.configs)
    except (ConfigError, OSError) as exc:
        print(f'parasync-sim: configuration error: {exc}', file=sys.stderr)
        return 2
    try:                                        # every output checked before the simulation, not after it
        save = outputs.new_file(npz_name(a.save), '--save') if a.save else None
        bag = outputs.new_bag(a.bag, '--bag') if a.bag else None
    except outputs.OutputError as exc:
        print(f'parasync-sim: {exc}', file=sys.stderr)
        return 2
    law = cfg.controller.law.name
    if a.check:
        rho = loop.linearize(cfg).spectral_radius
        print(f'parasync-sim: {len(a.configs)} file(s) OK: {cfg.plant.platform.name}, law {law}, '
              f'{cfg.plant.ticks} ticks; sampled loop ρ = {rho:.4f} ({"stable" if rho < 1.0 else "UNSTABLE"} '
              'as linearized at the first pose)')
        return 0
    t0 = time.perf_counter()
    ts = runner.run(cfg, engine=a.engine)
    wall = time.perf_counter() - t0
    sim = cfg.plant.ticks * cfg.plant.servo_period
    print(f'{law}: {cfg.plant.ticks} ticks, {sim:.3f} s simulated in {wall:.2f} s ({sim / wall:.2f}× real time, '
          f'{a.engine})')
    print(summary_table(ts, cfg.plant.platform))
    if save:
        ts.save(save)
    if bag:
        from .export import write_timeseries_bag
        write_timeseries_bag(ts, bag, law, cfg.sources)
        print(f'bag: {bag}')
    stop = first_stop(ts.meta.get('events', []))
    if stop:
        print(f'parasync-sim: cabinet: {stop} (exit status {EXIT_CABINET_STOPPED})', file=sys.stderr)
        return EXIT_CABINET_STOPPED
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
