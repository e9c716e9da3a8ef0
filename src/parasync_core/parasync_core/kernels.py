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

"""One source, two runners: the per-tick equations as plain float code that CPython runs and numba compiles.

Every per-tick function of ParaSync (kinematics, dynamics, RK4, friction, amplifier, encoder, cabinet checks,
DAC, every control-law part, TDE) is written once, as plain arithmetic on floats, tuples and 1-D float64 buffers,
and marked ``@kernel``. Two engines run the very same source:

``numpy``  CPython runs the functions as they are (the reference path; the name is historical);
``numba``  numba compiles them (``njit``, no fastmath, ``cache=True``).

Both give the same numbers bit for bit on any CPU, by construction: no BLAS, LAPACK or ufunc call on the per-tick
path, numba contracts no multiply-add without fastmath, and no C-library function whose result depends on the
CPU: ``sin``, ``cos``, ``tanh``, ``asin``, ``atan2`` are :mod:`parasync_core.elementary`'s, built from exactly
rounded operations only (``../shared/notes/one-source-exactness.md``). The traps that are left are avoided by
rule and by the helpers below: no ``**`` (CPython calls libm ``pow``, numba multiplies; write ``a * a``), no
``math.sin`` and kin (the C library's, chosen per CPU), no ``min``/``max`` on values that may be NaN
(:func:`clip`), no math-domain exceptions (:func:`sqrt` gives NaN where CPython's ``math`` would raise; so do the
elementary functions), no division by a value that may be zero (:func:`quotient`).

**Slots.** Generic code (the servo tick, RK4, the controller's step) calls what a platform or a law supplies
through *slots*: stubs marked ``@slot`` (:mod:`parasync_core.sim.slots`) that document the signature. :func:`bind`
copies the generic functions that reach a slot with the slot names resolved to the implementations given, so the
same generic source serves every platform and law, in CPython and compiled (numba links the callees in). numba
caches each binding under a name that carries a hash of every source involved, so an edit anywhere recompiles.
"""
from __future__ import annotations

import hashlib
import math
import types
from collections.abc import Callable

NAN = math.nan
INF = math.inf
ENGINES = ('numpy', 'numba')

_KERNEL = '__parasync_kernel__'
_SLOT = '__parasync_slot__'


def kernel(fn: Callable) -> Callable:
    """Mark ``fn`` as per-tick code that both engines run (returns ``fn`` unchanged)."""
    setattr(fn, _KERNEL, True)
    return fn


def slot(fn: Callable) -> Callable:
    """Mark ``fn`` as a slot stub: generic code calls it, :func:`bind` replaces it by an implementation."""
    setattr(fn, _KERNEL, True)
    setattr(fn, _SLOT, True)
    return fn


def is_kernel(obj: object) -> bool:
    return isinstance(obj, types.FunctionType) and getattr(obj, _KERNEL, False)


def is_slot(obj: object) -> bool:
    return isinstance(obj, types.FunctionType) and getattr(obj, _SLOT, False)


# --- scalar helpers: identical results in CPython and numba, NaN instead of exceptions ------------------------

@kernel
def clip(x: float, lo: float, hi: float) -> float:
    """x limited to [lo, hi]; NaN stays NaN (as np.clip)."""
    if x < lo:
        return lo
    if x > hi:
        return hi
    return x


@kernel
def rint(x: float) -> float:
    """Round half to even (as np.rint, the sign of zero included): |x| < 2⁵² is rounded by adding and removing
    2⁵², where the spacing of doubles is 1; larger magnitudes are integers already; NaN and ±inf pass through."""
    a = abs(x)
    if a < 4503599627370496.0:
        return math.copysign((a + 4503599627370496.0) - 4503599627370496.0, x)
    return x


@kernel
def sqrt(x: float) -> float:
    """√x, NaN for x < 0 or NaN (CPython's math.sqrt raises there)."""
    if x >= 0.0:
        return math.sqrt(x)
    return NAN


