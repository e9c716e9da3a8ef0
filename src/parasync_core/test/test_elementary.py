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

"""The elementary functions of the per-tick path: within fdlibm's error bounds of the true value (mpmath at 120
bits), the special values of C99 Annex F, and the same bits compiled as in CPython."""
import math

import mpmath
import numpy as np
import pytest

from parasync_core import elementary as el
from parasync_core import kernels

mpmath.mp.prec = 120
RNG = np.random.default_rng(20261217)


def spread(lo: float, hi: float, n: int) -> np.ndarray:
    """``n`` arguments in ±[lo, hi], log-uniform in magnitude, both signs."""
    mag = np.exp(RNG.uniform(np.log(lo), np.log(hi), n))
    return mag * RNG.choice([-1.0, 1.0], n)


def near_multiples(step: float, count: int, n: int) -> np.ndarray:
    """Arguments within a few ulp … 1e-6 of k·step, where the reduction cancels most."""
    k = RNG.integers(-count, count + 1, n).astype(float)
    return k * step + spread(1e-300, 1e-6, n) * (k != 0)


ARGS = {
    'sin': np.concatenate([spread(1e-12, 2e5, 3000), near_multiples(math.pi / 2, 2000, 500)]),
    'cos': np.concatenate([spread(1e-12, 2e5, 3000), near_multiples(math.pi / 2, 2000, 500)]),
    'tanh': np.concatenate([spread(1e-12, 25.0, 3000), RNG.uniform(-1.0, 1.0, 500)]),
    'expm1': np.concatenate([spread(1e-18, 38.0, 3000), RNG.uniform(-1.5, 1.5, 500)]),
    'asin': np.concatenate([RNG.uniform(-1.0, 1.0, 2500), spread(1e-12, 0.5, 500),
                            (1.0 - np.abs(spread(1e-16, 0.05, 500))) * RNG.choice([-1.0, 1.0], 500)]),
    'atan': np.concatenate([spread(1e-12, 1e25, 3000), RNG.uniform(-3.0, 3.0, 500)]),
}
#: fdlibm's bounds: below one ulp, except tanh (up to 2 ulp on [0.1, 0.26], as its comments say) and atan2
BOUND = {'sin': 1.0, 'cos': 1.0, 'tanh': 2.0, 'expm1': 1.0, 'asin': 1.0, 'atan': 1.0, 'atan2': 2.0}
TRUE = {'sin': mpmath.sin, 'cos': mpmath.cos, 'tanh': mpmath.tanh, 'expm1': mpmath.expm1, 'asin': mpmath.asin,
        'atan': mpmath.atan}


def ulp_error(got: float, exact) -> float:
    """|got − exact| in units of the last place of the double nearest to ``exact``."""
    return float(abs(mpmath.mpf(got) - exact) / mpmath.mpf(math.ulp(float(exact))))


@pytest.mark.parametrize('name', sorted(ARGS))
def test_within_fdlibms_bound_of_the_true_value(name):
    fn, true = getattr(el, name), TRUE[name]
    worst = max(ulp_error(fn(x), true(mpmath.mpf(x))) for x in ARGS[name].tolist())
    assert worst < BOUND[name], f'{name}: {worst:.3f} ulp'


def test_atan2_within_fdlibms_bound_in_every_quadrant():
    y, x = spread(1e-8, 1e8, 3000), spread(1e-8, 1e8, 3000)
    worst = max(ulp_error(el.atan2(b, a), mpmath.atan2(mpmath.mpf(b), mpmath.mpf(a)))
                for b, a in zip(y.tolist(), x.tolist()))
    assert worst < BOUND['atan2'], f'atan2: {worst:.3f} ulp'


def test_special_values_as_c99_annex_f_or_nan_where_math_raises():
    inf, nan = math.inf, math.nan
    for fn in (el.sin, el.tanh, el.asin, el.atan, el.expm1):
        assert math.copysign(1.0, fn(-0.0)) == -1.0 and fn(0.0) == 0.0
    assert el.cos(0.0) == el.cos(-0.0) == 1.0
    assert all(math.isnan(f(v)) for f in (el.sin, el.cos) for v in (inf, -inf, nan, 2.0e6))
    assert el.tanh(22.0) == 1.0 and el.tanh(-inf) == -1.0 and math.isnan(el.tanh(nan))
    assert el.asin(1.0) == math.pi / 2 and el.asin(-1.0) == -math.pi / 2
    assert math.isnan(el.asin(1.0000000000000002)) and math.isnan(el.asin(nan))
    assert el.atan(inf) == math.pi / 2 and el.atan(-inf) == -math.pi / 2 and math.isnan(el.atan(nan))
    cases = [(0.0, 1.0), (-0.0, 1.0), (0.0, -1.0), (-0.0, -1.0), (0.0, 0.0), (-0.0, -0.0), (1.0, 0.0),
             (-1.0, -0.0), (inf, inf), (-inf, inf), (inf, -inf), (-inf, -inf), (1.0, inf), (-1.0, inf),
             (1.0, -inf), (-1.0, -inf), (inf, 1.0), (-inf, -1.0), (3.0, 1.0), (1e300, 1e-300), (1e-300, -1e300)]
    for y, x in cases:
        got, want = el.atan2(y, x), math.atan2(y, x)
        assert got == want and math.copysign(1.0, got) == math.copysign(1.0, want), (y, x, got, want)
    assert math.isnan(el.atan2(nan, 1.0)) and math.isnan(el.atan2(1.0, nan))


def test_compiled_gives_the_same_bits_as_cpython():
    names = sorted(ARGS) + ['atan2']
    compiled = kernels.build('numba', {n: getattr(el, n) for n in names}, {}, 'elementary_test')
    specials = [0.0, -0.0, math.inf, -math.inf, math.nan, 1.0, -1.0, 22.0, 5e-324, 1.6e6, 2.0e6]
    for name in sorted(ARGS):
        for x in ARGS[name].tolist() + specials:
            a, b = getattr(el, name)(x), compiled[name](x)
            assert np.float64(a).tobytes() == np.float64(b).tobytes(), (name, x, a, b)
    for y, x in zip(spread(1e-8, 1e8, 2000).tolist() + specials, spread(1e-8, 1e8, 2000).tolist() + specials[::-1]):
        a, b = el.atan2(y, x), compiled['atan2'](y, x)
        assert np.float64(a).tobytes() == np.float64(b).tobytes(), ('atan2', y, x, a, b)
