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

"""Elementary functions in plain float arithmetic: the same bits on every IEEE-754 machine, in both engines.

``math.sin`` and its kin are the C library's, and the C library picks an implementation per CPU: glibc on x86-64
runs FMA variants of ``sin``, ``cos``, ``tanh``, ``asin``, ``atan`` (and more) where the CPU has FMA and AVX2, and
their last bits differ from the plain ones in a fraction of arguments (masking the features with
``GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA`` changes the default experiment's commands from tick 708 on). With
a 100 nm encoder and an open-loop mode that amplifies a last-bit difference, a run would then depend on the CPU.

So the per-tick path uses these instead: the algorithms of fdlibm (Sun Microsystems, 1993, freely
distributable; as carried by musl ``src/math``), the library Java's ``StrictMath`` specifies for exactly this
purpose, written with basic operations only (``+ − × ÷``, ``sqrt``, ``frexp``, ``ldexp``, ``copysign``: each
exactly rounded or exact in IEEE-754, and neither CPython nor numba without fastmath contracts a multiply-add).
fdlibm's bit manipulations are replaced by their exact float equivalents (a high-word threshold by the first
double above or below it, clearing the low word by truncating the significand to 21 bits). The errors are
fdlibm's: below one unit in the last place, up to 2 for ``tanh`` on [0.1, 0.26] and for ``atan2``
(``test/test_elementary.py`` measures them against 120-bit values).

Where ``math`` would raise, these return NaN (the kernels' rule): ±inf or NaN to ``sin``/``cos``, |x| > 1 to
``asin``. ``sin``/``cos`` reduce the argument by fdlibm's three-part π/2 (exact to 151 bits), valid for
|x| < 2²⁰·π/2 ≈ 1.6·10⁶ rad; beyond it they return NaN rather than a value of unknown accuracy (no angle or
phase of a run comes near).
"""
from __future__ import annotations

import math
import struct

from .kernels import INF, NAN, kernel


def _high_word(h: int) -> float:
    """The double whose high 32 bits are ``h`` and low 32 bits zero (fdlibm compares high words)."""
    return struct.unpack('<d', struct.pack('<Q', h << 32))[0]


def _after_high_word(h: int) -> float:
    """The smallest double whose high word exceeds ``h``: ``hx > h`` ⇔ ``|x|`` ≥ this double."""
    return _high_word(h + 1)


# --- sin, cos: argument reduction and the kernels on [−π/4, π/4] ---------------------------------------------

PIO4_MAX = _after_high_word(0x3fe921fb)         # |x| below this: no reduction (fdlibm: ix <= 0x3fe921fb)
REDUCE_MAX = _high_word(0x413921fb)             # 2²⁰·π/2: the three-part reduction is exact below
SIN_TINY = _high_word(0x3e500000)               # 2⁻²⁶: sin x = x below
COS_TINY = _high_word(0x3e46a09e)               # 2⁻²⁷·√2: cos x = 1 below
TOINT = 1.5 / 2.220446049250313e-16             # 1.5·2⁵²: adding and removing it rounds to an integer
INVPIO2 = 6.36619772367581382433e-01            # 2/π
PIO4 = 7.85398163397448278999e-01
PIO2_1 = 1.57079632673412561417e+00             # first 33 bits of π/2
PIO2_1T = 6.07710050650619224932e-11            # π/2 − PIO2_1
PIO2_2 = 6.07710050630396597660e-11             # second 33 bits of π/2
PIO2_2T = 2.02226624879595063154e-21            # π/2 − (PIO2_1 + PIO2_2)
PIO2_3 = 2.02226624871116645580e-21             # third 33 bits of π/2
PIO2_3T = 8.47842766036889956997e-32            # π/2 − (PIO2_1 + PIO2_2 + PIO2_3)
S1, S2, S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
S4, S5, S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
C1, C2, C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
C4, C5, C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11


@kernel
def sin_kernel(x: float, y: float) -> float:
    """sin(x + y) for |x| ≤ π/4, y the tail of the reduced argument (fdlibm ``__kernel_sin``, iy = 1)."""
    z = x * x
    w = z * z
    r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6)
    v = z * x
    return x - ((z * (0.5 * y - v * r) - y) - v * S1)


@kernel
def cos_kernel(x: float, y: float) -> float:
    """cos(x + y) for |x| ≤ π/4 (fdlibm ``__kernel_cos`` in FreeBSD's form without bit tricks)."""
    z = x * x
    w = z * z
    r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6))
    hz = 0.5 * z
    w = 1.0 - hz
    return w + (((1.0 - w) - hz) + (z * r - x * y))


