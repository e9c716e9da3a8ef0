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

"""The plant's non-idealities, each on its own (000 Section 6.1 rig: 10 kHz, 100 nm grating)."""
import math

import numpy as np

from parasync_core import kernels
from parasync_core.platforms.tapmp import PLATFORM
from parasync_core.platforms.tapmp import dynamics as dyn
from parasync_core.platforms.tapmp import kinematics as kin
from parasync_core.platforms.tapmp.params import IDENTIFIED
from parasync_core.sim import actuation
from parasync_core.sim import plant as pl

#: an ideal plant around the identified body: every non-ideality off (zero), as the cases below switch them on
BASE = dict(body=dyn.body(**IDENTIFIED, exact=True), servo_period=1e-4, substeps=1, delay=(0,) * 3, gain=(1.0,) * 3,
            limit=(math.inf,) * 3, ratio=(1.0,) * 3, viscous=(0.0,) * 3, coulomb=(0.0,) * 3, coulomb_velocity=1e-4,
            lsb=0.0, noise_std=0.0)
X0 = np.array([0.001, -0.002, 0.01])


def params(**kw):
    return pl.plant_params(**{**BASE, **kw})


def run():
    """The plant's kernels bound to the TAPMP, run by CPython."""
    return kernels.build('numpy', {'measure': pl.measure_entry, 'transition': pl.transition_entry},
                         PLATFORM.kernels, 'tapmp_plant')


def state(p, x0, xd0=np.zeros(3)):
    return pl.new_state(p, x0, xd0, PLATFORM.workspace)


def measure(s, p, z=np.zeros(3)):
    q = np.empty(3)
    run()['measure'](s.handle('numpy'), p.handle('numpy'), np.asarray(z, dtype=float), q)
    return q


def transition(s, p, u):
    run()['transition'](s.handle('numpy'), p.handle('numpy'), np.asarray(u, dtype=float),
                        pl.new_drive(3).handle('numpy'))


def ik(x, L1):
    return np.array(kin.inverse(*x, L1))


def energy(y, b):
    """½ ẋᵀ M ẋ + mp g Z [J] (eq. 5, 6, 9), M the exact mass matrix (eq. 12) of the body ``b`` (a plant's
    ``p.body``)."""
    assert b.exact
    x, xd = y[:3], y[3:]
    J, M = np.zeros(9), np.zeros(9)
    kin.jacobian(math.cos(x[2]), math.sin(x[2]), b.L1, J)
    dyn.mass_coriolis(math.cos(x[2]), math.sin(x[2]), xd[2], b, J, M)
    return float(0.5 * xd @ M.reshape(3, 3) @ xd + b.mp * b.g * x[1])


def test_encoder_quantizes_to_the_grating_lsb():
    p = params(lsb=1e-7)
    q = measure(state(p, X0), p)
    np.testing.assert_allclose(q / 1e-7, np.round(q / 1e-7), atol=1e-9)
    assert np.max(np.abs(q - ik(X0, p.body.L1))) <= 0.5e-7 + 1e-15


def test_noise_is_seeded_and_has_the_configured_std():
    p = params(noise_std=1e-6)
    s = state(p, X0)

    def draw(seed):
        noise = pl.NoiseStream(seed, 3)
        return np.array([measure(s, p, noise.tick()) for _ in range(4000)])
    a, b, c = draw(5), draw(5), draw(6)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert abs(np.std(a - ik(X0, p.body.L1), axis=0).mean() - 1e-6) < 5e-8
    # a block of the stream is the same numbers as tick after tick (in-process runner and plant node alike)
    ticks = pl.NoiseStream(5, 3)
    np.testing.assert_array_equal(pl.NoiseStream(5, 3).block(10), [ticks.tick() for _ in range(10)])


def test_command_delay_applies_each_command_d_ticks_later():
    p = params(delay=(2, 2, 2))
    s = state(p, X0)
    applied = []
    for k in range(5):
        transition(s, p, np.full(3, float(k + 1)))
        applied.append(s.applied[0])
    assert applied == [0.0, 0.0, 1.0, 2.0, 3.0]


def test_amplifier_saturates_and_scales_commands():
    p = params(limit=(10.0, 20.0, 30.0), gain=(2.0,) * 3)
    u = [100.0, -4.0, -100.0]
    np.testing.assert_array_equal([actuation.amplifier(u[i], i, p.view) for i in range(3)], [10.0, -8.0, -30.0])


def test_friction_opposes_motion_with_viscous_and_smooth_coulomb_parts():
    # the kernel gives the resisting force c_v q̇ + F_c tanh(q̇ / v_s); the equations of motion subtract it
    p = params(viscous=(2.0, 2.0, 2.0), coulomb=(0.5, 0.5, 0.5), coulomb_velocity=1e-4)
    qd = [0.01, -0.01, 0.0]
    f = np.array([actuation.friction(qd[i], i, p.view) for i in range(3)])
    np.testing.assert_allclose(f, [0.02 + 0.5 * np.tanh(100), -0.02 - 0.5 * np.tanh(100), 0.0], rtol=1e-14)
    # … so it opposes the motion: a platform sliding along X without motor force is braked by it
    s = state(p, X0, np.array([0.01, 0.0, 0.0]))
    out = np.zeros(6)
    dyn.derivative(s.view, p.view, s.y, out)
    frictionless = params()
    out0 = np.zeros(6)
    dyn.derivative(state(frictionless, X0, np.array([0.01, 0.0, 0.0])).view, frictionless.view, s.y, out0)
    assert out[3] < out0[3]


def test_rk4_converges_at_fourth_order_with_substeps():
    def final(substeps, ts):
        p = params(servo_period=ts, substeps=substeps)
        s = state(p, X0, np.array([0.05, 0.02, 0.5]))
        hold = np.array([3.0, -2.0, 1.0])
        for _ in range(int(round(0.02 / ts))):
            transition(s, p, hold)
        return s.y[:3].copy()
    exact = final(16, 1e-3)
    e1, e2 = np.abs(final(1, 1e-3) - exact).max(), np.abs(final(2, 1e-3) - exact).max()
    assert 10 < e1 / e2 < 22  # 2⁴ = 16


def test_friction_dissipates_energy_of_unforced_motion():
    p = params(viscous=(5.0, 5.0, 5.0), body=dyn.body(**{**IDENTIFIED, 'g': 0.0}, exact=True))
    s = state(p, X0, np.array([0.1, 0.0, 0.0]))
    e0 = energy(s.y, p.body)
    for _ in range(1000):
        transition(s, p, np.zeros(3))
    assert energy(s.y, p.body) < 0.9 * e0
