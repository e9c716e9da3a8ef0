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

"""Designs of experiments: a Latin hypercube has one point per stratum in every dimension, grids are complete,
and a design is a pure function of its description (the same seed gives the same points)."""
import pytest

from parasync_tune.design import Dimension, points
from parasync_tune.variation import parse_key


def dims() -> list[Dimension]:
    return [Dimension(parse_key('plant.viscous'), low=0.5, high=2.0, log=True, steps=3),
            Dimension(parse_key('plant.command_delay'), values=(1, 2)),
            Dimension(parse_key('plant.seed'), low=1, high=6, integer=True, steps=6)]


def test_lhs_fills_every_stratum_once():
    n = 16
    pts = points('lhs', [Dimension(parse_key('plant.viscous'), low=0.0, high=1.0)], n, seed=11)
    assert sorted(int(p[0] * n) for p in pts) == list(range(n))
    assert pts == points('lhs', [Dimension(parse_key('plant.viscous'), low=0.0, high=1.0)], n, seed=11)
    assert pts != points('lhs', [Dimension(parse_key('plant.viscous'), low=0.0, high=1.0)], n, seed=12)


def test_grid_is_every_combination_log_spaced_and_integer():
    pts = points('grid', dims(), 0, seed=0)
    assert len(pts) == 3 * 2 * 6
    assert sorted({p[0] for p in pts}) == pytest.approx([0.5, 1.0, 2.0], rel=1e-15)
    assert {p[2] for p in pts} == {1, 2, 3, 4, 5, 6} and all(isinstance(p[2], int) for p in pts)


def test_random_draws_stay_in_range_and_unknown_designs_are_refused():
    pts = points('random', dims(), 200, seed=3)
    assert all(0.5 <= v <= 2.0 and d in (1, 2) and 1 <= s <= 6 for v, d, s in pts)
    with pytest.raises(ValueError, match='design must be one of'):
        points('sobol', dims(), 4, seed=0)
