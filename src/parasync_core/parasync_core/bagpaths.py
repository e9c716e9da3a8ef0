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

"""Where a bag's files are: rosbag2's layout, one folder per run. ROS-free, no I/O but ``is_file``/``is_dir``.

A bag is the folder ``<dir>/<name>/`` holding ``<name>_0.mcap`` (rosbag2's name of a bag's first storage file) and
``metadata.yaml`` (rosbag2's ``rosbag2_bagfile_information``). Everything that takes a bag takes the folder or its
``.mcap`` file; a path ``<dir>/<name>.mcap`` that is not a file names the folder ``<dir>/<name>/`` (what the bags
of earlier versions were called), so ``--bag bags/x/run.mcap`` and ``--bag bags/x/run`` write the same folder.
The run's other files sit beside the folder: ``<name>.logs/``, ``<name>.report/``, the lock ``.<name>.lock``.
"""
from __future__ import annotations

import os
from pathlib import Path

METADATA = 'metadata.yaml'
SUFFIX = '.mcap'


def storage_name(name: str) -> str:
    """The storage file of bag ``name``: ``<name>_0.mcap``."""
    return f'{name}_0{SUFFIX}'


def folder(path: str | os.PathLike) -> Path:
    """The bag folder ``path`` names: the folder itself, its storage file, or ``<name>.mcap`` for ``<name>/``."""
    p = Path(path)
    if p.name == storage_name(p.parent.name):
        return p.parent
    return p.with_suffix('') if p.suffix == SUFFIX else p


def storage(path: str | os.PathLike) -> Path:
    """The MCAP file to read for ``path``: a file as given (a bare .mcap too), else the storage file of the bag
    folder ``path`` names (the first ``*.mcap`` in it if it has no ``<name>_0.mcap``); ``path`` itself if there is
    no such folder (what an error then names)."""
    p = Path(path)
    d = folder(p)
    if p.is_file() or not d.is_dir():
        return p
    own = d / storage_name(d.name)
    return own if own.is_file() else next(iter(sorted(d.glob(f'*{SUFFIX}'))), own)
