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

"""Adding a robot = one folder + one registration: a test-only platform, defined under tests/platforms (a dual-drive
gantry, ``parasync_stage2``) and registered through the entry-point group ``parasync.platforms`` (its dist-info
beside it), runs every law in-process with both engines and through the node graph, without a file of src/
knowing it (``tests/test_architecture.py`` checks that src/ never names it)."""
import numpy as np
import pytest

import graph_runs as gr
from conftest import CONFIG, PLATFORMS_DIR

STAGE = PLATFORMS_DIR / 'stage2.yaml'
FIELDS = ('t', 'q_meas', 'q_ref', 'qd_ref', 'qdd_ref', 'x_ref', 'xd_ref', 'xdd_ref', 'command', 'applied')


def configs(law: str, *overlays) -> list[str]:
    return [str(STAGE), str(CONFIG / 'laws' / f'{law}.yaml'), *map(str, overlays)]


def test_the_entry_point_registers_the_platform(stage):
    from parasync_core import platforms
    assert 'stage2' in platforms.names() and stage.n_joints == 2 and stage.task_axes == ('Y', 'theta')


@pytest.mark.parametrize('law', ['pd', 'spd', 'spd_tde', 'apd_dc', 'sc_dc', 'sc_tde'])
def test_every_law_runs_on_the_test_platform_with_both_engines_alike(stage, law, tmp_path):
    from parasync_core.setups import load_run
    from parasync_core.sim import runner
    cfg = load_run(configs(law, gr.short_config(tmp_path, 0.5)))
    a, b = runner.run(cfg, 'numpy'), runner.run(cfg, 'numba')
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)
    e = a.q_ref - a.q_meas
    assert np.all(np.abs(e) < 1e-3) and a.meta['cabinet']['trip'] is None     # it tracks: no trip, < 1 mm
    assert a.meta['platform'] == 'stage2'
    assert a.meta['rig'] == {'w': 0.8, 'command_unit': 'N',     # the platform's run_info, the unit, the reference
                             'reference': {k: float(v) for k, v in cfg.plant.trajectory._asdict().items()}}


def test_the_test_platform_runs_through_the_node_graph_equal_to_in_process(stage, tmp_path):
    from parasync_core.sim import runner
    from parasync_record import analysis
    cfgs = configs('sc_dc', gr.short_config(tmp_path, 0.5))
    bag = tmp_path / 'stage2.mcap'
    done = gr.run(bag, cfgs, timeout=300)
    assert done.returncode == 0, done.stdout
    g, r = analysis.load_run(bag), runner.run_files(cfgs, 'numba')
    assert len(g.t) == len(r.t) == 500
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(g, f), getattr(r, f), err_msg=f)
    summary = analysis.analyse(bag)
    assert summary['platform'] == 'stage2' and 'task' in summary
