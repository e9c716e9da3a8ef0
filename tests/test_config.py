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

"""Parameter files → frozen dataclasses; every refusal names file, node and key."""
import numpy as np
import pytest

from parasync_core.params.reader import ConfigError
from parasync_core.setups import load_run

from conftest import CONFIG

BASE = str(CONFIG / 'tapmp_sim.yaml')


def test_default_config_loads_paper_gains_in_si():
    cfg = load_run([BASE])
    g = cfg.controller.values
    assert cfg.controller.law.name == 'sc_dc'
    np.testing.assert_array_equal(g['lambda_p'], [8000, 8000, 8850])
    np.testing.assert_array_equal(g['B'], [0.0005, 8.1, 1.5])
    np.testing.assert_array_equal(cfg.controller.gains.feedback.lambda_p, [8000, 8000, 8850])   # what the law reads
    np.testing.assert_array_equal(cfg.controller.gains.shaper.b, [0.0005, 8.1, 1.5])
    assert cfg.plant.params.servo_period == 1e-4 and cfg.plant.ticks == 25000
    assert cfg.plant.params.lsb == 1e-7
    assert cfg.controller.model.m2 == 1.946      # identified, not the plant's true 2.03
    assert cfg.plant.params.body.m2 == 2.03


def test_law_overlay_overrides_the_base_file():
    assert load_run([BASE, str(CONFIG / 'laws' / 'apd_dc.yaml')]).controller.law.name == 'apd_dc'


@pytest.mark.parametrize('overlay,message', [
    ('plant: {ros__parameters: {viscous: [1.0, 2.0]}}', 'plant.viscous: expected 3 finite numbers ≥ 0 [N·s/m] (one per joint), got [1.0, 2.0]'),
    ('plant: {ros__parameters: {seed: yes}}', 'plant.seed: expected an integer'),   # rcl: a boolean outranks
    ('plant: {ros__parameters: {noise_std: "none"}}',      # rcl would keep BASE's double silently
     "plant.noise_std: 'none' would be ignored by node plant: "),
    ('plant: {ros__parameters: {substeps: 1.0}}',          # …and BASE's integer over this double
     'and ROS 2 keeps an integer over a double (write the key with one type in every file)'),
    ('plant: {ros__parameters: {seed: 3}}\n/**: {ros__parameters: {substeps: 2}}',   # plant outranks /** in BASE
     '/**.substeps: 2 would be ignored by node plant: '),
    ('plant: {ros__parameters: {frobnicate: 1}}', 'plant.frobnicate: unknown parameter'),
    ('plant: {ros__parameters: {start: sideways}}', 'plant.start: expected one of on_trajectory, at_rest'),
    ('controller: {ros__parameters: {law: lqr}}', 'controller.law: expected one of'),
    ('controller: {ros__parameters: {gains: {sc_dc: {D: [200, -1, 200]}}}}',
     'controller.gains.sc_dc.D: expected 3 finite numbers > 0 [1/s] (one per joint), got [200, -1, 200]'),
    ('controller: {ros__parameters: {gains: {sc_dc: {gamma: 1}}}}', 'controller.gains.sc_dc.gamma: unknown parameter'),
    ('controller: {ros__parameters: {servo_period: 2.0e-4}}', 'differs from the plant'),
    ('tracker: {ros__parameters: {a: 1}}', "unknown node section 'tracker'"),
    ('plant: {ros__parameters: {faults: {names: [a], a: {kind: efficiency, motors: [1], value: 1.5}}}}',
     'plant.faults.a.value: expected an efficiency α in (0, 1] (1: no loss), got 1.5'),
    ('plant: {ros__parameters: {faults: {names: [a], a: {kind: efficiency, motors: [1], value: 0.0}}}}',
     'plant.faults.a.value: expected an efficiency α in (0, 1]'),
    ('plant: {ros__parameters: {faults: {names: [a-b], a-b: {kind: load_step}}}}',
     "plant.faults.names: expected a list of strings matching [A-Za-z][A-Za-z0-9_]*, got ['a-b']"),
    ('plant: {a: 1}', "expected exactly one key 'ros__parameters'"),
])
def test_bad_parameters_are_refused_naming_file_node_and_key(tmp_path, overlay, message):
    bad = tmp_path / 'bad.yaml'
    bad.write_text(overlay + '\n')
    with pytest.raises(ConfigError) as exc:
        load_run([BASE, str(bad)])
    assert message in str(exc.value)
    assert 'bad.yaml' in str(exc.value)


def test_experiment_overlay_has_section_6_2_reference_and_eq_42_43_gains():
    sc = load_run([BASE, str(CONFIG / 'tapmp_experiment.yaml'), str(CONFIG / 'laws' / 'sc_dc.yaml')])
    apd = load_run([BASE, str(CONFIG / 'tapmp_experiment.yaml'), str(CONFIG / 'laws' / 'apd_dc.yaml')])
    assert sc.plant.trajectory.frequency == sc.plant.trajectory.b_frequency == 0.18
    assert sc.plant.ticks == 55560
    g = sc.controller.values
    np.testing.assert_array_equal(g['lambda_p'], [3.8, 3.0, 4.0])
    np.testing.assert_array_equal(g['D'], [50, 50, 50])
    np.testing.assert_array_equal(apd.controller.values['kv'], [30, 30, 28])   # eq 43: k_v = Λ_v


@pytest.mark.parametrize('law', ['spd_tde', 'sc_tde'])
def test_tapmp_tde_laws_check_eq_25_at_start_up(tmp_path, law):
    ok = load_run([BASE, str(CONFIG / 'laws' / f'{law}.yaml')])
    assert 0.5 < ok.controller.tde_condition < 1.0        # M̄ = 3 kg against M_q ≈ 6.9 kg at home
    bad = tmp_path / 'bad.yaml'
    bad.write_text(f'controller: {{ros__parameters: {{gains: {{{law}: {{M_bar: [20.0, 3.0, 3.0]}}}}}}}}\n')
    with pytest.raises(ConfigError) as exc:
        load_run([BASE, str(CONFIG / 'laws' / f'{law}.yaml'), str(bad)])
    assert f'bad.yaml: controller.gains.{law}.M_bar' in str(exc.value) and 'eq. 25' in str(exc.value)
