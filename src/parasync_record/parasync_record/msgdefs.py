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

"""Complete ``ros2msg`` message definitions, as rosbag2 stores them in MCAP schemas (no rclpy).

The text is the type's own ``.msg`` file, then for each dependency, depth first, each once, in the order of
rosbag2's ``LocalMessageDefinitionSource`` (a type's dependencies sorted by name as spelled in the file), a
line of 80 ``=``, a line ``MSG: pkg/Type`` and that type's ``.msg`` text.
"""
from __future__ import annotations

import json
import os
import re
import sys
from functools import lru_cache
from pathlib import Path
from typing import Iterable

DELIMITER = '=' * 80 + '\n'

#: Builtin field types (never dependencies). rosbag2 lists all but wstring; ROS 1 time/duration for safety.
PRIMITIVE_TYPES = frozenset({
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16', 'int32', 'uint32',
    'int64', 'uint64', 'string', 'wstring', 'time', 'duration'})

# A field's type at the start of a line, optionally bounded (string<=N, T<=N) and with an array suffix
# ([], [N], [<=N]), then whitespace. Comments ('#') and blank lines never match.
_FIELD_TYPE = re.compile(r'^[ \t]*([A-Za-z][A-Za-z0-9_/]*)(?:<=\d+)?(?:\[[^\]]*\])?[ \t]+', re.MULTILINE)
_TYPE_NAME = re.compile(r'^([A-Za-z][A-Za-z0-9_]*)/(?:([A-Za-z][A-Za-z0-9_]*)/)?([A-Za-z][A-Za-z0-9_]*)$')


class DefinitionNotFound(LookupError):
    """No .msg file for a type in any share directory searched."""


def default_share_dirs() -> list[Path]:
    """``<sys.prefix>/share`` then ``<p>/share`` for each AMENT_PREFIX_PATH entry, existing ones, no repeats."""
    prefixes = [sys.prefix] + [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    out: list[Path] = []
    for prefix in prefixes:
        share = Path(prefix) / 'share'
        if share.is_dir() and share not in out:
            out.append(share)
    return out


def split_type(msgtype: str) -> tuple[str, str, str]:
    """``pkg/msg/Type`` or ``pkg/Type`` → (pkg, 'msg', Type)."""
    m = _TYPE_NAME.match(msgtype)
    if not m:
        raise ValueError(f'not a ROS message type name: {msgtype!r}')
    return m.group(1), m.group(2) or 'msg', m.group(3)


def _find_file(msgtype: str, share_dirs: tuple[Path, ...], ext: str) -> Path:
    pkg, ns, name = split_type(msgtype)
    for share in share_dirs:
        path = share / pkg / ns / f'{name}{ext}'
        if path.is_file():
            return path
    raise DefinitionNotFound(f'no {pkg}/{ns}/{name}{ext} under {[str(s) for s in share_dirs]}')


def _dirs(share_dirs: Iterable[str | Path] | None) -> tuple[Path, ...]:
    return tuple(Path(d) for d in share_dirs) if share_dirs is not None else tuple(default_share_dirs())


@lru_cache(maxsize=None)
def _msg_text(msgtype: str, share_dirs: tuple[Path, ...]) -> str:
    return _find_file(msgtype, share_dirs, '.msg').read_text(encoding='utf-8')


def dependencies(text: str, package: str, share_dirs: tuple[Path, ...] = ()) -> list[str]:
    """Non-builtin field types of a .msg text, sorted, spelled as in the file (``pkg/Type``).

    An unqualified name means the same package; a bare ``Header`` that the package does not define means
    ``std_msgs/Header`` (the ROS 1 short form).
    """
    deps: set[str] = set()
    for m in _FIELD_TYPE.finditer(text):
        name = m.group(1)
        if name in PRIMITIVE_TYPES:
            continue
        if '/' not in name:
            if name == 'Header' and share_dirs and not _exists(f'{package}/{name}', share_dirs):
                name = 'std_msgs/Header'
            else:
                name = f'{package}/{name}'
        deps.add(name)
    return sorted(deps)


def _exists(msgtype: str, share_dirs: tuple[Path, ...]) -> bool:
    try:
        _find_file(msgtype, share_dirs, '.msg')
        return True
    except DefinitionNotFound:
        return False


def full_definition(msgtype: str, share_dirs: Iterable[str | Path] | None = None) -> str:
    """The rosbag2 ``ros2msg`` schema text of ``msgtype`` (``pkg/msg/Type`` or ``pkg/Type``).

    ``share_dirs`` defaults to :func:`default_share_dirs`. Raises :class:`DefinitionNotFound`.
    """
    dirs = _dirs(share_dirs)
    seen: set[tuple[str, str]] = set()

    def append(name: str, depth: int) -> str:
        if depth <= 0:
            raise RecursionError(f'definition of {msgtype} nests too deeply')
        text = _msg_text(name, dirs)
        pkg, _, _ = split_type(name)
        out = [text]
        for dep in dependencies(text, pkg, dirs):
            key = split_type(dep)[::2]
            if key not in seen:
                seen.add(key)
                out += ['\n', DELIMITER, f'MSG: {dep}\n', append(dep, depth - 1)]
        return ''.join(out)

    return append(msgtype, 50)


def type_hash(msgtype: str, share_dirs: Iterable[str | Path] | None = None) -> str:
    """The type's RIHS01 hash from the ``.json`` type description rosidl installs beside the .msg, or ''."""
    dirs = _dirs(share_dirs)
    try:
        data = json.loads(_find_file(msgtype, dirs, '.json').read_text(encoding='utf-8'))
    except (DefinitionNotFound, ValueError):
        return ''
    pkg, ns, name = split_type(msgtype)
    want = f'{pkg}/{ns}/{name}'
    for entry in data.get('type_hashes', []):
        if entry.get('type_name') == want:
            return str(entry.get('hash_string', ''))
    return ''
