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

"""C-like structs that both engines share: the parameters and states the per-tick kernels read and write.

A :class:`Struct` is one numpy structured scalar — numba receives it as a Record, a pointer, so passing it to a
kernel costs nothing whatever its size (a NamedTuple of arrays is passed field by field: ≈ 100 words, 100 ns a
call, measured) — and, for CPython, a NamedTuple of views of the very same memory (attribute access on a numpy
record costs ≈ 1 µs). Kernels read ``s.field`` and ``s.field[i]`` in both. Array fields are views into the
struct's memory; scalar fields are for parameters (read-only by convention: a kernel never writes them).
Python calls an entry kernel with :meth:`Struct.handle`; the entry takes ``h[0]`` and hands the struct on.

Sizes are part of a struct's type, so buffers whose size depends on the configuration are given fixed maxima
(:data:`MAX_DELAY`, …): one compiled kernel per platform and law, whatever the configuration.
"""
from __future__ import annotations

from collections import namedtuple
from functools import lru_cache
from typing import Any

import numpy as np

MAX_DELAY = 1000          # ticks of command delay (plant or injected) a delay line holds
MAX_FAULTS = 16           # faults a cabinet can be given


class Struct:
    """A struct of named fields (module doc). Build with ``Struct(name, field=value, …)``: a float, int or bool
    gives a scalar field, an array an array field (copied), a Struct a nested struct (copied)."""

    def __init__(self, name: str, **fields: Any) -> None:
        dtype = np.dtype([(k, _spec(v)) for k, v in fields.items()])
        buffer = np.zeros(1, dtype=dtype)
        for k, v in fields.items():
            buffer[0][k] = v.record if isinstance(v, Struct) else v
        self._attach(name, buffer)

    def _attach(self, name: str, buffer: np.ndarray) -> None:
        self.name = name
        self.buffer = buffer
        self.dtype = buffer.dtype
        self.names = tuple(buffer.dtype.names)
        self.record = buffer[0]
        self.view = _facade(name, buffer.dtype, buffer, ())

    @classmethod
    def over(cls, name: str, buffer: np.ndarray) -> 'Struct':
        """The struct in ``buffer`` (a structured array of one element), sharing its memory."""
        out = cls.__new__(cls)
        out._attach(name, buffer)
        return out

    def field(self, name: str) -> 'Struct':
        """The nested struct ``name``, sharing this one's memory."""
        return Struct.over(name, self.buffer[name])

    def handle(self, engine: str):
        """What an entry kernel of ``engine`` is called with, ``h``, such that ``h[0]`` is the struct: the buffer of
        one element (numba: unboxing it costs ≈ 0.4 µs, a numpy record scalar ≈ 2 µs, measured) or a 1-tuple of
        the NamedTuple of views (CPython)."""
        return self.buffer if engine == 'numba' else (self.view,)

    def __getattr__(self, name: str) -> Any:
        if name in ('view', 'names', 'buffer', 'record', 'dtype', 'name'):
            raise AttributeError(name)
        return getattr(self.view, name)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Struct) and self.dtype == other.dtype and self.buffer.tobytes() == \
            other.buffer.tobytes()

    def __hash__(self) -> int:
        return hash((self.name, self.buffer.tobytes()))

    def __repr__(self) -> str:
        return f'{self.name}({", ".join(f"{k}={getattr(self.view, k)!r}" for k in self.names)})'

    def copy(self) -> 'Struct':
        """A struct of the same layout with a copy of the memory."""
        return Struct.over(self.name, self.buffer.copy())


def _spec(v: Any):
    if isinstance(v, Struct):
        return v.dtype
    if isinstance(v, (bool, np.bool_)):
        return np.bool_
    if isinstance(v, (int, np.integer)):
        return np.int64
    if isinstance(v, (float, np.floating)):
        return np.float64
    a = np.asarray(v)
    if a.dtype.kind not in 'fib':
        raise TypeError(f'a struct field holds numbers, not {a.dtype}')
    kind = {'f': np.float64, 'i': np.int64, 'b': np.bool_}[a.dtype.kind]
    return (kind, a.shape)


@lru_cache(maxsize=None)
def _tuple_class(name: str, fields: tuple[str, ...]):
    return namedtuple(name, fields)


def _facade(name: str, dtype: np.dtype, buffer: np.ndarray, path: tuple[str, ...]):
    """The NamedTuple of views of the (possibly nested) struct at ``path`` in ``buffer``."""
    values = []
    for field in dtype.names:
        sub = dtype[field]
        if sub.names is not None:
            values.append(_facade(field, sub, buffer, path + (field,)))
            continue
        view = buffer
        for p in path + (field,):
            view = view[p]
        if sub.shape:
            values.append(view[0])                      # an array view into the struct's memory
        else:
            values.append(view[0].item())               # a parameter scalar, as a Python number
    return _tuple_class(name, tuple(dtype.names))(*values)
