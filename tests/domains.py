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

"""DDS domains for the tests, claimed exactly as ``scripts/ros_env.sh`` claims them: one machine-wide mechanism,
so a test suite, another suite and any run script on the same machine never share a domain.

A claim is the directory ``/tmp/parasync-domain-<id>`` (``$PARASYNC_DOMAIN_ROOT`` instead of /tmp if set;
mkdir is atomic) holding the claimer's pid. A claim whose process is gone is renamed away first (one rename
wins) and then claimed afresh by mkdir; a claim without a pid counts as held. Claims of this process are
released when it exits.
"""
from __future__ import annotations

import atexit
import os
import random
import shutil
from pathlib import Path

POOL = range(1, 101)                 # the ids ros_env.sh draws from
ROOT = Path(os.environ.get('PARASYNC_DOMAIN_ROOT', '/tmp'))   # as ros_env.sh
_held: list[Path] = []
_rng = random.SystemRandom()


def lock(domain: int) -> Path:
    return ROOT / f'parasync-domain-{domain}'


def alive(claim: Path) -> bool:
    """Whether the process named in ``claim`` still runs (a claim without a readable pid counts as held)."""
    try:
        pid = int((claim / 'pid').read_text().strip())
    except (OSError, ValueError):
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def claim() -> int:
    """A domain id no other claimer on this machine holds, held until this process exits."""
    for _ in range(400):
        domain = _rng.choice(POOL)
        d = lock(domain)
        try:
            d.mkdir()
        except FileExistsError:
            if not alive(d):
                stale = d.with_name(f'{d.name}.stale.{os.getpid()}')
                try:
                    d.rename(stale)
                except OSError:
                    continue
                shutil.rmtree(stale, ignore_errors=True)
            continue
        (d / 'pid').write_text(f'{os.getpid()}\n')
        _held.append(d)
        return domain
    raise RuntimeError('no free ROS_DOMAIN_ID in 1 … 100')


@atexit.register
def release_all() -> None:
    while _held:
        d = _held.pop()
        try:
            if int((d / 'pid').read_text().strip()) == os.getpid():
                shutil.rmtree(d, ignore_errors=True)
        except (OSError, ValueError):
            pass
