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

"""Start-up: a flying start (``start: on_trajectory``) begins with every history on the motion, no kick; a start
from rest (``at_rest``) begins with every history empty. Tick 0 by hand (000 eq. 13–14, 24–26, 38; 001 eq. 19–22)."""
import dataclasses
import math

import numpy as np
import pytest

from parasync_core.control.controller import Controller, Reference
from parasync_core.params.reader import ConfigError
from parasync_core.platforms.tapmp import kinematics as kin
from parasync_core.setups import load_run
from parasync_core.sim import runner
from parasync_core.sim.reference import reading_before

from conftest import CONFIG
from test_engines import overlay

TAPMP = [str(CONFIG / 'tapmp_sim.yaml')]
PAR4 = [str(CONFIG / 'par4_sim.yaml'), str(CONFIG / 'par4' / 'case1.yaml')]
IDEAL_ENCODERS = {'encoder_lsb': 0.0, 'noise_std': 0.0}
# the identified model the controller keeps (config/tapmp_sim.yaml controller.model, 000 Section 5.1), eq. 13
MP, M1, M2, M3, IY, L1, G = 1.835, 4.776, 1.946, 4.775, 7.768e-3, 0.09, 9.8


def tapmp_run(tmp_path, law: str, start: str, ticks: int = 3):
    files = TAPMP + [str(CONFIG / 'laws' / f'{law}.yaml'),
                     overlay(tmp_path, f'{law}_{start}', {'/**': {'start': start, 'duration': ticks * 1e-4},
                                                          'plant': IDEAL_ENCODERS})]
    return load_run(files), runner.run(load_run(files), 'numpy')


def tapmp_feedforward(xd, xdd, Bd: float) -> np.ndarray:
    """u_d = J⁻ᵀ (M ẍ_d + C(x, ẋ) ẋ_d + G) at the home pose (B = 0) with eq. 13 as printed: M = [[mp + m1 + m2 +
    m3, 0, k], [0, mp + 2m1/3, 0], [k, 0, Iy + 2 m1 L1²/3]], k = 2√3 m1 L1 / 3, C's third column (0, k Ḃ, 0),
    G = (0, mp g, 0); J⁻ᵀ from eq. 14: u_X = f1 + f2 + f3, u_Z = (√3/3)(f1 − f3), u_B = (L1/3)(f1 + f3) − (2L1/3) f2
    at B = 0, i.e. Jᵀ = [[1, 1, 1], [√3/3, 0, −√3/3], [L1/3, −2L1/3, L1/3]] (kinematics.jacobian)."""
    k = 2 * math.sqrt(3) * M1 * L1 / 3
    M = np.array([[MP + M1 + M2 + M3, 0, k], [0, MP + 2 * M1 / 3, 0], [k, 0, IY + 2 * M1 * L1 * L1 / 3]])
    u = M @ xdd + np.array([0.0, k * Bd, 0.0]) * xd[2] + np.array([0.0, MP * G, 0.0])
    J = np.zeros(9)
    kin.jacobian(1.0, 0.0, L1, J)
    return np.linalg.solve(J.reshape(3, 3).T, u)


@pytest.mark.parametrize('law,kv', [('apd_dc', [150.0, 158.5, 108.5]), ('sc_dc', [150.0, 158.5, 108.5])])
def test_a_flying_start_commands_the_steady_feedforward_on_tick_0(tmp_path, law, kv):
    """e(0) = 0 (ideal encoders on the trajectory), ė(0) = ½ Ts q̈_d(0): the backward difference's half-period lag
    on the steady motion, the same on every later tick. So c = ∫c = 0 and both laws give k_v ė + u_d (SC–DC:
    Λv(ė_c + D e_c) + Λp c + u_d with e_c = 0, ė_c = ė); u_d of eq. 26 at ẋ = the measured motion."""
    cfg, ts = tapmp_run(tmp_path, law, 'on_trajectory')
    assert np.all(ts.q_ref[0] == ts.q_meas[0])
    f, A, fB, r = 0.4, math.radians(5.0), 0.4, 0.01
    xd = np.array([2 * math.pi * f * r, 0.0, 2 * math.pi * fB * A])           # ẋ_d(0): X = r sin, Z = cZ + r cos
    xdd = np.array([0.0, -r * (2 * math.pi * f) ** 2, 0.0])                   # ẍ_d(0)
    np.testing.assert_allclose(ts.xd_ref[0], xd, rtol=1e-14)
    np.testing.assert_allclose(ts.xdd_ref[0], xdd, rtol=1e-14, atol=1e-15)
    ed = 0.5e-4 * ts.qdd_ref[0]
    expected = np.array(kv) * ed + tapmp_feedforward(xd, xdd, xd[2])
    np.testing.assert_allclose(ts.command[0], expected, rtol=0, atol=1e-5)   # Ḃ(0) = Ḃ_d to O(Ts²): < 1e-5 N
    np.testing.assert_allclose(ts.command[0], [15.32, 0.0, -15.32], atol=5e-3)
    assert np.all(ts.applied[0] == ts.command[0])        # the delay line held the first command (1 tick delay)
    assert np.max(np.abs(ts.command[1] - ts.command[0])) < 0.1   # tick 1 goes on from there: no kick to undo


