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

"""ament_copyright over this package (the ros2/examples test): every source file's copyright and license header.

ament_copyright is not on PyPI, so this runs where it is importable (``colcon test`` on a Jazzy install); the
project's own suite checks the same headers with ``reuse lint`` (tests/test_copyright.py, README "Lint")."""
from pathlib import Path

import pytest

main = pytest.importorskip('ament_copyright.main').main
PKG = Path(__file__).resolve().parents[1]


@pytest.mark.copyright
@pytest.mark.linter
def test_copyright(monkeypatch):
    monkeypatch.chdir(PKG)
    assert main(argv=['.']) == 0, 'Found errors'
