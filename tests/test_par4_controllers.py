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

"""PD, SPD and SPD–TDE on four joints, by hand (001 eq. 11–23, Table 2 gains in V/rad), and eq. 25 at start-up."""
import dataclasses

import numpy as np
import pytest

from parasync_core.control.compensation import tde_condition
from parasync_core.control.controller import Controller, Reference
from parasync_core.params.reader import ConfigError
from parasync_core.platforms.par4 import dynamics as dyn
from parasync_core.platforms.par4 import kinematics as kin
from parasync_core.setups import load_run

from conftest import CONFIG

DT = 0.005
BASE = str(CONFIG / 'par4_sim.yaml')
KP, KD = np.array([55, 55, 53.5, 40.0]), np.array([0.5, 0.5, 0.45, 0.25])
T = np.array([[1, -1, 0, 0], [0, 1, -1, 0], [0, 0, 1, -1], [-1, 0, 0, 1.0]])   # eq. 12


def controller(law, start='at_rest'):
    """The configured ``law``, from rest unless ``start`` says otherwise (the hand computations of the first tick
    below are those of a start from rest)."""
    setup = load_run([BASE, str(CONFIG / 'laws' / f'{law}.yaml')]).controller
    return Controller(dataclasses.replace(setup, start=start), 'numpy')


def ref(q, qd=(0, 0, 0, 0), qdd=(0, 0, 0, 0)):
    z = np.zeros(4)
    return Reference(np.array(q, float), np.array(qd, float), np.array(qdd, float), z, z, z)


def test_pd_two_ticks():
    c = controller('pd')
    qd_ref = np.array([0.01, 0.0, -0.02, 0.005])
    e0 = np.array([2e-3, -1e-3, 5e-4, 3e-3])
    u0 = c.step(np.zeros(4), ref(e0, qd_ref), DT)                # q̇ = 0 on the first tick
    np.testing.assert_allclose(u0, KP * e0 + KD * qd_ref, rtol=1e-12)
    q1 = np.array([1e-4, 2e-4, -1e-4, 0.0])
    u1 = c.step(q1, ref(e0, qd_ref), DT)
    np.testing.assert_allclose(u1, KP * (e0 - q1) + KD * (qd_ref - q1 / DT), rtol=1e-12)


def test_spd_couples_adjacent_joints_in_the_ring():
    c = controller('spd')
    beta = 0.4                                                   # Remark 3's choice (config)
    e = np.array([2e-3, -1e-3, 5e-4, 3e-3])
    es = np.array([e[0] - e[1], e[1] - e[2], e[2] - e[3], e[3] - e[0]])       # eq. 11, joint 4 back to joint 1
    np.testing.assert_allclose(T @ e, es)
    E = e + beta * es                                            # eq. 13
    np.testing.assert_allclose(c.step(np.zeros(4), ref(e), DT), KP * E, rtol=1e-12, atol=1e-15)  # eq. 17, Ė = 0


def test_spd_tde_three_ticks_with_previous_command_and_backward_acceleration():
    c = controller('spd_tde')
    M, kp, kd, beta = 0.0048, np.array([525, 525, 518.75, 512.5]), np.array([50, 50, 49.375, 48.75]), 0.15
    S = np.eye(4) + beta * T                                     # eq. 14
    qd_ref, qdd_ref = np.array([0.01, 0.0, -0.02, 0.005]), np.array([0.1, -0.05, 0.0, 0.02])
    e0 = np.array([2e-3, -1e-3, 5e-4, 3e-3])
    r = ref(e0, qd_ref, qdd_ref)
    qs = [np.zeros(4), np.array([1e-4, 2e-4, -1e-4, 0.0]), np.array([3e-4, 3e-4, -3e-4, 1e-4])]
    u_prev = np.zeros(4)
    for k, q in enumerate(qs):
        qd = (q - qs[k - 1]) / DT if k else np.zeros(4)
        qdd = (q - 2 * qs[k - 1] + qs[k - 2]) / DT ** 2 if k > 1 else np.zeros(4)
        E, Ed = S @ (e0 - q), S @ (qd_ref - qd)
        expected = M * (qdd_ref + kd * Ed + kp * E) + u_prev - M * qdd      # eq. 19–22
        u = c.step(q, r, DT)
        np.testing.assert_allclose(u, expected, rtol=1e-12, atol=1e-15)
        u_prev = u


def test_tde_sees_the_command_clipped_at_the_amplifier_input_range():
    c = controller('spd_tde')
    u = c.step(np.zeros(4), ref([50.0, 0, 0, 0], qdd=[1e6, 0, 0, 0]), DT)
    assert u[0] == 8.0 and c.previous_command[0] == 8.0


