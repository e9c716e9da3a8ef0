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

"""Parameters declared once, as data: name, type, unit, default, range, meaning, whether it may change mid-run.

After generate_parameter_library's YAML (type, default_value, description, read_only, ``validation``), but plain
Python and ROS-free: the core's validation (:class:`parasync_core.params.reader.Reader`), ``parasync-sim
--check``, the nodes' rclpy descriptors (``parasync_ros.params``) and README's parameter tables
(:func:`markdown_table`) are all derived from these declarations, so a value ``--check`` accepts is one a node
accepts, and the other way round.

Array sizes may be fixed (``size=2``), one value per joint (``size=JOINTS``; a scalar is broadcast) or free.
Names may hold one placeholder ``<name>`` for families of keys (``faults.<name>.kind``).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, replace
from typing import Any

REQUIRED = None                     # default of a parameter that must be given
JOINTS = -1                         # size: one value per joint of the platform
TYPES = ('double', 'integer', 'bool', 'string', 'double_array', 'integer_array', 'string_array')


@dataclass(frozen=True)
class Param:
    """One declared parameter (SI units)."""

    name: str
    type: str
    default: Any = REQUIRED
    unit: str = ''
    description: str = ''
    low: float = -math.inf           # every number must be ≥ low (> low if ``open_low``)
    high: float = math.inf           # … and ≤ high (< high if ``open_high``)
    open_low: bool = False
    open_high: bool = False
    choices: tuple = ()              # allowed values of a string (or of each element of a string array)
    size: int | None = None          # arrays: a fixed length, JOINTS, or None (any)
    finite: bool = True              # numbers must be finite (inf allowed where a limit may be off)
    runtime: bool = False            # may change while a run is going (only the active law's gains)
    name_pattern: str = ''           # string values must match this regular expression (e.g. ROS names)

    def __post_init__(self) -> None:
        if self.type not in TYPES:
            raise ValueError(f'{self.name}: unknown parameter type {self.type!r}')

    @property
    def is_array(self) -> bool:
        return self.type.endswith('_array')

    @property
    def element(self) -> str:
        return self.type[:-len('_array')] if self.is_array else self.type

    @property
    def is_pattern(self) -> bool:
        return '<' in self.name

    def matches(self, key: str) -> bool:
        """Whether ``key`` is this parameter (a placeholder stands for one dot-free name)."""
        return bool(re.fullmatch('[^.]+'.join(map(re.escape, re.split(r'<\w+>', self.name))), key))

    def range_text(self) -> str:
        """The numeric range as text, e.g. '> 0', '0 … 32' ('' if unbounded)."""
        lo, hi = self.low, self.high
        _num = _int if self.element == 'integer' else _real
        if lo == -math.inf and hi == math.inf:
            return ''
        if hi == math.inf:
            return f"{'>' if self.open_low else '≥'} {_num(lo)}"
        if lo == -math.inf:
            return f"{'<' if self.open_high else '≤'} {_num(hi)}"
        return f"{_num(lo)}{' (excl.)' if self.open_low else ''} … {_num(hi)}{' (excl.)' if self.open_high else ''}"

    def expected(self, joints: int | None = None) -> str:
        """What a valid value is, for error messages (``joints``: the platform's, for per-joint arrays), e.g.
        'a finite number > 0 [s]', '3 finite numbers ≥ 0 [N·s/m] (one per joint)'."""
        if self.is_array:
            what = {'double': 'finite numbers' if self.finite else 'numbers', 'integer': 'integers',
                    'bool': 'booleans', 'string': 'strings'}[self.element]
            if self.choices:
                what += ', each one of ' + ', '.join(map(str, self.choices))
            if self.name_pattern:
                what += f' matching {self.name_pattern}'
        else:
            what = {'double': 'a finite number' if self.finite else 'a number', 'integer': 'an integer',
                    'bool': 'true or false', 'string': 'a string'}[self.element]
            if self.choices:
                what = 'one of ' + ', '.join(map(str, self.choices))
            if self.name_pattern:
                what += f' matching {self.name_pattern}'
        rng = self.range_text()
        what += f' {rng}' if rng else ''
        what += f' [{self.unit}]' if self.unit and self.unit != '1' else ''
        if not self.is_array:
            return what
        if self.size == JOINTS:
            return f'{joints} {what} (one per joint)' if joints else f'{what}, one per joint'
        return f'{self.size} {what}' if self.size is not None else f'a list of {what}'

    def with_default(self, default: Any) -> 'Param':
        return replace(self, default=default)


def _real(v: float) -> str:
    return f'{v:g}' if not float(v).is_integer() or abs(v) >= 1e6 else str(int(v))


def _int(v: float) -> str:
    return str(int(v))


@dataclass(frozen=True)
class Declarations:
    """Declared parameters by name (and families with a ``<name>`` placeholder)."""

    params: dict[str, Param] = field(default_factory=dict)

    @classmethod
    def of(cls, *groups) -> 'Declarations':
        out: dict[str, Param] = {}
        for group in groups:
            for p in (group.params.values() if isinstance(group, Declarations) else group):
                out[p.name] = p
        return cls(out)

    def __add__(self, other) -> 'Declarations':
        return Declarations.of(self, other)

    def get(self, key: str) -> Param | None:
        p = self.params.get(key)
        if p is not None:
            return p
        return next((q for q in self.params.values() if q.is_pattern and q.matches(key)), None)

    def __iter__(self):
        return iter(self.params.values())

    def with_defaults(self, defaults: dict[str, Any]) -> 'Declarations':
        """The same declarations with some defaults replaced (a platform's own values of generic keys)."""
        unknown = set(defaults) - set(self.params)
        if unknown:
            raise KeyError(f'defaults for undeclared parameters {sorted(unknown)}')
        return Declarations({k: p.with_default(defaults[k]) if k in defaults else p for k, p in self.params.items()})


def markdown_table(decls, joints: int | None = None) -> str:
    """README's parameter table of ``decls``: key, type, default, unit, range, meaning."""
    rows = ['| key | type | default | unit | range | meaning |', '|---|---|---|---|---|---|']
    for p in decls:
        default = 'required' if p.default is REQUIRED else _text(p.default)
        size = {None: '[]', JOINTS: '[n]'}.get(p.size, f'[{p.size}]') if p.is_array else ''
        rng = ', '.join(filter(None, [p.range_text(), ', '.join(map(str, p.choices))]))
        meaning = p.description + (' (runtime-tunable)' if p.runtime else '')
        cells = (f'`{p.name}`', f'{p.element}{size}', default, p.unit, rng, meaning)
        rows.append('| ' + ' | '.join(c.replace('|', '\\|') for c in cells) + ' |')
    return '\n'.join(rows)


def _text(v: Any) -> str:
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, float):
        return 'inf' if v == math.inf else ('−inf' if v == -math.inf else f'{v:g}')
    if isinstance(v, (list, tuple)):
        return '[' + ', '.join(_text(x) for x in v) + ']'
    return f'`{v}`' if isinstance(v, str) and v else (str(v) if v != '' else "''")