def test_a_start_from_rest_starts_every_history_at_rest(tmp_path):
    """From rest the plant stands at the first pose and the differentiator starts from rest: ė(0) = q̇_d(0),
    C(x, ẋ) = 0 (ẋ = 0), and the delay line is empty — the amplifiers give nothing over the first period."""
    cfg, ts = tapmp_run(tmp_path, 'apd_dc', 'at_rest')
    assert np.all(ts.q_ref[0] == ts.q_meas[0])
    expected = np.array([150.0, 158.5, 108.5]) * ts.qd_ref[0] + tapmp_feedforward(ts.xd_ref[0], ts.xdd_ref[0], 0.0)
    np.testing.assert_allclose(ts.command[0], expected, rtol=0, atol=1e-9)
    np.testing.assert_allclose(ts.command[0], [20.78, 3.98, -11.34], atol=5e-3)   # the kick a flying start avoids
    assert np.all(ts.applied[0] == 0.0) and np.all(ts.applied[1] == ts.command[0])


def test_the_differentiator_of_a_flying_start_shows_the_steady_motion():
    """start_history: q_(−1), q_(−2) on the reference's Taylor polynomial through q_0, so the first differences
    are q̇_0 = q̇_d − ½ Ts q̈_d, q̈_0 = q̈_d (to rounding); from rest both are 0."""
    for start, qd, qdd in (('on_trajectory', None, None), ('at_rest', 0.0, 0.0)):
        cfg = load_run(TAPMP + [str(CONFIG / 'laws' / 'pd.yaml')])
        c = Controller(dataclasses.replace(cfg.controller, start=start), 'numpy')
        q0, v, a = np.array([0.02, -0.01, 0.03]), np.array([0.05, -0.02, 0.01]), np.array([0.3, 0.1, -0.2])
        z = np.zeros(3)
        c.step(q0, Reference(q0, v, a, z, z, z), 1e-4)
        want_qd = v - 0.5e-4 * a if qd is None else np.zeros(3)
        want_qdd = a if qdd is None else np.zeros(3)
        np.testing.assert_allclose(c.state.qd, want_qd, rtol=0, atol=1e-12)
        np.testing.assert_allclose(c.state.qdd, want_qdd, rtol=0, atol=1e-7)   # ulp(q)/Ts² ≈ 1e-9 m/s²
        assert c.state.counters[2] == 0                                       # seeded once, on tick 0 only
    assert reading_before(1.0, 2.0, 4.0, 0.5) == 1.0 - 1.0 + 0.5


def test_par4_spd_tde_starts_with_the_nominal_models_command_as_its_tau_history(tmp_path):
    """001 eq. 19–22 on tick 0 of a flying start: τ_(−1) = u_d, the nominal model's command at the first reading
    (what APD–DC's compensation computes for the same reading), q̈_(−1) = q̈_d, so τ(0) = M̄ K_P* E + M̄ K_D* Ė +
    M̄ (q̈_d − q̈_0) + u_d with q̈_0 = q̈_d. From rest τ_(−1) = 0, as 001 starts its estimation."""
    files = PAR4 + [str(CONFIG / 'laws' / 'spd_tde.yaml'), overlay(tmp_path, 'short', {'/**': {'duration': 0.02}})]
    ts = runner.run(load_run(files), 'numpy')
    q0, qd, qdd = ts.q_meas[0], ts.qd_ref[0], ts.qdd_ref[0]
    e = ts.q_ref[0] - q0
    ed = qd - (q0 - np.array([reading_before(*v, 0.005) for v in zip(q0, qd, qdd)])) / 0.005
    S = np.eye(4) + 0.15 * np.array([[1, -1, 0, 0], [0, 1, -1, 0], [0, 0, 1, -1], [-1, 0, 0, 1.0]])   # β* (eq. 13)
    M_bar, kp, kd = 0.0048, np.array([525, 525, 518.75, 512.5]), np.array([50, 50, 49.375, 48.75])
    feedback = M_bar * (kp * (S @ e) + kd * (S @ ed))
    apd = load_run(PAR4 + [str(CONFIG / 'laws' / 'apd_dc.yaml')]).controller
    model = Controller(apd, 'numpy')
    model.step(q0, Reference(ts.q_ref[0], qd, qdd, ts.x_ref[0], ts.xd_ref[0], ts.xdd_ref[0]), 0.005)
    np.testing.assert_allclose(ts.command[0], feedback + model.state.comp, rtol=0, atol=1e-9)
    np.testing.assert_allclose(ts.command[0], ts.command[1], atol=0.05)     # no jump from 0 to the steady τ (the
    # friction the nominal model lacks, 1 N·m = 0.09 V, is picked up from tick 1 on)
    at_rest = runner.run(load_run(files + [overlay(tmp_path, 'rest', {'/**': {'start': 'at_rest'}})]), 'numpy')
    assert np.max(np.abs(at_rest.command[0])) < 0.5 * np.min(np.abs(model.state.comp))   # N̂(0) = 0: no gravity


def test_the_start_is_one_shared_key_plant_and_controller_agree_on(tmp_path):
    bad = overlay(tmp_path, 'bad', {'plant': {'start': 'at_rest'}})
    with pytest.raises(ConfigError, match='differs from the plant'):
        load_run(TAPMP + [str(CONFIG / 'laws' / 'sc_dc.yaml'), bad])
    at_rest = overlay(tmp_path, 'ok', {'/**': {'start': 'at_rest'}})
    cfg = load_run(TAPMP + [str(CONFIG / 'laws' / 'sc_dc.yaml'), at_rest])
    assert cfg.plant.start == cfg.controller.start == 'at_rest' and not cfg.plant.params.flying
