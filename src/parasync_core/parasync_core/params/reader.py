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

"""ROS 2 parameter files → validated values, for the in-process runner and the nodes alike.

The files are real ``--params-file`` files: one ``<node>: ros__parameters:`` section per node plus a
``/**: ros__parameters:`` section shared by all nodes. Several files are merged as ``ros2 run … --params-file a
--params-file b`` merges them (:func:`load_param_files`: later values override earlier ones; where rcl would
silently keep an earlier value instead, the later file is refused). Nested keys are flattened with
dots exactly as rclpy names them (``gains.sc_dc.lambda_p``), so the in-process runner and the nodes read the same
flat names through the same :class:`Reader`: same file, same numbers. Scalars are read exactly as rcl's parser
reads them (:func:`rcl_scalar`: ``1e-4`` is a number, ``12:30`` a string, ``y`` true — where PyYAML's YAML 1.1
would differ), and what rcl refuses is refused here (empty values, empty or mixed lists).

Every key is checked against its declaration (:mod:`.declare`): an unknown key, a wrong type, length or range is
a :class:`ConfigError` whose one-line message names the file, the node and the key.
"""
from __future__ import annotations

import copy
import functools
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from .declare import JOINTS, REQUIRED, Declarations, Param

NODES = ('plant', 'controller', 'trajectory', 'recorder')
SHARED = '/**'
#: Parameters every rclpy node declares itself; not ours to validate.
RCLPY_BUILTINS = ('use_sim_time', 'start_type_description_service')


class ConfigError(ValueError):
    """A configuration value that cannot be used; the message names file, node and key."""


@dataclass(frozen=True)
class Flat:
    """The flattened parameters of one node, with the file each value came from."""

    node: str
    values: dict[str, Any]
    origin: dict[str, str] = field(default_factory=dict)

    def where(self, key: str) -> str:
        return f"{self.origin.get(key, '<defaults>')}: {self.node}.{key}"


_TRUE = {'Y', 'y', 'yes', 'Yes', 'YES', 'true', 'True', 'TRUE', 'on', 'On', 'ON'}
_FALSE = {'N', 'n', 'no', 'No', 'NO', 'false', 'False', 'FALSE', 'off', 'Off', 'OFF'}
_INT = re.compile(r'\s*([+-]?)(0[xX][0-9a-fA-F]+|0[0-7]*|[1-9][0-9]*)')
_YAML_SPECIAL = {'.nan', '.NaN', '.NAN', '.inf', '.Inf', '.INF', '+.inf', '+.Inf', '+.INF', '-.inf', '-.Inf', '-.INF'}
_FLOAT = re.compile(r'\s*[+-]?(?:(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|inf(?:inity)?'
                    r'|nan(?:\([0-9A-Za-z_]*\))?'
                    r'|0[xX](?:[0-9a-fA-F]+\.?[0-9a-fA-F]*|\.[0-9a-fA-F]+)(?:[pP][+-]?[0-9]+)?)', re.IGNORECASE)
_NORMAL = 2.2250738585072014e-308


def rcl_scalar(text: str) -> Any:
    """A plain (unquoted) YAML scalar as rcl's parameter parser reads it (``rcl_yaml_param_parser``'s get_value):
    its booleans (y, yes, on, true … in three spellings), then a C ``strtol`` integer of base 0 (hex, octal with a
    leading 0), then a C ``strtod`` double (and YAML's .inf/.nan spellings), else a string. Overflow (ERANGE)
    makes an integer a double and a double a string, as there."""
    if text in _TRUE:
        return True
    if text in _FALSE:
        return False
    m = _INT.fullmatch(text)
    if m:
        digits = m[2]
        base = 16 if digits[:2] in ('0x', '0X') else 8 if digits[0] == '0' and len(digits) > 1 else 10
        value = int(digits, base)
        value = -value if m[1] == '-' else value
        if -2 ** 63 <= value < 2 ** 63:
            return value
    if text in _YAML_SPECIAL:
        return float(text.replace('.', ''))
    if _FLOAT.fullmatch(text):
        t = text.strip()
        x = float.fromhex(t) if t.lstrip('+-')[:2] in ('0x', '0X') else float(t.split('(')[0])
        literal_inf = 'inf' in t.lower()
        if (math.isinf(x) and not literal_inf) or (x != 0.0 and abs(x) < _NORMAL) or (
                x == 0.0 and any(c in '123456789' for c in t.split('e')[0].split('E')[0].split('p')[0]
                                 .split('P')[0].lower().replace('0x', ''))):
            return text                          # strtod's ERANGE: rcl keeps the text
        return x
    return text


class _Loader(yaml.SafeLoader):
    """YAML as rcl reads a parameter file: plain scalars by :func:`rcl_scalar`, quoted ones are strings, mapping
    keys are their text, and a plain empty value is refused (rcl: "No value")."""

    yaml_implicit_resolvers = {}

    def construct_mapping(self, node, deep=False):
        for key_node, _ in node.value:
            if isinstance(key_node, yaml.ScalarNode):
                key_node.tag = 'tag:yaml.org,2002:str'
        return super().construct_mapping(node, deep=deep)


