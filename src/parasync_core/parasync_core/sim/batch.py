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

"""Batched runs for sweeps: many configurations at once, on threads.

``run_batch(cfgs)`` gives exactly ``[runner.run(c, 'numba') for c in cfgs]``, faster in two ways:

- configurations with the same reference (a gain or plant sweep over one trajectory) share one set of
  :func:`~parasync_core.sim.reference.reference_arrays`, computed once;
- the compiled loop releases the GIL (``nogil=True``), so ``workers`` threads run that many configurations at
  the same time (default: one per CPU the process may use).

Each result is a full :class:`~parasync_core.timeseries.TimeSeries`, as from ``runner.run``.
"""
from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from typing import Iterable

from ..setups import ReferenceSetup, RunConfig
from ..timeseries import TimeSeries
from . import runner
from .reference import reference_arrays


def default_workers() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def reference_key(ref: ReferenceSetup) -> tuple:
    """What a reference depends on (runs with the same key track the same arrays)."""
    return ref.platform.name, ref.trajectory, ref.geometry, ref.servo_period, ref.ticks


def run_batch(cfgs: Iterable[RunConfig], workers: int | None = None, engine: str = 'numba') -> list[TimeSeries]:
    """Run every configuration; results in the order given."""
    cfgs = list(cfgs)
    refs: dict = {}
    for c in cfgs:                       # shared references, computed once per distinct setup
        key = reference_key(c.reference)
        if key not in refs:
            refs[key] = reference_arrays(c.reference, engine)
    work = lambda c: runner.run(c, engine, refs[reference_key(c.reference)])  # noqa: E731
    n = min(workers or default_workers(), max(1, len(cfgs)))
    if n == 1:
        return [work(c) for c in cfgs]
    with ThreadPoolExecutor(max_workers=n, thread_name_prefix='parasync-batch') as pool:
        return list(pool.map(work, cfgs))