@kernel
def quotient(a: float, b: float) -> float:
    """a / b with IEEE semantics also for b = 0 (±inf, or NaN for 0/0 and NaN/0), where CPython would raise."""
    if b != 0.0:
        return a / b
    if a != a or a == 0.0:
        return NAN
    return math.copysign(INF, a) * math.copysign(1.0, b)


@kernel
def all_finite(v) -> bool:
    """Every element of the buffer ``v`` is finite."""
    for i in range(len(v)):
        if not math.isfinite(v[i]):
            return False
    return True


# --- binding generic code to slots -------------------------------------------------------------------------

def _kernel_globals(fn: types.FunctionType) -> dict[str, types.FunctionType]:
    """The kernels and slots ``fn`` refers to by global name."""
    out = {}
    for name in fn.__code__.co_names:
        value = fn.__globals__.get(name)
        if is_kernel(value):
            out[name] = value
    return out


def _closure(roots: list[types.FunctionType], impl: dict[str, types.FunctionType]
             ) -> tuple[list[types.FunctionType], set[types.FunctionType]]:
    """Every kernel reachable from ``roots`` (slots resolved through ``impl``), and the subset that reaches a slot."""
    seen: list[types.FunctionType] = []
    stack = list(roots)
    while stack:
        fn = stack.pop()
        if fn in seen:
            continue
        seen.append(fn)
        for value in _kernel_globals(fn).values():
            stack.append(impl[value.__name__] if is_slot(value) else value)
    reaches = {fn for fn in seen if any(is_slot(v) for v in _kernel_globals(fn).values())}
    changed = True
    while changed:
        changed = False
        for fn in seen:
            if fn not in reaches and any(
                    (impl[v.__name__] if is_slot(v) else v) in reaches for v in _kernel_globals(fn).values()):
                reaches.add(fn)
                changed = True
    return seen, reaches


def source_hash(functions: list[types.FunctionType], salt: str = '') -> str:
    """A digest of ``functions`` — module, name, bytecode, constants, names, defaults, and the values of the plain
    constants they read from their module — and ``salt``: the cache key of a binding (any edit that changes what
    numba would compile changes it; hashing the bytecode, not the text, costs nothing at a node's start-up)."""
    h = hashlib.sha1(salt.encode())
    for fn in sorted(functions, key=lambda f: (f.__module__, f.__qualname__)):
        h.update(f'{fn.__module__}.{fn.__qualname__}{fn.__defaults__!r}\n'.encode())
        _code_digest(fn.__code__, h)
        for name in fn.__code__.co_names:
            value = fn.__globals__.get(name)
            if isinstance(value, (bool, int, float, str)):
                h.update(f'{name}={value!r}\n'.encode())
    return h.hexdigest()[:16]


def _code_digest(code: types.CodeType, h) -> None:
    h.update(code.co_code)
    h.update(repr((code.co_names, code.co_varnames, code.co_freevars, code.co_cellvars)).encode())
    for c in code.co_consts:
        if isinstance(c, types.CodeType):
            _code_digest(c, h)
        else:
            h.update(repr(c).encode())


