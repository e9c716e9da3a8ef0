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

"""Section 5.2 reference and the Table 1–3 statistics on hand-checked arrays."""
import numpy as np
import pytest

from parasync_core import metrics
from parasync_core.platforms.tapmp import PLATFORM
from parasync_core.platforms.tapmp import kinematics as kin
from parasync_core.platforms.tapmp.trajectory import CircleSine, path


def sample(tr, t):
    """x, ẋ, ẍ of the path kernel at the times ``t``, each (len(t), 3) (or (3,) for a scalar t)."""
    t = np.asarray(t, dtype=float)
    out = np.zeros((3, t.size, 3))
    for k, tk in enumerate(t.reshape(-1).tolist()):
        path(tk, tr, out[0, k], out[1, k], out[2, k])
    return tuple(a.reshape(t.shape + (3,)) for a in out)


def test_circle_sine_starts_at_home_and_follows_section_5_2():
    tr = CircleSine()
    x, xd, _ = sample(tr, 0.0)
    np.testing.assert_allclose(x, [0, 0, 0], atol=1e-18)
    np.testing.assert_allclose(xd, [2 * np.pi * 0.4 * 0.01, 0, 2 * np.pi * 0.4 * np.deg2rad(5)], rtol=1e-14)
    t = np.linspace(0, 2.5, 1001)
    X, Z, B = sample(tr, t)[0].T
    np.testing.assert_allclose(np.hypot(X - 0.0, Z + 0.01), 0.01, rtol=1e-12)
    assert B.max() == pytest.approx(np.deg2rad(5), rel=1e-4)


def test_circle_sine_derivatives_match_finite_differences():
    tr, t, h = CircleSine(circle_phase=0.3, b_phase=1.0, b_frequency=0.7), np.linspace(0, 3, 31), 1e-5
    x, xd, xdd = sample(tr, t)
    np.testing.assert_allclose(xd, (sample(tr, t + h)[0] - sample(tr, t - h)[0]) / (2 * h), atol=1e-9)
    np.testing.assert_allclose(xdd, (sample(tr, t + h)[1] - sample(tr, t - h)[1]) / (2 * h), atol=1e-8)


def test_statistics_on_a_hand_checked_series():
    a = np.array([[1.0, -2.0], [3.0, 2.0], [-1.0, 0.0], [1.0, 4.0]])
    np.testing.assert_allclose(metrics.mae(a), [1.5, 2.0])
    np.testing.assert_allclose(metrics.rmse(a), [np.sqrt(3.0), np.sqrt(6.0)])
    # column 0: mean 1, squared deviations 0, 4, 4, 0 → STD = √(8/3) with N − 1 (MATLAB's std)
    # column 1: mean 1, squared deviations 9, 1, 1, 9 → STD = √(20/3)
    np.testing.assert_allclose(metrics.std(a), [np.sqrt(8 / 3), np.sqrt(20 / 3)])


def test_reduction_percent_reproduces_table_1_row():
    apd, sc = np.array([6.87, 12.53, 5.87]), np.array([2.74, 2.85, 2.89])
    np.testing.assert_allclose(metrics.reduction_percent(apd, sc), [60.12, 77.25, 50.77], atol=0.01)


def test_error_series_tracking_sync_and_task_errors():
    x_ref = np.array([[0.001, -0.002, 0.01], [0.0, 0.0, 0.0]])
    q_ref = np.array([kin.inverse(*x, 0.09) for x in x_ref])
    q = q_ref - np.array([[1e-6, 2e-6, 4e-6], [0, 0, 0]])
    task = PLATFORM.task_errors(x_ref, q, {'L1': 0.09})              # x_d − FK(q), the platform's task errors
    es = metrics.error_series(np.array([0, 1e-4]), q_ref, q, task)
    np.testing.assert_allclose(es.tracking[0], [1e-6, 2e-6, 4e-6], atol=1e-18)
    np.testing.assert_allclose(es.synchronization[0], [-1e-6, -2e-6, 3e-6], atol=1e-18)
    np.testing.assert_allclose(es.task[0], x_ref[0] - np.array(kin.forward(*q[0], 0.09)), atol=1e-18)
    np.testing.assert_allclose(es.task[1], 0, atol=1e-18)
