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

"""README is true to the code: its parameter tables are the declarations' (scripts/param_tables.py), and every
script, file and test it names exists."""
import importlib.util
import re

from conftest import ROOT


def _param_tables():
    spec = importlib.util.spec_from_file_location('param_tables', ROOT / 'scripts' / 'param_tables.py')
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_readme_parameter_tables_are_generated_from_the_declarations():
    pt = _param_tables()
    block = pt.readme_block((ROOT / 'README.md').read_text(encoding='utf-8'))
    assert block, 'README has no parameter tables block'
    assert block == pt.tables(), 'README parameter tables are stale: run scripts/param_tables.py --write'


def test_every_repository_path_readme_names_exists():
    text = (ROOT / 'README.md').read_text(encoding='utf-8')
    named = set(re.findall(r'`((?:scripts|config|tests|src)/[\w./{},-]+?)`', text))
    missing = []
    for path in named:
        for p in _expand(path.rstrip('/')):
            if not (ROOT / p).exists():
                missing.append(p)
    assert not missing, f'README names paths that do not exist: {sorted(missing)}'


def _expand(path: str) -> list[str]:
    """'config/par4/case{1,2,3}.yaml' → the three paths."""
    m = re.search(r'\{([^}]*)\}', path)
    if not m:
        return [path]
    return [q for alt in m[1].split(',') for q in _expand(path[:m.start()] + alt + path[m.end():])]


def test_the_exit_statuses_readme_names_are_the_code_s():
    """"When things go wrong": every status in its table is one the code defines, and its case count is the
    table test's."""
    import test_faults_table
    from parasync_core.sim.cabinet import EXIT_CABINET_STOPPED
    from parasync_record.analyze import EXIT_REFUSED
    from parasync_record.recorder_node import EXIT_WRITE_FAILED
    from parasync_record.supervisor import EXIT_INTERRUPTED
    text = (ROOT / 'README.md').read_text(encoding='utf-8')
    section = text[text.index('### When things go wrong'):text.index('## Sweeps, robust tuning')]
    statuses = {int(m) for m in re.findall(r'\| (\d+) \|\n', section)}
    assert statuses == {0, EXIT_REFUSED, EXIT_CABINET_STOPPED, EXIT_WRITE_FAILED, EXIT_INTERRUPTED}
    assert f'({len(test_faults_table.CASES)} bad inputs and faults' in section
