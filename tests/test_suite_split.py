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

"""The suite's markers name real modules, so a renamed graph test cannot slip into the fast subset unnoticed."""
from conftest import MARKED, ROOT


def test_every_marked_module_exists():
    modules = {p.stem for p in (ROOT / 'tests').glob('test_*.py')}
    assert sorted(m for ms in MARKED.values() for m in ms if m not in modules) == []


def test_no_module_is_both_graph_and_slow():
    assert MARKED['graph'] & MARKED['slow'] == set()
