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

"""``parasync-bench``: in-process core speed: reference numpy path, compiled engine, batched sweeps (issue 7).

    parasync-bench [CONFIG.yaml ...] [--seconds 0.5] [--fast-seconds 2.5] [--batch 16] [--workers N]

For each law (plant with all its configured non-idealities, controller, reference, cabinet) it prints, all
measured in this run: the reference path's µs per tick (``runner.run``: the kernels in CPython, ``--seconds``
simulated), the compiled engine's µs per tick (``runner.run(engine='numba')``, ``--fast-seconds`` simulated,
best of ``--repeat``, first call timed apart as compile/cache load) with the speed-up ratio and the real-time
factor, whether the two paths agree bit for bit on the ticks both ran, and the aggregate simulated seconds per
wall second of a batch of ``--batch`` configurations (a ±20 % sweep of the first gain,
``parasync_core.sim.batch``) with its ratio to the single fast run. A benchmark, not a test: nothing here
asserts a speed. The machine's load average is printed too: on a shared machine every figure depends on it.
"""
from __future__ import annotations

import argparse
import dataclasses
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from . import platforms
from .setups import RunConfig, load_run
from .sim import batch, runner

DEFAULT = f'config/{platforms.DEFAULT}_sim.yaml'
FIELDS = ('q_meas', 'command', 'applied', 'x_true', 'q_true')


def with_law(paths: list[str], law: str, seconds: float) -> RunConfig:
    """The configuration of ``paths`` with ``law`` and ``seconds`` of simulated time (an overlay file)."""
    with tempfile.TemporaryDirectory() as tmp:
        overlay = Path(tmp) / 'overlay.yaml'
        overlay.write_text(f'/**: {{ros__parameters: {{duration: {seconds!r}}}}}\n'
                           f'controller: {{ros__parameters: {{law: {law}}}}}\n')
        return load_run([*paths, str(overlay)])


def timed(fn, repeat: int = 1) -> tuple[float, object, float]:
    """(best wall time of ``repeat`` calls, last result, CPU time of the process (all threads) in that call)."""
    best, out, cpu = np.inf, None, np.nan
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        wall, used = time.perf_counter() - t0, time.process_time() - c0
        if wall < best:
            best, cpu = wall, used
    return best, out, cpu


def sweep(cfg: RunConfig, n: int) -> list[RunConfig]:
    """``n`` variants of ``cfg`` with the first gain of its law scaled over 0.8 … 1.2 (a sweep's typical batch)."""
    values = cfg.controller.values
    key = next(iter(values))
    out = []
    for s in np.linspace(0.8, 1.2, n) if n > 1 else [1.0]:
        scaled = {**values, key: tuple(v * s for v in values[key])}
        out.append(dataclasses.replace(cfg, controller=cfg.controller.with_gains(scaled)))
    return out


def measure(paths: list[str], law: str, seconds: float, engine: str = 'numpy') -> tuple[float, float]:
    """(µs per tick, simulated seconds per wall second) of one in-process run with ``engine``; the numba engine
    is called once first (compile or cache load) and timed as the best of three."""
    cfg = with_law(paths, law, seconds)
    run = lambda: runner.run(cfg, engine=engine)  # noqa: E731
    if engine != 'numpy':
        run()
    wall, _, _ = timed(run, 1 if engine == 'numpy' else 3)
    return wall / cfg.plant.ticks * 1e6, seconds / wall


def measure_batch(paths: list[str], law: str, seconds: float, size: int = 16,
                  workers: int | None = None) -> tuple[float, int]:
    """(aggregate simulated seconds per wall second, threads) of a batch of ``size`` runs of ``seconds``
    (a ±20 % sweep of the law's first gain, parasync_core.sim.batch), best of three after a warm-up."""
    cfgs = sweep(with_law(paths, law, seconds), size)
    n = min(workers or batch.default_workers(), len(cfgs))
    batch.run_batch(cfgs[:1], workers=1)
    wall, _, _ = timed(lambda: batch.run_batch(cfgs, workers=n), 3)
    return size * seconds / wall, n


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='parasync-bench', description=__doc__.split('\n')[0])
    ap.add_argument('configs', nargs='*',
                    help='parameter files (default: config/<default platform>_sim.yaml in the current directory)')
    ap.add_argument('--seconds', type=float, default=0.5, help='simulated seconds of the reference run per law')
    ap.add_argument('--fast-seconds', type=float, default=2.5, help='simulated seconds of each fast run')
    ap.add_argument('--repeat', type=int, default=3, help='fast and batch timings: best of this many')
    ap.add_argument('--batch', type=int, default=16, help='configurations in the batch (0: no batch)')
    ap.add_argument('--workers', type=int, default=None, help='batch threads (default: one per usable CPU)')
    ap.add_argument('--laws', nargs='+', default=['apd_dc', 'sc_dc'])
    a = ap.parse_args(argv)
    paths = a.configs or [DEFAULT]
    print(f'machine: {os.cpu_count()} CPUs, load average {", ".join(f"{x:.2f}" for x in os.getloadavg())}')
    for law in a.laws:
        ref_cfg = with_law(paths, law, a.seconds)
        ref_wall, ref_ts, _ = timed(lambda: runner.run(ref_cfg))
        ref_us = ref_wall / ref_cfg.plant.ticks * 1e6
        print(f'{law}: reference (numpy)  {ref_us:9.1f} µs/tick  ({a.seconds / ref_wall:7.3f}× real time, '
              f'{a.seconds} s simulated)')
        fast_cfg = with_law(paths, law, a.fast_seconds)
        first, _, _ = timed(lambda: runner.run(fast_cfg, engine='numba'))
        fast_wall, fast_ts, _ = timed(lambda: runner.run(fast_cfg, engine='numba'), a.repeat)
        fast_us = fast_wall / fast_cfg.plant.ticks * 1e6
        rtf = a.fast_seconds / fast_wall
        print(f'{law}: fast (numba)       {fast_us:9.3f} µs/tick  ({rtf:7.1f}× real time, {a.fast_seconds} s '
              f'simulated, best of {a.repeat}; first call {first:.2f} s incl. compile/cache load)')
        print(f'{law}: speed-up {ref_us / fast_us:8.1f}×   real time factor {rtf:.1f} at Ts = '
              f'{fast_cfg.plant.servo_period:g} s')
        n = min(ref_cfg.plant.ticks, fast_cfg.plant.ticks)
        same = all(np.array_equal(getattr(ref_ts, f)[:n], getattr(fast_ts, f)[:n]) for f in FIELDS)
        print(f'{law}: fast = reference on the {n} ticks both ran: '
              + ('bit for bit' if same else 'DIFFERENT'))
        if a.batch > 0:
            cfgs = sweep(fast_cfg, a.batch)
            workers = min(a.workers or batch.default_workers(), len(cfgs))
            wall, _, cpu = timed(lambda: batch.run_batch(cfgs, workers=workers), a.repeat)
            sim = len(cfgs) * a.fast_seconds
            agg = sim / wall
            print(f'{law}: batch of {len(cfgs)} ({workers} threads)  {agg:8.1f} simulated s per wall s in '
                  f'aggregate = {agg / rtf:.2f}× the single fast run  ({cpu / wall:.2f} CPUs busy, '
                  f'{sim / cpu:.1f} simulated s per CPU s)')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
