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

"""Fixed-step integration of the plant over one servo period."""
from __future__ import annotations

from ..kernels import kernel
from .slots import derivative


@kernel
def rk4(ps, p, steps: int, h: float) -> None:
    """ps.y ← ``steps`` classical Runge–Kutta 4 steps of size ``h`` of ẏ = derivative(y) under constant efforts
    (zero-order hold): y + (h/6)(k₁ + 2k₂ + 2k₃ + k₄), k₁ = f(y), k₂ = f(y + h/2 k₁), k₃ = f(y + h/2 k₂),
    k₄ = f(y + h k₃); ``ps.stages`` holds k₁ … k₄ and the stage state."""
    y = ps.y
    m = len(y)
    k1, k2, k3, k4, tmp = ps.stages[0], ps.stages[1], ps.stages[2], ps.stages[3], ps.stages[4]
    for _ in range(steps):
        derivative(ps, p, y, k1)
        for i in range(m):
            tmp[i] = y[i] + 0.5 * h * k1[i]
        derivative(ps, p, tmp, k2)
        for i in range(m):
            tmp[i] = y[i] + 0.5 * h * k2[i]
        derivative(ps, p, tmp, k3)
        for i in range(m):
            tmp[i] = y[i] + h * k3[i]
        derivative(ps, p, tmp, k4)
        for i in range(m):
            y[i] = y[i] + (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
