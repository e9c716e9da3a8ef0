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

"""Small dense linear algebra for the per-tick code, written out (no BLAS/LAPACK: its order of operations depends on
the kernel OpenBLAS picks for the CPU)."""
from __future__ import annotations

from ..kernels import kernel, quotient


@kernel
def solve(A, b, n: int) -> None:
    """b ← A⁻¹ b for the n×n matrix ``A`` (row-major buffer, overwritten): Gaussian elimination with partial
    pivoting, then back substitution. A singular A gives ±inf or NaN, never an exception."""
    for j in range(n):
        p = j
        big = abs(A[j * n + j])
        for i in range(j + 1, n):
            v = abs(A[i * n + j])
            if v > big:
                p = i
                big = v
        if p != j:
            for k in range(j, n):
                t = A[j * n + k]
                A[j * n + k] = A[p * n + k]
                A[p * n + k] = t
            t = b[j]
            b[j] = b[p]
            b[p] = t
        pivot = A[j * n + j]
        for i in range(j + 1, n):
            f = quotient(A[i * n + j], pivot)
            for k in range(j + 1, n):
                A[i * n + k] = A[i * n + k] - f * A[j * n + k]
            b[i] = b[i] - f * b[j]
    for j in range(n - 1, -1, -1):
        s = b[j]
        for k in range(j + 1, n):
            s = s - A[j * n + k] * b[k]
        b[j] = quotient(s, A[j * n + j])


@kernel
def matvec(A, x, n: int, out) -> None:
    """out ← A x for the n×n row-major ``A``, each row summed left to right."""
    for i in range(n):
        s = 0.0
        for k in range(n):
            s = s + A[i * n + k] * x[k]
        out[i] = s


@kernel
def matvec_t(A, x, n: int, out) -> None:
    """out ← Aᵀ x for the n×n row-major ``A``."""
    for i in range(n):
        s = 0.0
        for k in range(n):
            s = s + A[k * n + i] * x[k]
        out[i] = s


@kernel
def solve_sym3(A, b) -> None:
    """b ← A⁻¹ b for a symmetric 3×3 ``A`` (row-major; its upper triangle is read) by the adjugate: a mass
    matrix, positive definite, so no pivoting is needed (about a fifth of :func:`solve`'s time, measured)."""
    a, p, c, d, e, f = A[0], A[1], A[2], A[4], A[5], A[8]
    c00 = d * f - e * e
    c01 = c * e - p * f
    c02 = p * e - c * d
    c11 = a * f - c * c
    c12 = p * c - a * e
    c22 = a * d - p * p
    inv = quotient(1.0, a * c00 + p * c01 + c * c02)
    r0, r1, r2 = b[0], b[1], b[2]
    b[0] = (c00 * r0 + c01 * r1 + c02 * r2) * inv
    b[1] = (c01 * r0 + c11 * r1 + c12 * r2) * inv
    b[2] = (c02 * r0 + c12 * r1 + c22 * r2) * inv