def bind(entries: dict[str, Callable], impl: dict[str, Callable], tag: str, salt: str = '') -> dict[str, Callable]:
    """Copies of the ``entries`` (and of every kernel between them and a slot) in which each slot named in ``impl``
    is the function given there. Other kernels are shared, not copied. The copies' qualified names carry ``tag``
    and the source hash, so numba caches each binding apart and recompiles after any edit: numba keys its cache
    by a function's file, name and the file's time stamp only, so an entry under its own name would keep
    running the old code of a callee edited in another file.

    Returns {name: function} for the entries, plus ``'__all__'``: every kernel the binding runs (for the engine).
    """
    missing = {v.__name__ for f in entries.values() for v in _walk_slots(f, impl)} - set(impl)
    if missing:
        raise ValueError(f'no implementation for the slot(s) {sorted(missing)}')
    roots = list(entries.values()) + list(impl.values())
    seen, reaches = _closure(roots, impl)
    digest = source_hash(seen, salt)
    spaces: dict[int, dict] = {}          # one globals dict per original module namespace
    copies: dict[types.FunctionType, types.FunctionType] = {}
    for fn in seen:
        if fn in reaches or fn in entries.values():
            g = spaces.setdefault(id(fn.__globals__), dict(fn.__globals__))
            c = types.FunctionType(fn.__code__, g, fn.__name__, fn.__defaults__)
            c.__qualname__ = f'{fn.__qualname__}__{tag}_{digest}'
            c.__module__ = fn.__module__
            c.__doc__ = fn.__doc__
            setattr(c, _KERNEL, True)
            copies[fn] = c
    for g in spaces.values():             # inside a copy, slots and copied kernels resolve to the copies
        for name, value in list(g.items()):
            if is_slot(value):
                g[name] = copies.get(impl[value.__name__], impl[value.__name__])
            elif is_kernel(value) and value in copies:
                g[name] = copies[value]
    out = {name: copies.get(fn, fn) for name, fn in entries.items()}
    out['__all__'] = [copies.get(fn, fn) for fn in seen]
    return out


def _walk_slots(fn: types.FunctionType, impl: dict) -> list[types.FunctionType]:
    """The slots reachable from ``fn`` (stopping at slots that have no implementation)."""
    found, seen, stack = [], set(), [fn]
    while stack:
        f = stack.pop()
        if f in seen:
            continue
        seen.add(f)
        for v in _kernel_globals(f).values():
            if is_slot(v):
                found.append(v)
                if v.__name__ in impl:
                    stack.append(impl[v.__name__])
            else:
                stack.append(v)
    return found


# --- the engines -----------------------------------------------------------------------------------------

_JITTED: set[types.FunctionType] = set()
#: numba options of every kernel: IEEE division (a zero divisor gives ±inf/NaN, as in CPython with the guards
#: above, instead of a raised exception), and no reference counting — kernels allocate nothing (they write into
#: the buffers and structs they are given), so the atomic reference counts numba would otherwise keep on every
#: array view are pure cost.
OPTIONS = {'error_model': 'numpy', '_nrt': False}


_BUILT: dict = {}


def build(engine: str, entries: dict[str, Callable], impl: dict[str, Callable], tag: str) -> dict[str, Callable]:
    """The ``entries`` bound to ``impl`` (:func:`bind`) and ready to run with ``engine``: plain functions for
    ``'numpy'``, compiled ones for ``'numba'`` (compiled on first call or loaded from numba's cache). Built once
    per process for the same entries, implementations and engine."""
    if engine not in ENGINES:
        raise ValueError(f'engine must be one of {ENGINES}, got {engine!r}')
    key = (engine, tag, tuple(entries.items()), tuple(sorted(impl.items())))
    if key not in _BUILT:
        _BUILT[key] = _build(engine, entries, impl, tag)
    return _BUILT[key]


def _build(engine: str, entries: dict[str, Callable], impl: dict[str, Callable], tag: str) -> dict[str, Callable]:
    bound = bind(entries, impl, tag, repr(sorted(OPTIONS.items())))
    every = bound.pop('__all__')
    if engine == 'numpy':
        return bound
    import numba
    from numba.extending import register_jitable
    entry_fns = set(bound.values())
    for fn in every:
        if fn not in entry_fns and fn not in _JITTED:
            register_jitable(**OPTIONS)(fn)
            _JITTED.add(fn)
    jit = numba.njit(cache=True, nogil=True, **OPTIONS)
    out = {}
    for name, fn in bound.items():
        if fn not in _JITTED:         # an entry may also be called by another entry: make it callable from both
            register_jitable(**OPTIONS)(fn)
            _JITTED.add(fn)
        out[name] = jit(fn)
    return out
