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

"""Where the runs go: a Dask ``distributed.Client``.

By default a :class:`distributed.LocalCluster` sized to this machine — one single-threaded worker process per CPU
this process may use (the compiled loop is single-threaded, so a worker per core keeps every core busy without
oversubscribing it), listening on 127.0.0.1 only, on ports of its own (scheduler and dashboard: any free port,
so sweeps on one machine do not collide). ``scheduler='tcp://host:8786'`` joins any running cluster instead::

    dask scheduler                                    # on one host
    dask worker tcp://host:8786 --nthreads 1 --nworkers auto   # on every host (ParaSync installed in its env)
    parasync-sweep SWEEP.yaml -o OUT --scheduler tcp://host:8786

The base parameter files travel with the work (held in memory), so workers need ParaSync, not the files.
"""
from __future__ import annotations

import contextlib
import logging
from typing import Iterator

from parasync_core.sim.batch import default_workers


@contextlib.contextmanager
def client(scheduler: str | None = None, workers: int | None = None) -> Iterator:
    """A connected ``distributed.Client`` for the ``with`` block (a LocalCluster of ``workers`` processes,
    default one per usable CPU, closed afterwards; or the cluster at ``scheduler``)."""
    from distributed import Client, LocalCluster
    if scheduler:
        with Client(scheduler) as c:
            yield c
        return
    n = workers or default_workers()
    with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host='127.0.0.1',
                      dashboard_address='127.0.0.1:0',
                      silence_logs=logging.ERROR) as cluster, Client(cluster) as c:
        yield c


def parse(ap, argv: list[str] | None):
    """``ap``'s arguments with the options every sweep and tuning command shares: ``--check`` (validate and exit),
    ``-o`` required otherwise, and where runs go (``--workers N``, ``--scheduler ADDRESS`` or ``--serial``)."""
    ap.add_argument('--check', action='store_true', help='validate and exit')
    where = ap.add_mutually_exclusive_group()
    where.add_argument('--workers', type=int, help='LocalCluster worker processes (default: one per usable CPU)')
    where.add_argument('--scheduler', help='address of a running Dask scheduler, e.g. tcp://host:8786')
    where.add_argument('--serial', action='store_true', help='run in this process, without Dask')
    a = ap.parse_args(argv)
    if not a.check and not a.out:
        ap.error('-o/--out is required (or --check)')
    return a


def chosen(args):
    """The client :func:`parse`'s options ask for, as a context manager (None: serially, here)."""
    return contextlib.nullcontext(None) if args.serial else client(args.scheduler, args.workers)


def worker_count(c) -> int:
    """Threads the cluster offers (what batches are sized for)."""
    return max(1, sum(w.get('nthreads', 1) for w in c.scheduler_info().get('workers', {}).values()))
