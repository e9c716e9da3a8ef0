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

"""Feedback laws acting on shaped errors (the feedback parts of the laws); outputs in command units."""
from __future__ import annotations

import numpy as np

from ..kernels import kernel
from ..structs import Struct


def pd_gains(kp, kd) -> Struct:
    """K_p [command unit per m or rad], K_d [command unit per m/s or rad/s]."""
    return Struct('PD', kp=np.asarray(kp, dtype=float), kd=np.asarray(kd, dtype=float))


def sync_gains(lambda_v, lambda_p, D) -> Struct:
    """Λv [command unit per m/s or rad/s], Λp [command unit per m or rad], D [1/s]."""
    return Struct('Sync', lambda_v=np.asarray(lambda_v, dtype=float), lambda_p=np.asarray(lambda_p, dtype=float),
                  D=np.asarray(D, dtype=float))


@kernel
def pd(g, cs, u) -> None:
    """u = K_p E + K_d Ė — APD–DC's k_p e + k_v ė (000 eq. 38), PD and SPD (001 eq. 17)."""
    for i in range(len(u)):
        u[i] = g.kp[i] * cs.E[i] + g.kd[i] * cs.Ed[i]


@kernel
def sync(g, cs, u) -> None:
    """u = Λv n + Λp c with n = ė_c + D e_c — the feedback part of SC–DC (000 eq. 24–25).

    Expanded, Λv D is the stiffness on the coupling error and Λv the damping: with the eq. 40 gains,
    Λv D = 3.0e4 N/m against APD–DC's k_p = Λp = 8.0e3 N/m (eq. 41), so part of SC–DC's advantage in the
    paper's comparison is stiffness, not synchronization.
    """
    for i in range(len(u)):
        u[i] = g.lambda_v[i] * (cs.Ed[i] + g.D[i] * cs.E[i]) + g.lambda_p[i] * cs.c[i]