_RCL = 'tag:parasync,2026:rcl'
_Loader.add_implicit_resolver(_RCL, re.compile(r'.*', re.DOTALL), None)


class NoValue(str):
    """The marker of a key given without a value (refused with its name once the file is flattened)."""


def _construct_rcl(loader: _Loader, node: yaml.ScalarNode) -> Any:
    return rcl_scalar(node.value) if node.value else NoValue()


_Loader.add_constructor(_RCL, _construct_rcl)


def flatten(d: dict, prefix: str = '') -> dict[str, Any]:
    """{'a': {'b': 1}} → {'a.b': 1}."""
    out: dict[str, Any] = {}
    for k, v in d.items():
        name = f'{prefix}{k}'
        if isinstance(v, dict):
            out.update(flatten(v, name + '.'))
        else:
            out[name] = v
    return out


def read_yaml(path: str | Path) -> Any:
    """One parameter file; ConfigError naming it when it cannot be read or parsed. A node reads the run's files
    several times while it starts (its own section, the whole run's check): the text is parsed once."""
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise ConfigError(f'{path}: cannot read: {exc.strerror or exc}') from None
    return copy.deepcopy(_parse(str(path), data))


@functools.lru_cache(maxsize=64)
def _parse(path: str, data: bytes) -> Any:
    try:
        text = data.decode('utf-8')
    except UnicodeDecodeError as exc:
        raise ConfigError(f'{path}: not UTF-8 text (byte {exc.start})') from None
    try:
        return yaml.load(text, Loader=_Loader)
    except yaml.YAMLError as exc:
        raise ConfigError(f'{path}: not valid YAML: {" ".join(str(exc).split())}') from None


def _check_values(path: str, node: str, flat: dict[str, Any]) -> None:
    """What rcl cannot hold: an empty value, an empty list (no type to declare it with), a list that mixes types
    (1 and 2.0 included) or nests lists or mappings."""
    for key, v in flat.items():
        where = f'{path}: {node}.{key}'
        if isinstance(v, NoValue) or v is None:
            raise ConfigError(f'{where}: no value')
        if isinstance(v, list):
            kinds = {type(x) for x in v}
            if not v:
                raise ConfigError(f'{where}: an empty list cannot be a ROS 2 parameter (leave the key out)')
            if len(kinds) > 1 or kinds & {list, dict, NoValue}:
                raise ConfigError(f'{where}: a list must hold values of one type (all integers, all decimals, all '
                                  f'strings or all booleans), got {v!r}')


_SLOTS = ('a boolean', 'an integer', 'a double', 'a string', 'a list of booleans', 'a list of integers',
          'a list of doubles', 'a list of strings')


def rcl_slot(value: Any) -> int:
    """rcl keeps one value per type for each key of a section, and rclpy reads the first that is set in the order
    of :data:`_SLOTS`: a later file's value replaces an earlier one of its own type only."""
    def kind(x: Any) -> int:
        return 0 if isinstance(x, bool) else 1 if isinstance(x, int) else 2 if isinstance(x, float) else 3
    return 4 + kind(value[0]) if isinstance(value, list) else kind(value)


@dataclass(frozen=True)
class Overlay:
    """A parameter file held in memory (a sweep's or a tuner's candidate): ``doc`` has the layout of a file,
    ``name`` stands for its path in messages. :func:`load_param_files` takes it wherever it takes a path, and
    :meth:`yaml` is the file that gives a node graph the same parameters."""

    name: str
    doc: dict

    def __str__(self) -> str:
        return self.name

    def yaml(self) -> str:
        return yaml.safe_dump(self.doc, sort_keys=False, default_flow_style=None, width=120)


@dataclass
class _Given:
    value: Any
    index: tuple[int, int]  # where it was written: (file in the order given, section in the file)
    path: str
    section: str


def _sections(paths: list[str | Path | Overlay]) -> dict[str, dict[str, dict[int, _Given]]]:
    """section → key → rcl slot → what was given, the sections in the order they first appear (as rcl keeps them)."""
    sections: dict[str, dict[str, dict[int, _Given]]] = {}
    for i, path in enumerate(paths):
        doc = (copy.deepcopy(path.doc) if isinstance(path, Overlay) else read_yaml(path)) or {}
        if not isinstance(doc, dict):
            raise ConfigError(f'{path}: expected a mapping of node names, got {type(doc).__name__}')
        for j, (node, section) in enumerate(doc.items()):
            if node != SHARED and node not in NODES:
                raise ConfigError(f'{path}: unknown node section {node!r} (expected one of {NODES} or /**)')
            if not isinstance(section, dict) or set(section) != {'ros__parameters'}:
                raise ConfigError(f"{path}: {node}: expected exactly one key 'ros__parameters'")
            body = section['ros__parameters'] or {}
            if not isinstance(body, dict):
                raise ConfigError(f"{path}: {node}: 'ros__parameters' must be a mapping of parameter names")
            flat = flatten(body)
            _check_values(str(path), node, flat)
            keys = sections.setdefault(node, {})
            for key, value in flat.items():
                keys.setdefault(key, {})[rcl_slot(value)] = _Given(value, (i, j), str(path), node)
    return sections


