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

"""Every controller on both platforms (issue 4, item 8): short in-process cells → bags → the comparison matrix."""
import numpy as np
import pytest

from parasync_core.control.controller import Controller, Reference
from parasync_core.platforms.par4 import dynamics as dyn
from parasync_core.platforms.par4 import kinematics as kin
from parasync_core.setups import load_run
from parasync_core.sim import runner
from parasync_record import matrix
from parasync_record.export import write_timeseries_bag

from conftest import CONFIG

LAWS = ('pd', 'spd', 'spd_tde', 'apd_dc', 'sc_dc', 'sc_tde')
PLATFORMS = {'tapmp': ('tapmp_sim.yaml', 0.05), 'par4': ('par4_sim.yaml', 4.0)}


def test_par4_dynamics_compensation_at_rest_is_the_gravity_hold_in_volts():
    cfg = load_run([str(CONFIG / 'par4_sim.yaml'), str(CONFIG / 'laws' / 'apd_dc.yaml')])
    c = Controller(cfg.controller, 'numpy')
    m = cfg.controller.model.view
    P = np.array([0.0, -0.04, -0.5, 0.0])
    q = np.zeros(4)
    kin.inverse(P, m.geometry, q)
    u = c.step(q, Reference(q, np.zeros(4), np.zeros(4), P, np.zeros(4), np.zeros(4)), 0.005)
    _, A, b, _, _, _ = dyn._terms(m, P)
    J = -np.linalg.solve(A, np.diag(b))                                             # eq. 7: Ṗ = J q̇
    hold = np.array([dyn.joint_gravity(qi, dyn.gravity_moment(m)) for qi in q]) + J.T @ [
        0, 0, dyn.platform_mass(m.body) * m.body.g, 0]
    np.testing.assert_allclose(u, hold / dyn.arm_torque_per_volt(m.drive), rtol=1e-9)   # e = ė = 0: compensation only
    np.testing.assert_allclose(c.state.pose, P, atol=1e-12)                              # FK of the encoders


@pytest.fixture(scope='module')
def cells(tmp_path_factory):
    out = tmp_path_factory.mktemp('matrix')
    bags = []
    for platform, (base, duration) in PLATFORMS.items():
        short = out / f'{platform}_short.yaml'
        short.write_text(f'/**: {{ros__parameters: {{duration: {duration}}}}}\n')
        for law in LAWS:
            ts = runner.run_files([str(CONFIG / base), str(CONFIG / 'laws' / f'{law}.yaml'), str(short)], 'numba')
            bags.append(write_timeseries_bag(ts, out / f'{platform}_{law}.mcap', law))
    return matrix.write_matrix(bags, out / 'matrix'), out


def test_every_law_runs_on_both_platforms_into_one_matrix(cells):
    res, out = cells
    got = {(c['platform'], c['law']): c for c in res['cells']}
    assert set(got) == {(p, law) for p in PLATFORMS for law in LAWS}
    for (platform, law), c in got.items():
        assert np.isfinite(c['tracking']) and np.isfinite(c['synchronization']), (platform, law)
    md = (out / 'matrix' / 'matrix.md').read_text(encoding='utf-8')
    assert '| Controller | tapmp default [µm] | par4 case1 [deg] |' in md
    for label in ('PD', 'SPD', 'SPD–TDE', 'APD–DC', 'SC–DC', 'SC–TDE'):
        assert f'| {label} |' in md
    assert (out / 'matrix' / 'matrix.csv').read_text().count('\n') == 1 + len(got)


def test_model_and_tde_compensation_beat_plain_pd_on_both_platforms(cells):
    got = {(c['platform'], c['law']): c['tracking'] for c in cells[0]['cells']}
    for platform in PLATFORMS:
        for law in ('apd_dc', 'sc_dc', 'spd_tde', 'sc_tde'):
            assert got[platform, law] < got[platform, 'pd'], (platform, law, got)
