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

"""The controller's reference buffer — PMAC's rotary buffer: chunks of reference points arrive ahead of time,
are looked up by tick index, and are dropped once used. A tick with no reference is never acted on.
"""
from __future__ import annotations

import numpy as np

from .control.controller import Reference


class ReferenceBuffer:
    """Joint and task reference chunks keyed by the tick index of their first point."""

    def __init__(self) -> None:
        self._chunks: dict[str, dict[int, tuple[np.ndarray, ...]]] = {'joint': {}, 'task': {}}
        self._current: dict[str, tuple[int, int, tuple[np.ndarray, ...]]] = {}   # space → (k0, end, arrays)
        self._first_end = np.inf        # earliest end tick of any stored chunk: nothing to release before it

    def add(self, space: str, first_tick: int, pos: np.ndarray, vel: np.ndarray, acc: np.ndarray) -> None:
        """Store a chunk (arrays of shape (points, n)) starting at ``first_tick``."""
        arrays = (np.asarray(pos), np.asarray(vel), np.asarray(acc))
        self._chunks[space][first_tick] = arrays
        self._current.pop(space, None)
        self._first_end = min(self._first_end, first_tick + len(arrays[0]))

    def _find(self, space: str, k: int) -> tuple[np.ndarray, ...] | None:
        hit = self._current.get(space)   # consecutive ticks hit the same chunk: look there first
        if hit is None or not hit[0] <= k < hit[1]:
            hit = next(((k0, k0 + len(a[0]), a) for k0, a in self._chunks[space].items()
                        if k0 <= k < k0 + len(a[0])), None)
            if hit is None:
                return None
            self._current[space] = hit
        k0, _, (pos, vel, acc) = hit
        return pos[k - k0], vel[k - k0], acc[k - k0]

    def get(self, k: int, need_task: bool = True) -> Reference | None:
        """The reference for tick ``k``, or None if (part of) it has not arrived yet."""
        joint = self._find('joint', k)
        task = self._find('task', k)
        if joint is None or (need_task and task is None):
            return None
        return Reference(*joint, *(task if task is not None else (None, None, None)))

    def release_before(self, k: int) -> None:
        """Forget chunks that end before tick ``k`` (they have been used)."""
        if k < self._first_end:
            return
        for space, chunks in self._chunks.items():
            for k0 in [k0 for k0, a in chunks.items() if k0 + len(a[0]) <= k]:
                del chunks[k0]
            if space in self._current and self._current[space][1] <= k:
                del self._current[space]
        self._first_end = min((k0 + len(a[0]) for c in self._chunks.values() for k0, a in c.items()),
                              default=np.inf)

    def __len__(self) -> int:
        return sum(len(c) for c in self._chunks.values())
