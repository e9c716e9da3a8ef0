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

"""The shape of the code, checked: a clean package graph, no import cycle, no platform name outside its folder.

Read from the source (ast), nothing imported: every ``import`` and ``from … import`` of every module under src/,
relative imports resolved, including imports inside functions (a lazy import is still a dependency).
"""
import ast
import re
from pathlib import Path

import pytest

from conftest import ROOT

SRC = ROOT / 'src'
#: which ParaSync packages each package may import (the core nothing above it; the nodes sit on parasync_ros)
ALLOWED = {
    'parasync_core': set(),
    'parasync_ros': {'parasync_core'},
    'parasync_record': {'parasync_core', 'parasync_ros'},
    'parasync_control': {'parasync_core', 'parasync_ros'},
    'parasync_traj': {'parasync_core', 'parasync_ros'},
    'parasync_plant': {'parasync_core', 'parasync_ros', 'parasync_control', 'parasync_record'},
    'parasync_tune': {'parasync_core', 'parasync_record'},
}


def modules() -> dict[str, Path]:
    """Dotted module name → file, for every ParaSync module."""
    out = {}
    for pkg in ALLOWED:
        for path in sorted((SRC / pkg / pkg).rglob('*.py')):
            parts = path.relative_to(SRC / pkg).with_suffix('').parts
            name = '.'.join(parts[:-1] if parts[-1] == '__init__' else parts)
            out[name] = path
    return out


def imports(name: str, path: Path, known: dict) -> set[str]:
    """The ParaSync modules ``name`` imports (a ``from pkg import sub`` counts as importing ``pkg.sub``)."""
    is_pkg = path.name == '__init__.py'
    base = name.split('.') if is_pkg else name.split('.')[:-1]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding='utf-8'))):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            mod = '.'.join(base[:len(base) - node.level + 1] + ([node.module] if node.module else [])) \
                if node.level else node.module
            targets = [f'{mod}.{a.name}' for a in node.names] + [mod]
        else:
            continue
        for t in targets:
            while t and t not in known:
                t = t.rpartition('.')[0]
            if t and t != name:
                found.add(t)
    return found


def graph() -> dict[str, set[str]]:
    known = modules()
    return {name: imports(name, path, known) for name, path in known.items()}


def cycles(g: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in g[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in g:
        if v not in index:
            visit(v)
    return out


def test_no_module_imports_itself_through_others():
    """A package __init__ importing its own submodules is not a cycle worth the name; anything else is."""
    g = graph()
    g = {m: {d for d in deps if not (m.startswith(d + '.') and (SRC / m.split('.')[0] / d.replace('.', '/')
                                                                  / '__init__.py').exists())}
         for m, deps in g.items()}
    assert cycles(g) == []


@pytest.mark.parametrize('pkg', list(ALLOWED))
def test_each_package_imports_only_the_packages_below_it(pkg):
    bad = {(m, d) for m, deps in graph().items() if m.split('.')[0] == pkg for d in deps
           if d.split('.')[0] not in ALLOWED[pkg] | {pkg}}
    assert not bad, sorted(bad)


def test_no_platform_name_outside_its_folder_and_the_registry():
    """A robot is one folder: its name appears nowhere else in src/ (code, docs and all), but in the registry,
    the packages' tests (``<pkg>/test``, which run the robots as tests/ does) and the launch files (``<pkg>/launch``,
    which start them, as the configurations do)."""
    from parasync_core import platforms
    registry = SRC / 'parasync_core' / 'parasync_core' / 'platforms' / '__init__.py'
    offenders = []
    for path in sorted(SRC.rglob('*.py')):
        if {'build', 'test', 'launch'} & set(path.relative_to(SRC).parts[:2]) or path == registry:
            continue
        for name in platforms.BUILTIN:
            folder = SRC / 'parasync_core' / 'parasync_core' / 'platforms' / name
            if folder in path.parents:
                continue
            if re.search(rf'\b{name}\b', path.read_text(encoding='utf-8'), re.IGNORECASE):
                offenders.append(f'{path.relative_to(ROOT)}: {name}')
    assert offenders == []


def test_the_test_platform_is_unknown_to_src():
    """The test-only robot of tests/platforms is registered from outside: src/ never names it."""
    hits = [p for p in SRC.rglob('*.py') if 'stage2' in p.read_text(encoding='utf-8')]
    assert hits == []


#: The modules that take bytes apart: CDR in the core's wire module (every message of the graph, for the nodes,
#: the recorder and the analysis), MCAP in the bag reader, float bits in elementary.py.
BYTE_READERS = {'parasync_core.wire', 'parasync_record.bag_reader', 'parasync_core.elementary'}
#: mcap's reading API: only the bag reader reads bags.
MCAP_READING = ('mcap.reader', 'mcap.stream_reader', 'mcap.records', 'mcap.opcode', 'mcap.data_stream')
#: Other CDR codecs: serialization is parasync_core.wire's (the tests use rosbags and rclpy as independent checks).
CDR_CODECS = ('rclpy.serialization', 'mcap_ros2', 'rosbags')


def external_imports(path: Path) -> set[str]:
    """Every absolute module a file imports (``from a.b import c`` counts as a.b and a.b.c)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding='utf-8'))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            found.add(node.module)
            found.update(f'{node.module}.{a.name}' for a in node.names)
    return found


def test_one_cdr_codec_and_one_mcap_reader():
    """No module of src/ but parasync_core.wire encodes or decodes CDR and none but parasync_record.bag_reader reads
    MCAP: nothing else packs or unpacks bytes (struct, numpy.frombuffer), imports mcap's readers or another CDR
    codec (rclpy's serialization, mcap_ros2, rosbags)."""
    offenders = []
    for name, path in modules().items():
        imported = external_imports(path)
        source = path.read_text(encoding='utf-8')
        if name not in BYTE_READERS and ('struct' in imported or 'frombuffer' in source):
            offenders.append(f'{name}: unpacks bytes')
        if name != 'parasync_record.bag_reader' and any(m.startswith(MCAP_READING) for m in imported):
            offenders.append(f'{name}: reads MCAP')
        if any(m.startswith(CDR_CODECS) for m in imported):
            offenders.append(f'{name}: another CDR codec')
    assert offenders == []
