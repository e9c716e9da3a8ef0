"""ROS 2 parameter files → validated values, for the in-process runner and the nodes alike.

The files are real ``--params-file`` files: one ``<node>: ros__parameters:`` section per node plus a
``/**: ros__parameters:`` section shared by all nodes. Several files are merged in order, later values
overriding earlier ones, as ``ros2 run … --params-file a --params-file b`` does. Nested keys are flattened with
dots exactly as rclpy names them (``gains.sc_dc.lambda_p``), so the in-process runner and the nodes read the same
flat names through the same :class:`Reader`: same file, same numbers. Scalars are read as ROS reads them
(``1e-4`` is a number, as for rcl's parser; YAML 1.1 would make it a string), and lists must be homogeneous as
rcl requires.

Every key is checked against its declaration (:mod:`.declare`): an unknown key, a wrong type, length or range is
a :class:`ConfigError` whose one-line message names the file, the node and the key.
"""
from __future__ import annotations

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


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader with rcl's reading of numbers: ``1e-4`` and ``8.0e6`` are floats (YAML 1.2)."""


_Loader.add_implicit_resolver(
    'tag:yaml.org,2002:float',
    re.compile(r'^[-+]?(?:[0-9][0-9_]*\.[0-9_]*(?:[eE][-+]?[0-9]+)?|\.[0-9_]+(?:[eE][-+]?[0-9]+)?'
               r'|[0-9][0-9_]*[eE][-+]?[0-9]+|\.inf|\.Inf|\.INF|-\.inf|-\.Inf|-\.INF|\.nan|\.NaN|\.NAN)$'),
    list('-+0123456789.'))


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
    """One parameter file; ConfigError naming it when it cannot be read or parsed."""
    try:
        text = Path(path).read_bytes().decode('utf-8')
    except OSError as exc:
        raise ConfigError(f'{path}: cannot read: {exc.strerror or exc}') from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f'{path}: not UTF-8 text (byte {exc.start})') from None
    try:
        return yaml.load(text, Loader=_Loader)
    except yaml.YAMLError as exc:
        raise ConfigError(f'{path}: not valid YAML: {" ".join(str(exc).split())}') from None


def _check_lists(path: str, node: str, flat: dict[str, Any]) -> None:
    """rcl refuses a list that mixes types (1 and 2.0 included) or nests lists or mappings."""
    for key, v in flat.items():
        if isinstance(v, list):
            kinds = {type(x) for x in v}
            if len(kinds) > 1 or kinds & {list, dict, type(None)}:
                raise ConfigError(f'{path}: {node}.{key}: a list must hold values of one type (all integers, all '
                                  f'decimals, all strings or all booleans), got {v!r}')
        elif v is None:
            raise ConfigError(f'{path}: {node}.{key}: no value')


def load_param_files(paths: list[str | Path]) -> dict[str, Flat]:
    """Merge parameter files into one :class:`Flat` per node (shared ``/**`` values included)."""
    merged = {n: Flat(n, {}, {}) for n in NODES}
    for path in paths:
        doc = read_yaml(path) or {}
        if not isinstance(doc, dict):
            raise ConfigError(f'{path}: expected a mapping of node names, got {type(doc).__name__}')
        for node, section in doc.items():
            targets = NODES if node == SHARED else (node,)
            if node != SHARED and node not in NODES:
                raise ConfigError(f'{path}: unknown node section {node!r} (expected one of {NODES} or /**)')
            if not isinstance(section, dict) or set(section) != {'ros__parameters'}:
                raise ConfigError(f"{path}: {node}: expected exactly one key 'ros__parameters'")
            body = section['ros__parameters'] or {}
            if not isinstance(body, dict):
                raise ConfigError(f"{path}: {node}: 'ros__parameters' must be a mapping of parameter names")
            flat = flatten(body)
            _check_lists(str(path), node, flat)
            for key, value in flat.items():
                for t in targets:
                    merged[t].values[key] = value
                    merged[t].origin[key] = str(path)
    return merged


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
            self.fail(key, f'required parameter is missing (expected {p.expected()})')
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
        bad = lambda: self.fail(key, f'expected {p.expected()}, got {v!r}')  # noqa: E731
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
            if isinstance(x, float) and not x.is_integer():
                bad()
            x = int(x)
        else:
            x = float(x)
            if math.isnan(x) or (p.finite and not math.isfinite(x)):
                bad()
        if x < p.low or x > p.high or (p.open_low and x == p.low) or (p.open_high and x == p.high):
            bad()
        if p.choices and x not in p.choices:
            bad()
        return x
