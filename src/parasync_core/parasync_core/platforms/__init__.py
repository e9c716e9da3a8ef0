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

"""The platform registry: the built-in robots, and any other package's through the entry-point group
``parasync.platforms`` (``name = package.module``, the module defining ``PLATFORM``), like a pluginlib plugin.

Adding a robot = one folder with its kernels, parameters and report layout, plus one line in :data:`BUILTIN`
(or one entry point in its own package's metadata, without touching this one).
"""
from __future__ import annotations

import importlib
from functools import lru_cache
from importlib.metadata import entry_points

from .base import Platform, Units

__all__ = ['Platform', 'Units', 'BUILTIN', 'get', 'names', 'rescan']

BUILTIN = {
    'tapmp': 'parasync_core.platforms.tapmp',     # 000: the three-axis parallel motion platform, PMAC at 10 kHz
    'par4': 'parasync_core.platforms.par4',       # 001: the Par4-like 4-DOF robot, STM32 at 200 Hz
}
GROUP = 'parasync.platforms'
DEFAULT = next(iter(BUILTIN))


@lru_cache(maxsize=None)
def _modules() -> dict[str, str]:
    found = {ep.name: ep.value for ep in entry_points(group=GROUP)}
    return {**found, **BUILTIN}


def names() -> tuple[str, ...]:
    """Every registered platform name (built-ins first)."""
    return tuple(BUILTIN) + tuple(sorted(set(_modules()) - set(BUILTIN)))


@lru_cache(maxsize=None)
def get(name: str) -> Platform:
    """The platform called ``name``; KeyError naming the registered ones."""
    module = _modules().get(name)
    if module is None:
        raise KeyError(f'unknown platform {name!r} (registered: {", ".join(names())})')
    platform = importlib.import_module(module).PLATFORM
    if platform.name != name:
        raise KeyError(f'{module}.PLATFORM is called {platform.name!r}, registered as {name!r}')
    return platform


def rescan() -> None:
    """Look for entry points again (after a platform package was installed or put on sys.path at run time)."""
    _modules.cache_clear()
    get.cache_clear()
