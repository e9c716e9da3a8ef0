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

"""README's parameter tables, generated from the parameter declarations (the only place a key is described).

    .venv/bin/python scripts/param_tables.py            print the tables
    .venv/bin/python scripts/param_tables.py --write    replace the block between README's markers

``tests/test_docs.py`` fails when README's block differs from what this prints.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from parasync_core import platforms
from parasync_core.params.declare import markdown_table
from parasync_core.setups import CONTROLLER, PLANT, SHARED, TRAJECTORY, law_declarations, units_of
from parasync_record.recorder_params import RECORDER

ROOT = Path(__file__).resolve().parents[1]
BEGIN, END = '<!-- parameter tables: begin (scripts/param_tables.py --write) -->', '<!-- parameter tables: end -->'


def tables() -> str:
    """Every node's generic keys, each platform's own, the laws' gains and the recorder's, as Markdown."""
    out = ['Generic units: `q` is the platform\'s joint unit, `u` its command unit, `effort` its joint effort '
           '(see each platform below); `[n]`: one value per joint (a single number is broadcast).', '']
    for title, decls in (('Shared (`/**`, every node)', SHARED), ('Plant node', PLANT),
                         ('Controller node', CONTROLLER), ('Controller node: the gains of each law', law_declarations()),
                         ('Trajectory node', TRAJECTORY), ('Recorder node', RECORDER)):
        out += [f'#### {title}', '', markdown_table(decls), '']
    for name in platforms.names():
        p = platforms.get(name)
        u = p.units
        out += [f'#### Platform `{name}`: {p.title}', '',
                f'Units: q = {u.joint}, u = {u.command}, effort = {u.effort}. Its defaults of generic keys: '
                + ', '.join(f'`{k}` = {v}' for k, v in p.defaults.items()) + '.', '']
        for node, decls in (('shared', p.shared), ('plant', p.plant), ('controller', p.controller),
                            ('trajectory', p.trajectory)):
            if list(decls):
                out += [f'{node}:', '', markdown_table([_in(q, p) for q in decls]), '']
    return '\n'.join(out).rstrip() + '\n'


def _in(p, platform):
    from dataclasses import replace
    return replace(p, unit=units_of(p.unit, platform))


def readme_block(text: str) -> str:
    """The block between README's markers ('' if there is none)."""
    if BEGIN not in text or END not in text:
        return ''
    return text.split(BEGIN, 1)[1].split(END, 1)[0].strip('\n') + '\n'


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--write', action='store_true', help="replace the block between README's markers")
    a = ap.parse_args(argv)
    generated = tables()
    if not a.write:
        sys.stdout.write(generated)
        return 0
    readme = ROOT / 'README.md'
    text = readme.read_text(encoding='utf-8')
    if BEGIN not in text:
        sys.exit(f'{readme}: no marker {BEGIN!r}')
    head, rest = text.split(BEGIN, 1)
    tail = rest.split(END, 1)[1]
    readme.write_text(f'{head}{BEGIN}\n{generated}{END}{tail}', encoding='utf-8')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
