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

"""The Fast DDS shared-memory files a run's processes created, found while they live and removed once they are gone.

Fast DDS's shared-memory transport keeps, in /dev/shm, one segment per participant (``fastrtps_<16 hex>``) and one
per listening port (``fastrtps_port<N>``, with the named semaphore ``sem.fastrtps_port<N>_mutex``). The process
that owns a segment or listens on a port holds an exclusive ``flock`` on its lock file ``<name>_el`` for as long as
it lives (Fast DDS's ``RobustExclusiveLock``) and removes them when it ends normally; a process killed outright
leaves them behind (≈ 550 KB a participant).

Which files are a run's: the ``<name>_el`` files its processes hold open (``/proc/<pid>/fd``), sampled while they
run (:meth:`Owned.sample`), and not already there when the run started. A file is removed only if nobody holds its
lock any more: :func:`remove_if_unused` takes the lock itself first (so no Fast DDS process can claim it meanwhile;
Fast DDS re-creates a lock file deleted under it), then deletes the segment, its semaphore and the lock file, as
``fastdds shm clean`` does for segments of dead processes. Segments of live processes are never touched.
"""
from __future__ import annotations

import fcntl
import os
from pathlib import Path

SHM = Path('/dev/shm')
PREFIX = 'fastrtps_'
LOCK = '_el'


def names(shm: Path = SHM) -> set[str]:
    """The Fast DDS segment names present in ``shm`` now, without their ``_el`` and ``sem.`` decorations."""
    try:
        entries = os.listdir(shm)
    except OSError:
        return set()
    return {e.removesuffix(LOCK) for e in entries if e.startswith(PREFIX)}


def held_by(pid: int, shm: Path = SHM) -> set[str]:
    """Segment names whose lock file process ``pid`` holds open (it owns the segment or listens on the port)."""
    fds = Path(f'/proc/{pid}/fd')
    held = set()
    try:
        links = [os.readlink(fds / fd) for fd in os.listdir(fds)]
    except OSError:                   # the process is gone (or not ours to look at)
        return held
    for link in links:
        p = Path(link)
        if p.parent == shm and p.name.startswith(PREFIX) and p.name.endswith(LOCK):
            held.add(p.name.removesuffix(LOCK))
    return held


def remove_if_unused(name: str, shm: Path = SHM) -> bool:
    """Remove segment ``name``, its semaphore and its lock file if no process holds the lock; True if removed."""
    try:
        fd = os.open(shm / f'{name}{LOCK}', os.O_RDONLY | os.O_CREAT, 0o666)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:                   # a live process holds it: its segment stays
        os.close(fd)
        return False
    try:
        for f in (name, f'sem.{name}_mutex', f'{name}{LOCK}'):
            try:
                os.unlink(shm / f)
            except FileNotFoundError:
                pass
    finally:
        os.close(fd)
    return True


class Owned:
    """The segments a set of processes created: :meth:`sample` them while they run, :meth:`remove` after."""

    def __init__(self, shm: Path = SHM) -> None:
        self.shm = shm
        self.before = names(shm)       # there before the run: never the run's
        self.names: set[str] = set()

    def sample(self, pids: list[int]) -> None:
        for pid in pids:
            self.names |= held_by(pid, self.shm) - self.before

    def remove(self) -> tuple[list[str], list[str]]:
        """(removed, kept: still locked by a live process) among the sampled segments still present."""
        present = sorted(self.names & names(self.shm))
        removed = [n for n in present if remove_if_unused(n, self.shm)]
        return removed, [n for n in present if n not in removed]