@kernel
def reduce_step(r: float, fn: float, part: float, tail: float) -> tuple[float, float, float]:
    """One more round of the reduction: (r, w, y0) with ``part``/``tail`` the next bits of π/2."""
    t = r
    w = fn * part
    r = t - w
    w = fn * tail - ((t - r) - w)
    return r, w, r - w


@kernel
def exponent(v: float) -> int:
    """The binary exponent of ``v`` (frexp's; below every normal's for 0, as fdlibm's biased exponent 0 is)."""
    if v == 0.0:
        return -1100
    return math.frexp(v)[1]


@kernel
def rem_pio2(x: float) -> tuple[float, float, float]:
    """(n, y0, y1): x = n·π/2 + y0 + y1 with |y0 + y1| ≤ π/4, for |x| < 2²⁰·π/2 (fdlibm ``__rem_pio2``,
    medium case; the rounds stop when no cancellation is left, judged by the exponents as fdlibm does)."""
    fn = (x * INVPIO2 + TOINT) - TOINT
    r = x - fn * PIO2_1
    w = fn * PIO2_1T
    if r - w < -PIO4:
        fn = fn - 1.0
        r = x - fn * PIO2_1
        w = fn * PIO2_1T
    elif r - w > PIO4:
        fn = fn + 1.0
        r = x - fn * PIO2_1
        w = fn * PIO2_1T
    y0 = r - w
    ex = exponent(x)
    if ex - exponent(y0) > 16:
        r, w, y0 = reduce_step(r, fn, PIO2_2, PIO2_2T)
        if ex - exponent(y0) > 49:
            r, w, y0 = reduce_step(r, fn, PIO2_3, PIO2_3T)
    return fn, y0, (r - y0) - w


@kernel
def quadrant(fn: float) -> int:
    """n mod 4 for the integer-valued ``fn`` of :func:`rem_pio2` (|fn| < 2²⁰)."""
    return int(fn - 4.0 * math.floor(fn * 0.25))


@kernel
def reduced(x: float, shift: int) -> float:
    """sin x (``shift`` 0) or cos x = sin(x + π/2) (``shift`` 1) for π/4 ≤ |x| < 2²⁰·π/2: the kernel of the
    reduced argument that x's quadrant (plus the shift) selects."""
    fn, y0, y1 = rem_pio2(x)
    n = (quadrant(fn) + shift) & 3
    if n == 0:
        return sin_kernel(y0, y1)
    if n == 1:
        return cos_kernel(y0, y1)
    if n == 2:
        return -sin_kernel(y0, y1)
    return -cos_kernel(y0, y1)


@kernel
def sin(x: float) -> float:
    """sin x; NaN for ±inf, NaN and |x| ≥ 2²⁰·π/2."""
    a = abs(x)
    if a < PIO4_MAX:
        if a < SIN_TINY:
            return x
        z = x * x
        w = z * z
        r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6)
        return x + z * x * (S1 + z * r)
    if not a < REDUCE_MAX:
        return NAN
    return reduced(x, 0)


@kernel
def cos(x: float) -> float:
    """cos x; NaN for ±inf, NaN and |x| ≥ 2²⁰·π/2."""
    a = abs(x)
    if a < PIO4_MAX:
        if a < COS_TINY:
            return 1.0
        return cos_kernel(x, 0.0)
    if not a < REDUCE_MAX:
        return NAN
    return reduced(x, 1)


# --- tanh through expm1 --------------------------------------------------------------------------------------

LN2_HI = 6.93147180369123816490e-01
LN2_LO = 1.90821492927058770002e-10
INVLN2 = 1.44269504088896338700e+00
Q1, Q2, Q3 = -3.33333333333331316428e-02, 1.58730158725481460165e-03, -7.93650757867487942473e-05
Q4, Q5 = 4.00821782732936239552e-06, -2.01099218183624371326e-07
EXPM1_HALF_LN2 = _after_high_word(0x3fd62e42)   # |x| ≥ this: reduce by k·ln 2 (fdlibm: hx > 0x3fd62e42)
EXPM1_1_5_LN2 = _high_word(0x3ff0a2b2)          # |x| < this: k = ±1
EXPM1_TINY = _high_word(0x3c900000)             # 2⁻⁵⁴: expm1 x = x below
EXPM1_HUGE = _high_word(0x4043687a)             # 56·ln 2: eˣ − 1 = −1 below −this
EXP_OVERFLOW = 7.09782712893383973096e+02       # ln(DBL_MAX)
TWO_1023 = 8.98846567431158e307                 # 2¹⁰²³
TANH_HUGE = 22.0                                # tanh x rounds to ±1 from here on (glibc returns ±1 too)
TANH_LARGE = _after_high_word(0x3fe193ea)       # ≈ log(3)/2
TANH_MEDIUM = _after_high_word(0x3fd058ae)      # ≈ log(5/3)/2
TANH_TINY = _high_word(0x00100000)              # smallest normal: tanh x = x below


