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

    def add(self, space: str, first_tick: int, pos: np.ndarray, vel: np.ndarray, acc: np.ndarray) -> None:
        """Store a chunk (arrays of shape (points, n)) starting at ``first_tick``."""
        self._chunks[space][first_tick] = (np.asarray(pos), np.asarray(vel), np.asarray(acc))

    def _find(self, space: str, k: int) -> tuple[np.ndarray, ...] | None:
        for k0, arrays in self._chunks[space].items():
            if k0 <= k < k0 + len(arrays[0]):
                return tuple(a[k - k0] for a in arrays)
        return None

    def get(self, k: int, need_task: bool = True) -> Reference | None:
        """The reference for tick ``k``, or None if (part of) it has not arrived yet."""
        joint = self._find('joint', k)
        task = self._find('task', k)
        if joint is None or (need_task and task is None):
            return None
        return Reference(*joint, *(task if task is not None else (None, None, None)))

    def release_before(self, k: int) -> None:
        """Forget chunks that end before tick ``k`` (they have been used)."""
        for chunks in self._chunks.values():
            for k0 in [k0 for k0, a in chunks.items() if k0 + len(a[0]) <= k]:
                del chunks[k0]

    def __len__(self) -> int:
        return sum(len(c) for c in self._chunks.values())
