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

"""Node parameters: validated with parasync_core's builders, from the same ROS 2 parameter files.

Each node is started with ``--ros-args --params-file FILE …`` and declares its parameters from the overrides
(``automatically_declare_parameters_from_overrides``). The values rclpy parsed are handed to the core's
builders (``plant_from`` …) exactly as the in-process runner hands the values it parsed: same file, same
numbers. The files are also read by the core's loader *before* rclpy starts, so that a bad file stops the node
with a message naming file, node and key instead of an rcl parser trace.
"""
from __future__ import annotations

import math
import sys
from collections.abc import Callable
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

from parasync_core.params.declare import Declarations, Param
from parasync_core.params.reader import RCLPY_BUILTINS, ConfigError, Flat, load_param_files


def params_files(argv: list[str]) -> list[str]:
    """The ``--params-file`` arguments of a ROS command line, in order."""
    files, it = [], iter(argv)
    for a in it:
        if a == '--params-file':
            files.append(next(it, ''))
    return files


def namespace_of(argv: list[str]) -> str:
    """The namespace a ROS command line gives its nodes (``-r __ns:=/ns`` or ``--remap``; '' for none)."""
    ns, it = '', iter(argv)
    for a in it:
        if a in ('-r', '--remap') and (rule := next(it, '')).startswith('__ns:='):
            ns = rule.removeprefix('__ns:=')
    return ns.rstrip('/')


def own_sections(node: str, argv: list[str]) -> list:
    """Parameter overrides for a node below a namespace: rclpy matches a file's section ``controller`` to the node
    /controller only, so /cab1/controller would get the ``/**`` sections alone. Such a node gets what the core's
    loader merged for ``node`` (its sections over /**, as rclpy merges them for it without a namespace; a ``-p``
    of its command line is then outranked by the files). None without a namespace or parameter files."""
    if not namespace_of(argv) or not params_files(argv):
        return []
    from rclpy.parameter import Parameter
    return [Parameter(key, value=value) for key, value in load_param_files(params_files(argv))[node].values.items()]


def preflight(argv: list[str], node: str) -> None:
    """Load and merge the parameter files with the core's loader; exit 2 with its message on error."""
    try:
        load_param_files(params_files(argv))
    except (ConfigError, OSError, ValueError) as exc:
        fail(node, exc)


def fail(node: str, exc: BaseException) -> None:
    """Print a configuration error and exit 2 (before anything was published)."""
    print(f'[{node}] configuration error: {exc}', file=sys.stderr, flush=True)
    raise SystemExit(2)


def plain(value: Any) -> Any:
    """A parameter value as plain Python (arrays as lists)."""
    return list(value) if hasattr(value, '__len__') and not isinstance(value, str) else value


def redeclare_described(node, flat: Flat, decls: Declarations, tunable: Callable[[str], bool]) -> None:
    """Re-declare every validated parameter with the descriptor of its declaration (meaning, unit, range, read
    only unless ``tunable(key)``: rclpy then refuses a change itself). Types stay fixed: rclpy refuses a change of
    type, the set-parameters callback validates the value with the core's builders."""
    for key in flat.values:
        value = node.get_parameter(key).value
        node.undeclare_parameter(key)
        node.declare_parameter(key, value, descriptor(decls.get(key), key, value, read_only=not tunable(key)))


def describe(p: Param | None) -> str:
    """The description of a declared parameter with its unit ('' if undeclared)."""
    if p is None:
        return ''
    unit = f' [{p.unit}]' if p.unit and p.unit != '1' else ''
    return p.description + unit


def descriptor(p: Param | None, key: str, value: Any, read_only: bool) -> ParameterDescriptor:
    """A rclpy descriptor from the declaration: description, constraints as text, and the range of a scalar
    number where both bounds are finite (ROS ranges are closed intervals; the core refuses an open bound itself,
    so the descriptor never refuses what the core accepts)."""
    d = ParameterDescriptor(name=key, description=describe(p), read_only=read_only)
    if p is None:
        return d
    d.additional_constraints = '; '.join(filter(None, [p.expected()]))
    if p.is_array or not math.isfinite(p.low) or not math.isfinite(p.high):
        return d
    if isinstance(value, int) and not isinstance(value, bool):
        d.integer_range = [IntegerRange(from_value=int(p.low), to_value=int(p.high), step=0)]
    elif isinstance(value, float):
        d.floating_point_range = [FloatingPointRange(from_value=float(p.low), to_value=float(p.high), step=0.0)]
    return d


def flat_from_node(node, argv: list[str]) -> Flat:
    """The node's parameters as a core :class:`Flat`, with the file each key came from for messages."""
    origins = load_param_files(params_files(argv))[node.get_name()].origin if params_files(argv) else {}
    values = {name: plain(p.value) for name, p in node.get_parameters_by_prefix('').items()
              if name not in RCLPY_BUILTINS}
    return Flat(node.get_name(), values, {k: origins.get(k, '<command line>') for k in values})