@kernel
def expm1(x: float) -> float:
    """eˣ − 1 (fdlibm ``expm1``); +inf above ln(DBL_MAX), −1 below −56·ln 2, NaN stays NaN."""
    a = abs(x)
    if not a < EXPM1_HUGE:
        if a != a:
            return x
        if x < 0.0:
            return -1.0
        if x > EXP_OVERFLOW:
            return INF
    if a < EXPM1_HALF_LN2:
        if a < EXPM1_TINY:
            return x
        k = 0
        c = 0.0
    else:
        if a < EXPM1_1_5_LN2:
            if x > 0.0:
                hi, lo, k = x - LN2_HI, LN2_LO, 1
            else:
                hi, lo, k = x + LN2_HI, -LN2_LO, -1
        else:
            k = int(INVLN2 * x + (0.5 if x > 0.0 else -0.5))
            t = float(k)
            hi = x - t * LN2_HI
            lo = t * LN2_LO
        x = hi - lo
        c = (hi - x) - lo
    hfx = 0.5 * x
    hxs = x * hfx
    r1 = 1.0 + hxs * (Q1 + hxs * (Q2 + hxs * (Q3 + hxs * (Q4 + hxs * Q5))))
    t = 3.0 - r1 * hfx
    e = hxs * ((r1 - t) / (6.0 - x * t))
    if k == 0:
        return x - (x * e - hxs)
    e = x * (e - c) - c
    e = e - hxs
    if k == -1:
        return 0.5 * (x - e) - 0.5
    if k == 1:
        if x < -0.25:
            return -2.0 * (e - (x + 0.5))
        return 1.0 + 2.0 * (x - e)
    if k == 1024:
        return (x - e + 1.0) * 2.0 * TWO_1023 - 1.0
    twopk = math.ldexp(1.0, k)
    if k < 0 or k > 56:
        return (x - e + 1.0) * twopk - 1.0
    if k < 20:
        return (x - e + (1.0 - math.ldexp(1.0, -k))) * twopk
    return (x - (e + math.ldexp(1.0, -k)) + 1.0) * twopk


@kernel
def tanh(x: float) -> float:
    """tanh x (fdlibm ``tanh``); ±1 for |x| ≥ 22 without further work: the smooth sign of Coulomb friction
    saturates on most ticks. NaN stays NaN."""
    a = abs(x)
    if a >= TANH_HUGE:
        return math.copysign(1.0, x)
    if a >= TANH_LARGE:
        t = 1.0 - 2.0 / (expm1(2.0 * a) + 2.0)
    elif a >= TANH_MEDIUM:
        t = expm1(2.0 * a)
        t = t / (t + 2.0)
    elif a >= TANH_TINY:
        t = expm1(-2.0 * a)
        t = -t / (t + 2.0)
    else:
        t = a                                    # also NaN
    return math.copysign(t, x)


# --- asin ----------------------------------------------------------------------------------------------------

PIO2_HI = 1.57079632679489655800e+00
PIO2_LO = 6.12323399573676603587e-17
PS0, PS1, PS2 = 1.66666666666666657415e-01, -3.25565818622400915405e-01, 2.01212532134862925881e-01
PS3, PS4, PS5 = -4.00555345006794114027e-02, 7.91534994289814532176e-04, 3.47933107596021167570e-05
QS1, QS2 = -2.40339491173441421878e+00, 2.02094576023350569471e+00
QS3, QS4 = -6.88283971605453293030e-01, 7.70381505559019352791e-02
ASIN_TINY = _high_word(0x3e500000)              # 2⁻²⁶: asin x = x below
ASIN_NEAR_ONE = _high_word(0x3fef3333)          # ≈ 0.975


@kernel
def asin_ratio(z: float) -> float:
    """fdlibm's rational approximation R(z) of (asin √z − √z)/√z³."""
    p = z * (PS0 + z * (PS1 + z * (PS2 + z * (PS3 + z * (PS4 + z * PS5)))))
    q = 1.0 + z * (QS1 + z * (QS2 + z * (QS3 + z * QS4)))
    return p / q


@kernel
def high_part(s: float) -> float:
    """``s`` with its significand truncated to 21 bits (fdlibm's SET_LOW_WORD(s, 0)); s > 0 normal."""
    m, e = math.frexp(s)
    return math.ldexp(float(math.floor(math.ldexp(m, 21))), e - 21)


