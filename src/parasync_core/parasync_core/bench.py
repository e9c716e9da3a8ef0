"""``parasync-bench``: in-process core speed — simulated seconds per wall second at the configured servo rate.

    parasync-bench [CONFIG.yaml ...] [--seconds 0.5]

Prints one line per law (plant with all its configured non-idealities, controller, reference) with µs per tick
and the real-time factor. A benchmark, not a test: nothing here asserts a speed.
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from . import runner
from .config import load_run

DEFAULT = 'config/tapmp_sim.yaml'


def measure(paths: list[str], law: str, seconds: float) -> tuple[float, float]:
    """(µs per tick, simulated seconds per wall second) of one in-process run."""
    with tempfile.TemporaryDirectory() as tmp:
        overlay = Path(tmp) / 'overlay.yaml'
        overlay.write_text(f'/**: {{ros__parameters: {{duration: {seconds!r}}}}}\n'
                           f'controller: {{ros__parameters: {{law: {law}}}}}\n')
        cfg = load_run([*paths, str(overlay)])
    t0 = time.perf_counter()
    runner.run(cfg)
    wall = time.perf_counter() - t0
    return wall / cfg.plant.ticks * 1e6, seconds / wall


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='parasync-bench', description=__doc__.split('\n')[0])
    ap.add_argument('configs', nargs='*', help='parameter files (default: config/tapmp_sim.yaml in the current directory)')
    ap.add_argument('--seconds', type=float, default=0.5, help='simulated seconds per law')
    ap.add_argument('--laws', nargs='+', default=['apd_dc', 'sc_dc'])
    a = ap.parse_args(argv)
    paths = a.configs or [DEFAULT]
    for law in a.laws:
        us, rtf = measure(paths, law, a.seconds)
        print(f'in-process {law:7s}: {us:8.1f} µs/tick ({1e3 / us:5.1f} kticks/s), '
              f'{rtf:6.3f} simulated s per wall s at Ts = 1e-4 s')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
