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

"""Compile the nodes' kernels once per installation, so that no node compiles during the graph's start-up
handshake (``scripts/setup_venv.sh`` calls it for the scripts' experiments)::

    python -m parasync_core.precompile CONFIG.yaml:LAW[,LAW…] […]      e.g. config/<platform>_sim.yaml:pd,sc_dc

For each configuration (with ``config/laws/<LAW>.yaml`` beside it) the plant node's and the controller node's
kernels are built with the numba engine and run once (the analysis' task-error kernel too); numba caches the
machine code next to the installed modules, and later processes load it in well under a second. Jobs run in
parallel processes, one per usable CPU.
"""
from __future__ import annotations

import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path


def compile_job(base: str, laws: list[str]) -> tuple[str, float]:
    """Build what the plant node (rig, final reading, e-stop and re-enable) and the controller node (each law)
    run, with the numba engine, and run each once (the compile, or the load from numba's cache)."""
    import numpy as np

    from .control.controller import Controller, Reference
    from .setups import load_run
    from .sim.servo import Rig
    t0 = time.perf_counter()
    for law in laws:
        cfg = load_run([base, str(Path(base).parent / 'laws' / f'{law}.yaml')])
        z, zm = np.zeros(cfg.plant.n_joints), np.zeros(cfg.plant.platform.task_dims)
        Controller(cfg.controller, 'numba').step(z, Reference(z, z, z, zm, zm, zm), cfg.plant.servo_period)
    rig = Rig(cfg.plant, 'numba')
    rig.actuate(0, rig.sense(0))
    rig.plant.measure()
    rig.cabinet.estop(1)
    rig.cabinet.enable(2)
    p = cfg.plant.platform
    if p.task_errors is not None:              # the analysis' forward kinematics
        q = np.zeros((1, cfg.plant.n_joints))
        p.task_errors(np.zeros((1, p.task_dims)), q, p.run_info(cfg.plant.params.body))
    return f'{Path(base).name} ({", ".join(laws)})', time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    jobs = [(base, laws.split(',')) for arg in (sys.argv[1:] if argv is None else argv)
            for base, laws in [arg.rsplit(':', 1)]]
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
