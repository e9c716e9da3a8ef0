"""Batched runs for sweeps: many configurations at once, on threads (issue 7).

``run_batch(cfgs)`` gives exactly ``[runner.run(c) for c in cfgs]`` (the numba engine equals the reference path
bit for bit), faster in two ways:

- configurations with the same :class:`~parasync_core.config.ReferenceSetup` (a gain or plant sweep over one
  trajectory) share one set of :func:`~parasync_core.runner.reference_arrays`, computed once;
- the compiled loop releases the GIL (``nogil=True``), so ``workers`` threads run that many configurations at
  the same time (default: one per CPU the process may use).

Each result is a full :class:`~parasync_core.timeseries.TimeSeries` (N × 3 arrays, events, cabinet status), as
from ``runner.run``. TAPMP only (the numba engine refuses other platforms and injected faults).
"""
from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from typing import Iterable

from .. import runner
from ..config import RunConfig
from ..timeseries import TimeSeries


def default_workers() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def run_batch(cfgs: Iterable[RunConfig], workers: int | None = None) -> list[TimeSeries]:
    """Run every configuration with the numba engine; results in the order given."""
    from . import tapmp_engine
    cfgs = list(cfgs)
    for c in cfgs:                       # refuse before anything runs
        tapmp_engine.check_supported(c)
    refs: dict = {}
    for c in cfgs:                       # shared references, computed once per distinct setup
        if c.reference not in refs:
            refs[c.reference] = runner.reference_arrays(c.reference)
    work = lambda c: runner.run(c, engine='numba', reference=refs[c.reference])  # noqa: E731
    n = min(workers or default_workers(), max(1, len(cfgs)))
    if n == 1:
        return [work(c) for c in cfgs]
    with ThreadPoolExecutor(max_workers=n, thread_name_prefix='parasync-batch') as pool:
        return list(pool.map(work, cfgs))
