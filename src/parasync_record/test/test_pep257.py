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

"""ament_pep257 over this package: the ament convention, and setup.cfg's [pydocstyle] add-ignore (README "Lint")."""
import configparser
from pathlib import Path

from ament_pep257.main import main
import pytest

PKG = Path(__file__).resolve().parents[1]


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257(monkeypatch):
    cfg = configparser.ConfigParser()
    cfg.read(PKG / 'setup.cfg')
    monkeypatch.chdir(PKG)
    assert main(argv=['.', '--add-ignore', *cfg['pydocstyle']['add-ignore'].split(',')]) == 0, \
        'Found code style errors / warnings'
