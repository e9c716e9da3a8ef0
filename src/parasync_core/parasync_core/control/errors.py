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

"""Error shaping for n joints in adjacent ring order (the shaper parts of the laws).

tracking        e = q_d − q                                   (000 eq. 15, 001 eq. 18)
synchronization e_s,i = e_i − e_(i+1 mod n)                   (000 eq. 18, 001 eq. 11–12)
deviation       c_i = e_s,i − e_s,(i−1 mod n)                 (000 eq. 21; for n = 3, c = (2e1−e2−e3, …))
cross-coupled   E = (I + βT) e,  Ė = (I + βT) ė               (001 eq. 13–15: E_i = e_i + β_i e_s,i)
coupling        e_c = e + B ∫c dt,  ė_c = ė + B c             (000 eq. 20–23)

Each shaper is a kernel with the signature of the ``shape`` slot (:mod:`parasync_core.sim.slots`), its gains a
struct of per-joint arrays. The vectorized :func:`synchronization_error` is for whole arrays (metrics).
"""
from __future__ import annotations

import numpy as np

from ..kernels import kernel
from ..structs import Struct


def synchronization_error(e: np.ndarray) -> np.ndarray:
    """e_s,i = e_i − e_(i+1 mod n) along the last axis of an array of errors (000 eq. 18, 001 eq. 11)."""
    return e - np.roll(e, -1, axis=-1)


@kernel
def sync_error(e, i: int) -> float:
    """e_s,i = e_i − e_(i+1 mod n)."""
    return e[i] - e[(i + 1) % len(e)]


@kernel
def deviation(e, i: int) -> float:
    """c_i = e_s,i − e_s,(i−1 mod n) (000 eq. 21)."""
    n = len(e)
    return sync_error(e, i) - sync_error(e, (i + n - 1) % n)


def tracking_gains() -> Struct:
    """No gains."""
    return Struct('Tracking', none=0.0)


def cross_coupled_gains(beta) -> Struct:
    """β_i [1]."""
    return Struct('CrossCoupled', beta=np.asarray(beta, dtype=float))


def coupling_integral_gains(b) -> Struct:
    """b_i of B = diag(b) [1/s]."""
    return Struct('CouplingIntegral', b=np.asarray(b, dtype=float))


@kernel
def tracking(g, cs, dt) -> None:
    """E = e, Ė = ė (independent joints: PD, APD–DC); c is reported for completeness."""
    for i in range(len(cs.e)):
        cs.E[i] = cs.e[i]
        cs.Ed[i] = cs.ed[i]
        cs.c[i] = deviation(cs.e, i)


@kernel
def cross_coupled(g, cs, dt) -> None:
    """E_i = e_i + β_i e_s,i, Ė_i = ė_i + β_i ė_s,i: (I + βT) e with T of 001 eq. 12."""
    for i in range(len(cs.e)):
        cs.E[i] = cs.e[i] + g.beta[i] * sync_error(cs.e, i)
        cs.Ed[i] = cs.ed[i] + g.beta[i] * sync_error(cs.ed, i)
        cs.c[i] = deviation(cs.e, i)


@kernel
def coupling_integral(g, cs, dt) -> None:
    """e_c = e + B ∫c dω, ė_c = ė + B c (000 eq. 20–23). The integral is accumulated by the rectangle rule
    including the current sample, I_k = I_(k−1) + c_k Δt (so on the first tick e_c = e + B c Δt)."""
    for i in range(len(cs.e)):
        cs.c[i] = deviation(cs.e, i)
        cs.integral[i] = cs.integral[i] + cs.c[i] * dt
        cs.E[i] = cs.e[i] + g.b[i] * cs.integral[i]
        cs.Ed[i] = cs.ed[i] + g.b[i] * cs.c[i]
