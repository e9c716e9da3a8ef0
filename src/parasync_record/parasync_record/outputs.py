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

"""Output paths of a run, checked before any work starts: a run never overwrites or deletes what it did not create.

:func:`new_file` is called for every file a command will write (``--save``), :func:`new_bag` for a bag folder,
:func:`report_dir` for a report
directory (``-o``), before it simulates, analyses or starts a node; neither writes anything. The bag writer opens
with ``O_EXCL`` as well, so two runs racing for one path cannot both write it.
"""
from __future__ import annotations

import os
import shutil
from pathlib import Path

from parasync_core import bagpaths

#: less free space than this where an output goes is refused up front [bytes]
MIN_FREE = 16 * 1024 * 1024


class OutputError(ValueError):
    """An output path that cannot be used; the message names it and says why, in one line."""


def new_file(path: str | os.PathLike, what: str) -> Path:
    """``path`` made absolute, after checking that a new file can be written there: it does not exist yet, its
    directory exists or can be created below a writable one, and that file system has :data:`MIN_FREE` bytes.
    Raises :class:`OutputError` naming ``what`` and the path otherwise."""
    p = Path(path).expanduser().absolute()
    if p.is_dir():
        raise OutputError(f'{what} {p}: is a directory (give a file name)')
    if p.exists() or p.is_symlink():
        raise OutputError(f'{what} {p}: exists (a run never overwrites one; remove it or choose another path)')
    writable_below(p.parent, p, what)
    return p


def new_bag(path: str | os.PathLike, what: str) -> Path:
    """The bag folder ``path`` names (:func:`parasync_core.bagpaths.folder`), made absolute, after checking that
    the run can create it: nothing is there yet (a folder a run did not create is never written into) and its
    directory can be written (:func:`new_file`'s checks). Raises :class:`OutputError` naming ``what`` and the path."""
    p = bagpaths.folder(Path(path).expanduser().absolute())
    if p.exists() or p.is_symlink():
        raise OutputError(f'{what} {p}: exists (a run never writes into a folder it did not create; remove it or '
                          'choose another path)')
    writable_below(p.parent, p, what)
    return p


def report_dir(path: str | os.PathLike, what: str) -> Path:
    """``path`` made absolute, after checking that a report directory can be written there: an existing
    directory (its report files are replaced) or one that can be created below a writable directory."""
    p = Path(path).expanduser().absolute()
    if p.exists() and not p.is_dir():
        raise OutputError(f'{what} {p}: exists and is not a directory')
    writable_below(p, p, what)
    return p


def writable_below(directory: str | os.PathLike, p: str | os.PathLike, what: str) -> None:
    """The nearest existing ancestor of ``directory`` (itself included) is a writable directory with room for
    output ``p`` (:data:`MIN_FREE`); else :class:`OutputError` naming ``what`` and ``p``."""
    base = Path(directory)
    while not base.exists():
        base = base.parent
    if not base.is_dir():
        raise OutputError(f'{what} {p}: {base} is not a directory')
    if not os.access(base, os.W_OK | os.X_OK):
        raise OutputError(f'{what} {p}: {base} is not writable')
    free = shutil.disk_usage(base).free
    if free < MIN_FREE:
        raise OutputError(f'{what} {p}: only {free // 1024} KiB free on its file system')
