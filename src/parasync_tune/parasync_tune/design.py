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

"""Designs of experiments: which values the varied parameters take in each run.

A :class:`Dimension` is one varied key with either a list of ``values`` or a ``range`` [low, high] (uniform, or
log-uniform with ``log``; integer parameters draw integers, both ends included). Three designs:

- ``grid``: every combination (a range needs ``steps`` points, equally spaced, or log-spaced with ``log``);
- ``random``: ``samples`` independent draws;
- ``lhs``: a Latin hypercube of ``samples`` points (each dimension's [0, 1) cut into ``samples`` strata, one
  point per stratum, the strata's order shuffled per dimension; McKay, Beckman & Conover 1979). Six lines of
  numpy, so no library is pulled in for it.

Draws come from ``numpy.random.default_rng(seed)`` in a fixed order (dimension by dimension), so a design is a
pure function of its description: a resumed sweep, a worker on another host and a rerun get the same points.
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from .variation import Key

DESIGNS = ('grid', 'random', 'lhs')


@dataclass(frozen=True)
class Dimension:
    """One varied key and the values it may take."""

    key: Key
    values: tuple = ()                      # a discrete set …
    low: float | None = None                # … or a range
    high: float | None = None
    steps: int = 0                          # grid points over the range
    log: bool = False
    scale: bool = False                     # the values multiply the base value
    integer: bool = False                   # the parameter is an integer (draw integers)

    def grid(self) -> list:
        if self.values:
            return list(self.values)
        if self.steps < 1:
            raise ValueError(f'{self.key.text}: a grid over a range needs steps ≥ 1')
        if self.steps == 1:
            return [self._cast(self.low)]
        u = np.linspace(0.0, 1.0, self.steps)
        return [self._at(float(v)) for v in u]

    def at(self, u: float) -> Any:
        """The value at quantile ``u`` ∈ [0, 1) of this dimension (values: equally likely)."""
        if self.values:
            return self.values[min(int(u * len(self.values)), len(self.values) - 1)]
        return self._at(u)

    def _at(self, u: float) -> Any:
        lo, hi = self.low, self.high
        if self.integer:
            return int(min(math.floor(lo + u * (hi - lo + 1)), hi))
        if self.log:
            return float(math.exp(math.log(lo) + u * (math.log(hi) - math.log(lo))))
        return float(lo + u * (hi - lo))

    def _cast(self, v: float) -> Any:
        return int(v) if self.integer else float(v)


def points(design: str, dims: Sequence[Dimension], samples: int, seed: int) -> list[tuple]:
    """The design's points: one tuple of values (in the order of ``dims``) per run."""
    if design == 'grid':
        return list(itertools.product(*(d.grid() for d in dims)))
    rng = np.random.default_rng(seed)
    if design == 'random':
        u = np.column_stack([rng.random(samples) for _ in dims]) if dims else np.zeros((samples, 0))
    elif design == 'lhs':
        u = np.column_stack([(rng.permutation(samples) + rng.random(samples)) / samples for _ in dims]) \
            if dims else np.zeros((samples, 0))
    else:
        raise ValueError(f'design must be one of {DESIGNS}, got {design!r}')
    return [tuple(d.at(float(x)) for d, x in zip(dims, row)) for row in u]
