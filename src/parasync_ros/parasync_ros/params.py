"""Node parameters: validated with parasync_core's builders, from the same ROS 2 parameter files.

Each node is started with ``--ros-args --params-file FILE …`` and declares its parameters from the overrides
(``automatically_declare_parameters_from_overrides``). The values rclpy parsed are handed to the core's
builders (``plant_from`` …) exactly as the in-process runner hands the values it parsed: same file, same
numbers. The files are also read by the core's loader *before* rclpy starts, so that a bad file stops the node
with a message naming file, node and key instead of an rcl parser trace.
"""
from __future__ import annotations

import sys
from typing import Any

from parasync_core.config import ConfigError, Flat, load_param_files


def params_files(argv: list[str]) -> list[str]:
    """The ``--params-file`` arguments of a ROS command line, in order."""
    files, it = [], iter(argv)
    for a in it:
        if a == '--params-file':
            files.append(next(it, ''))
    return files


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


#: Parameters every rclpy node declares itself; not ours to validate.
RCLPY_BUILTINS = ('use_sim_time', 'start_type_description_service')


def _plain(value: Any) -> Any:
    return list(value) if hasattr(value, '__len__') and not isinstance(value, str) else value


def flat_from_node(node, argv: list[str]) -> Flat:
    """The node's parameters as a core :class:`Flat`, with the file each key came from for messages."""
    origins = load_param_files(params_files(argv))[node.get_name()].origin if params_files(argv) else {}
    values = {name: _plain(p.value) for name, p in node.get_parameters_by_prefix('').items()
              if name not in RCLPY_BUILTINS}
    return Flat(node.get_name(), values, {k: origins.get(k, '<command line>') for k in values})