@kernel
def asin(x: float) -> float:
    """arcsin x (fdlibm ``asin``); NaN for |x| > 1 or NaN."""
    a = abs(x)
    if not a < 1.0:
        if a == 1.0:
            return x * PIO2_HI
        return NAN
    if a < 0.5:
        if a < ASIN_TINY:
            return x
        return x + x * asin_ratio(x * x)
    z = (1.0 - a) * 0.5
    s = math.sqrt(z)
    r = asin_ratio(z)
    if a >= ASIN_NEAR_ONE:
        y = PIO2_HI - (2.0 * (s + s * r) - PIO2_LO)
    else:
        f = high_part(s)
        c = (z - f * f) / (s + f)
        y = 0.5 * PIO2_HI - (2.0 * s * r - (PIO2_LO - 2.0 * c) - (0.5 * PIO2_HI - 2.0 * f))
    return math.copysign(y, x)


# --- atan, atan2 ---------------------------------------------------------------------------------------------

ATAN_HI0, ATAN_HI1 = 4.63647609000806093515e-01, 7.85398163397448278999e-01
ATAN_HI2, ATAN_HI3 = 9.82793723247329054082e-01, 1.57079632679489655800e+00
ATAN_LO0, ATAN_LO1 = 2.26987774529616870924e-17, 3.06161699786838301793e-17
ATAN_LO2, ATAN_LO3 = 1.39033110312309984516e-17, 6.12323399573676603587e-17
AT0, AT1, AT2 = 3.33333333333329318027e-01, -1.99999999998764832476e-01, 1.42857142725034663711e-01
AT3, AT4, AT5 = -1.11111104054623557880e-01, 9.09088713343650656196e-02, -7.69187620504482999495e-02
AT6, AT7, AT8 = 6.66107313738753120669e-02, -5.83357013379057348645e-02, 4.97687799461593236017e-02
AT9, AT10 = -3.65315727442169155270e-02, 1.62858201153657823623e-02
ATAN_HUGE = _high_word(0x44100000)              # 2⁶⁶: atan x = ±π/2 from here on
ATAN_TINY = _high_word(0x3e400000)              # 2⁻²⁷: atan x = x below
PI = 3.1415926535897931160e+00
PI_LO = 1.2246467991473531772e-16


@kernel
def atan_series(x: float) -> float:
    """x·(s1 + s2): fdlibm's odd/even split of Σ aTᵢ x²⁽ⁱ⁺¹⁾ for the reduced argument."""
    z = x * x
    w = z * z
    s1 = z * (AT0 + w * (AT2 + w * (AT4 + w * (AT6 + w * (AT8 + w * AT10)))))
    s2 = w * (AT1 + w * (AT3 + w * (AT5 + w * (AT7 + w * AT9))))
    return x * (s1 + s2)


@kernel
def atan(x: float) -> float:
    """arctan x (fdlibm ``atan``); NaN stays NaN."""
    a = abs(x)
    if not a < ATAN_HUGE:
        if a != a:
            return x
        return math.copysign(ATAN_HI3, x)
    if a < 0.4375:
        if a < ATAN_TINY:
            return x
        return x - atan_series(x)
    if a < 1.1875:
        if a < 0.6875:
            t = (2.0 * a - 1.0) / (2.0 + a)
            z = ATAN_HI0 - (atan_series(t) - ATAN_LO0 - t)
        else:
            t = (a - 1.0) / (a + 1.0)
            z = ATAN_HI1 - (atan_series(t) - ATAN_LO1 - t)
    elif a < 2.4375:
        t = (a - 1.5) / (1.0 + 1.5 * a)
        z = ATAN_HI2 - (atan_series(t) - ATAN_LO2 - t)
    else:
        t = -1.0 / a
        z = ATAN_HI3 - (atan_series(t) - ATAN_LO3 - t)
    return math.copysign(z, x)


@kernel
def atan2(y: float, x: float) -> float:
    """The angle of (x, y) in (−π, π] (fdlibm ``atan2``: signed zeros and infinities as C99 Annex F); NaN if
    either is NaN."""
    if x != x or y != y:
        return NAN
    if x == 1.0:
        return atan(y)
    y_neg = math.copysign(1.0, y) < 0.0
    x_neg = math.copysign(1.0, x) < 0.0
    if y == 0.0:
        if not x_neg:
            return y
        return -PI if y_neg else PI
    if x == 0.0:
        return -0.5 * PI if y_neg else 0.5 * PI
    if math.isinf(x):
        if math.isinf(y):
            z = 0.25 * PI if not x_neg else 0.75 * PI
        else:
            z = 0.0 if not x_neg else PI
        return -z if y_neg else z
    if math.isinf(y):
        return -0.5 * PI if y_neg else 0.5 * PI
    z = atan(abs(y / x))
    if x_neg:
        z = PI - (z - PI_LO)
    return -z if y_neg else z