def load_param_files(paths: list[str | Path | Overlay]) -> dict[str, Flat]:
    """Merge parameter files into one :class:`Flat` per node exactly as rclpy does for ``--params-file a
    --params-file b``: a node takes the ``/**`` section and its own, in the order the two first appear in the
    files (the later one overrides), and a key takes the value of the first set :func:`rcl_slot`. Where that makes
    a value written later silently ineffective (an earlier one has another type, or stands in the section that
    outranks), it is refused, naming both files: what a node is given is always the last value written for it."""
    sections = _sections(paths)
    merged = {}
    for node in NODES:
        won: dict[str, _Given] = {}
        for name, keys in sections.items():
            if name in (SHARED, node):
                won.update({key: slots[min(slots)] for key, slots in keys.items()})
        for name, keys in sections.items():
            if name in (SHARED, node):
                for key, slots in keys.items():
                    _refuse_if_ignored(node, key, max(slots.values(), key=lambda g: g.index), won[key])
        merged[node] = Flat(node, {k: g.value for k, g in won.items()}, {k: g.path for k, g in won.items()})
    return merged


def _refuse_if_ignored(node: str, key: str, latest: _Given, winner: _Given) -> None:
    if latest.index <= winner.index:
        return
    why = (f'ROS 2 keeps {_SLOTS[rcl_slot(winner.value)]} over {_SLOTS[rcl_slot(latest.value)]} (write the key '
           'with one type in every file)' if winner.section == latest.section else
           f'the {winner.section} section outranks {latest.section} (sections take effect in the order they first '
           f'appear; set it under {winner.section})')
    raise ConfigError(f'{latest.path}: {latest.section}.{key}: {latest.value!r} would be ignored by node {node}: '
                      f'{winner.path} gives {winner.section}.{key} = {winner.value!r}, and {why}')


class Reader:
    """Validated access to the parameters of one node (a :class:`Flat`) through their declarations; remembers
    which keys were read, and :meth:`check_unknown` refuses the keys nothing declares."""

    def __init__(self, flat: Flat, decls: Declarations, joints: int | None = None) -> None:
        self.flat = flat
        self.decls = decls
        self.joints = joints

    def where(self, key: str) -> str:
        return self.flat.where(key)

    def has(self, key: str) -> bool:
        return key in self.flat.values

    def fail(self, key: str, message: str) -> None:
        raise ConfigError(f'{self.flat.where(key)}: {message}')

    def declaration(self, key: str) -> Param:
        p = self.decls.get(key)
        if p is None:
            raise KeyError(f'parameter {key!r} is read but not declared')
        return p

    def __call__(self, key: str) -> Any:
        """The value of ``key``: given or the declared default, checked against the declaration."""
        p = self.declaration(key)
        v = self.flat.values.get(key, p.default)
        if v is REQUIRED:
            self.fail(key, f'required parameter is missing (expected {p.expected(self.joints)})')
        return self._checked(key, p, v)

    def require(self, key: str, ok: bool, expected: str, value: Any) -> None:
        """Refuse ``value`` of ``key`` unless ``ok`` (checks a declaration cannot state: across keys, eq. 25)."""
        if not ok:
            self.fail(key, f'expected {expected}, got {value!r}')

    def check_unknown(self, ignore: tuple[str, ...] = RCLPY_BUILTINS) -> None:
        for key, value in self.flat.values.items():
            if key in ignore:
                continue
            p = self.decls.get(key)
            if p is None:
                self.fail(key, 'unknown parameter')
            self._checked(key, p, value)

    # -- checks -------------------------------------------------------------------------------------------
    def _checked(self, key: str, p: Param, v: Any) -> Any:
        bad = lambda: self.fail(key, f'expected {p.expected(self.joints)}, got {v!r}')  # noqa: E731
        if p.is_array:
            n = self.joints if p.size == JOINTS else p.size
            if not isinstance(v, (list, tuple)):
                if p.size != JOINTS or isinstance(v, (list, tuple, dict)):
                    bad()
                v = [v] * (n or 1)
            if n is not None and len(v) != n:
                bad()
            out = tuple(self._element(p, x, bad) for x in v)
            return out
        return self._element(p, v, bad)

    @staticmethod
    def _element(p: Param, x: Any, bad) -> Any:
        kind = p.element
        if kind == 'bool':
            if not isinstance(x, bool):
                bad()
            return x
        if kind == 'string':
            if not isinstance(x, str) or (p.choices and x not in p.choices) or (
                    p.name_pattern and not re.fullmatch(p.name_pattern, x)):
                bad()
            return x
        if isinstance(x, bool) or not isinstance(x, (int, float)):
            bad()
        if kind == 'integer':
            if not isinstance(x, int):      # 1.0 is a double in ROS 2 (rclpy refuses it for an integer too)
                bad()
        else:
            x = float(x)
            if math.isnan(x) or (p.finite and not math.isfinite(x)):
                bad()
        if x < p.low or x > p.high or (p.open_low and x == p.low) or (p.open_high and x == p.high):
            bad()
        if p.choices and x not in p.choices:
            bad()
        return x