def test_eq_25_holds_for_table_2_and_refuses_a_bad_m_bar(tmp_path):
    cfg = load_run([BASE, str(CONFIG / 'laws' / 'spd_tde.yaml')])
    assert 0.75 < cfg.controller.tde_condition < 0.8         # M̄ = 0.0048 V·s²/rad (Table 2's × 8): holds
    bad = tmp_path / 'bad.yaml'
    bad.write_text('controller: {ros__parameters: {law: spd_tde, gains: {spd_tde: {M_bar: [0.05, 0.05, 0.05, 0.05]}}}}\n')
    with pytest.raises(ConfigError) as exc:
        load_run([BASE, str(bad)])
    msg = str(exc.value)
    assert 'bad.yaml: controller.gains.spd_tde.M_bar' in msg and 'eq. 25' in msg


def test_tde_condition_is_the_spectral_norm_of_i_minus_m_inverse_m_bar():
    model = dyn.model()
    M = dyn.command_mass_matrix(model, np.array([0.0, -0.04, -0.5, 0.0]))
    M_bar = np.full(4, 0.0006)
    Q = np.eye(4) - np.linalg.inv(M) @ np.diag(M_bar)
    assert tde_condition(M, M_bar) == pytest.approx(np.linalg.svd(Q, compute_uv=False)[0], rel=1e-12)
    assert tde_condition(M, 2.2 * np.diag(M)) > 1.0                    # M̄ beyond 2M: outside the condition


def test_par4_parameter_files_load_and_refuse_what_does_not_belong(tmp_path):
    cfg = load_run([BASE, str(CONFIG / 'par4' / 'case3.yaml'), str(CONFIG / 'laws' / 'pd.yaml')])
    assert cfg.plant.platform.name == 'par4' and cfg.plant.ticks == 8000 and cfg.plant.scenario == 'case3'
    assert cfg.reference.geometry == kin.Geometry.of(cfg.plant.params.field('body').field('geometry'))
    assert len(cfg.controller.values['kp']) == 4 and cfg.controller.gains.feedback.kp.size == 4
    faults = {(f.start, f.motors, f.value) for f in cfg.plant.safety.faults}
    assert faults == {(10.0, (1,), 0.85), (15.0, (2,), 0.75), (15.0, (3,), 0.8), (30.0, (4,), 0.75)}
    assert load_run([BASE, str(CONFIG / 'par4' / 'case2.yaml')]).plant.params.body.body.payload == 2.0
    for overlay, message in [
        ('plant: {ros__parameters: {force_limit: [1, 1, 1]}}', 'plant.force_limit: unknown parameter'),
        ('plant: {ros__parameters: {viscous: [1.0, 2.0, 3.0]}}',
         'plant.viscous: expected 4 finite numbers ≥ 0 [N·m·s/rad] (one per joint)'),
        ('plant: {ros__parameters: {command_delay: [0.0, 0.0, 0.5, 1.0]}}',   # rcl keeps BASE's integers
         'plant.command_delay: [0.0, 0.0, 0.5, 1.0] would be ignored by node plant'),
        ('plant: {ros__parameters: {command_delay: [0.0, 0.0, 1.0, 1.0]}}',
         'ROS 2 keeps a list of integers over a list of doubles'),
        ('plant: {ros__parameters: {command_delay: [0, 0, 0.5, 1]}}',      # rcl: one type per list
         'plant.command_delay: a list must hold values of one type'),
        ('plant: {ros__parameters: {body: {elbow_fraction: 1.5}}}',
         'plant.body.elbow_fraction: expected a finite number 0 … 1'),
        ('/**: {ros__parameters: {trajectory: {center: [0.0, 0.0, -0.2]}}}', 'trajectory.center: expected a circle'),
        ('/**: {ros__parameters: {platform: delta}}', "platform: unknown platform 'delta' (registered: tapmp, par4)"),
    ]:
        bad = tmp_path / 'bad.yaml'
        bad.write_text(overlay + '\n')
        with pytest.raises(ConfigError) as exc:
            load_run([BASE, str(bad)])
        assert message in str(exc.value) and 'bad.yaml' in str(exc.value), (overlay, str(exc.value))


def test_the_tapmp_default_is_untouched_by_the_platform_key():
    cfg = load_run([str(CONFIG / 'tapmp_sim.yaml')])
    assert cfg.plant.platform.name == 'tapmp' and cfg.controller.gains.limit.size == 3
    assert dataclasses.replace(cfg.reference).platform.name == 'tapmp'
