"""Compile the nodes' kernels once per installation, so that no node compiles during the graph's start-up
handshake (``scripts/setup_venv.sh`` calls it for the scripts' experiments)::

    python -m parasync_core.precompile CONFIG.yaml:LAW[,LAW…] […]      e.g. config/<platform>_sim.yaml:pd,sc_dc

For each configuration (with ``config/laws/<LAW>.yaml`` beside it) the plant, cabinet and controller kernels are
built with the numba engine and run once; numba caches the machine code next to the installed modules, and later
processes load it in well under a second. Jobs run in parallel processes, one per usable CPU.
"""
from __future__ import annotations

import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

def compile_job(base: str, law: str) -> tuple[str, float]:
    """Build every kernel of one experiment with the numba engine and run each once (the compile)."""
    import numpy as np

    from .control.controller import Controller, Reference
    from .setups import load_run
    from .sim.cabinet import Cabinet
    from .sim.plant import Plant
    t0 = time.perf_counter()
    cfg = load_run([base, str(Path(base).parent / 'laws' / f'{law}.yaml')])
    p = cfg.plant
    plant, cab = Plant(p, 'numba'), Cabinet(p.safety, p.n_joints, p.servo_period, p.params.lsb, 'numba')
    ctl = Controller(cfg.controller, 'numba')
    q = cab.read(0, plant.measure(), None)
    z = np.zeros(p.n_joints)
    zm = np.zeros(p.platform.task_dims)
    u = ctl.step(q, Reference(z, z, z, zm, zm, zm), p.servo_period)
    plant.step(*cab.drive(0, u))
    cab.estop(1)
    cab.enable(2)
    return f'{Path(base).name} {law}', time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    jobs = [(base, law) for arg in (sys.argv[1:] if argv is None else argv)
            for base, laws in [arg.rsplit(':', 1)] for law in laws.split(',')]
    t0 = time.perf_counter()
    try:
        workers = max(1, min(len(jobs), len(os.sched_getaffinity(0))))
    except AttributeError:  # pragma: no cover - not Linux
        workers = 1
    with ProcessPoolExecutor(max_workers=workers) as pool:
        for name, seconds in pool.map(compile_job, *zip(*jobs)):
            print(f'[setup] kernels of {name}: {seconds:.1f} s', flush=True)
    print(f'[setup] kernels compiled or loaded in {time.perf_counter() - t0:.1f} s', flush=True)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
