"""The plant's non-idealities, each on its own (000 Section 6.1 rig: 10 kHz, 100 nm grating)."""
import dataclasses

import numpy as np

from parasync_core import plant as pl
from parasync_core.tapmp import dynamics as dyn
from parasync_core.tapmp import kinematics as kin

BASE = pl.PlantParams()
X0 = np.array([0.001, -0.002, 0.01])


def params(**kw):
    return dataclasses.replace(BASE, **kw)


def test_encoder_quantizes_to_the_grating_lsb():
    p = params(encoder_lsb=1e-7)
    q = pl.measure(pl.initial_state(p, X0), np.random.default_rng(0), p)
    np.testing.assert_allclose(q / 1e-7, np.round(q / 1e-7), atol=1e-9)
    assert np.max(np.abs(q - kin.inverse(X0, p.body.L1))) <= 0.5e-7 + 1e-15


def test_noise_is_seeded_and_has_the_configured_std():
    p = params(noise_std=1e-6)
    s = pl.initial_state(p, X0)
    draw = lambda seed: np.array([pl.measure(s, r, p) for r in [np.random.default_rng(seed)] for _ in range(4000)])
    a, b, c = draw(5), draw(5), draw(6)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert abs(np.std(a - kin.inverse(X0, p.body.L1), axis=0).mean() - 1e-6) < 5e-8


def test_command_delay_applies_each_command_d_ticks_later():
    p = params(command_delay=2)
    s = pl.initial_state(p, X0)
    applied = []
    for k in range(5):
        s = pl.transition(s, np.full(3, float(k + 1)), p)
        applied.append(s.applied[0])
    assert applied == [0.0, 0.0, 1.0, 2.0, 3.0]


def test_amplifier_saturates_and_scales_commands():
    p = params(force_limit=(10.0, 20.0, 30.0), force_per_command_unit=2.0)
    np.testing.assert_array_equal(pl.motor_force(np.array([100.0, -4.0, -100.0]), p), [10.0, -8.0, -30.0])


def test_friction_opposes_motion_with_viscous_and_smooth_coulomb_parts():
    p = params(viscous=(2.0, 2.0, 2.0), coulomb=(0.5, 0.5, 0.5), coulomb_velocity=1e-4)
    f = pl.friction(np.array([0.01, -0.01, 0.0]), p)
    np.testing.assert_allclose(f, [-0.02 - 0.5 * np.tanh(100), 0.02 + 0.5 * np.tanh(100), 0.0], rtol=1e-14)


def test_rk4_converges_at_fourth_order_with_substeps():
    def final(substeps, ts):
        p = params(servo_period=ts, substeps=substeps)
        s = pl.initial_state(p, X0, np.array([0.05, 0.02, 0.5]))
        hold = np.array([3.0, -2.0, 1.0])
        for _ in range(int(round(0.02 / ts))):
            s = pl.transition(s, hold, p)
        return s.x
    exact = final(16, 1e-3)
    e1, e2 = np.abs(final(1, 1e-3) - exact).max(), np.abs(final(2, 1e-3) - exact).max()
    assert 10 < e1 / e2 < 22  # 2⁴ = 16


def test_friction_dissipates_energy_of_unforced_motion():
    p = params(viscous=(5.0, 5.0, 5.0), body=dyn.TapmpParams(g=0.0))
    s = pl.initial_state(p, X0, np.array([0.1, 0.0, 0.0]))
    e0 = dyn.energy(s.x, s.xd, p.body)
    for _ in range(1000):
        s = pl.transition(s, np.zeros(3), p)
    assert dyn.energy(s.x, s.xd, p.body) < 0.9 * e0
