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

"""A sweep's output directory: its record and its rows as Parquet parts, written as runs finish.

::

    OUT/sweep.yaml              the description, its digest and the base files' contents (spec.dump)
    OUT/rows/part-000012.parquet   the rows of one finished batch (first run 12), one row per run
    OUT/plots/*.png

A part is written to a temporary name and linked to its final name, which fails if that exists: a row is never
overwritten, and a sweep killed at any moment leaves only whole parts. A later sweep on the same directory with
the same digest computes only the runs no part holds (resuming); one with another digest is refused.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq
import yaml

RECORD = 'sweep.yaml'


class TableError(RuntimeError):
    """An output directory that cannot take this sweep (the message names the path)."""


class ResultDir:
    """The output directory of one sweep (module doc)."""

    def __init__(self, path: str | Path, record: str, digest: str) -> None:
        self.path = Path(path)
        self.rows = self.path / 'rows'
        self._open(record, digest)

    def _open(self, record: str, digest: str) -> None:
        rec = self.path / RECORD
        if self.path.exists() and not self.path.is_dir():
            raise TableError(f'{self.path}: exists and is not a directory')
        if rec.exists():
            have = (yaml.safe_load(rec.read_text()) or {}).get('digest')
            if have != digest:
                raise TableError(f'{rec}: holds another sweep (digest {have}, this one {digest}); choose another '
                                 'output directory')
            return
        if self.path.exists() and any(self.path.iterdir()):
            raise TableError(f'{self.path}: not empty and holds no {RECORD}; choose a new or empty directory')
        self.rows.mkdir(parents=True, exist_ok=True)
        _write_new(rec, record.encode())

    def done(self) -> set[int]:
        """The runs whose rows are written."""
        if not self.rows.exists():
            return set()
        return {int(r) for part in sorted(self.rows.glob('part-*.parquet'))
                for r in pq.read_table(part, columns=['run']).column('run').to_pylist()}

    def write(self, rows: list[dict[str, Any]]) -> Path:
        """One finished batch, as a new part named by its first run."""
        self.rows.mkdir(parents=True, exist_ok=True)
        final = self.rows / f'part-{min(r["run"] for r in rows):06d}.parquet'
        tmp = self.rows / f'.{final.name}.{os.getpid()}.tmp'
        pq.write_table(pa.Table.from_pylist(rows), tmp)
        try:
            os.link(tmp, final)
        except FileExistsError:
            raise TableError(f'{final}: exists (another sweep is writing this directory?)') from None
        finally:
            tmp.unlink()
        return final

    def table(self) -> pa.Table:
        """Every row written, ordered by run."""
        parts = [pq.read_table(p) for p in sorted(self.rows.glob('part-*.parquet'))]
        if not parts:
            return pa.table({'run': pa.array([], pa.int64())})
        return pa.concat_tables(parts, promote_options='default').sort_by('run')


def _write_new(path: Path, data: bytes) -> None:
    with open(path, 'xb') as f:
        f.write(data)
