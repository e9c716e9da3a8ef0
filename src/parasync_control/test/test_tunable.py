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

"""Which parameters the controller node lets a client change mid-run: the active law's runtime gains only."""
from pathlib import Path

import pytest

from parasync_control.controller_node import tunable
from parasync_core.params.reader import load_param_files
from parasync_core.setups import controller_from, declarations

# the workspace's parasync_plant sources beside this package (not a dependency: parasync_plant depends on this one)
CONFIG = Path(__file__).resolve().parents[2] / 'parasync_plant' / 'config'
pytestmark = pytest.mark.skipif(not CONFIG.is_dir(), reason='parasync_plant sources not beside this package')


@pytest.mark.parametrize('files, law', [(['tapmp_sim.yaml', 'laws/sc_dc.yaml'], 'sc_dc'),
                                        (['par4_sim.yaml', 'laws/spd_tde.yaml'], 'spd_tde')])
def test_only_the_active_laws_runtime_gains_are_tunable(files, law):
    flat = load_param_files([str(CONFIG / f) for f in files])['controller']
    setup = controller_from(flat)
    decls = declarations('controller', setup.platform)
    keys = [k for k in flat.values if decls.get(k) is not None]
    allowed = {k for k in keys if tunable(setup, decls.get(k), k)}
    assert allowed and all(k.startswith(f'gains.{law}.') for k in allowed)
    assert allowed == {k for k in keys if k.startswith(f'gains.{law}.') and decls.get(k).runtime}
    assert not tunable(setup, decls.get('servo_period'), 'servo_period')
    assert not tunable(setup, None, f'gains.{law}.unknown')
