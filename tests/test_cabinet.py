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

"""The cabinet's supervision and fault injection: each trip at the expected tick with the expected event."""
import numpy as np
import pytest

from parasync_core.params.reader import ConfigError
from parasync_core.setups import load_run
from parasync_core.sim import runner
from parasync_core.sim.cabinet import Cabinet, Fault, SafetyParams, cabinet_params, dac

from conftest import CONFIG

TS = 1e-4


def cab(**kw):
    return Cabinet(SafetyParams.off(3, **kw), 3, TS, 1e-7)


def events(c, kind):
    return [e for e in c.events if e['event'] == kind]


def drive(c, k, command):
    """The cabinet's answer to tick k's command: (u, a copy of its Drive struct, valid after the next call)."""
    u, d = c.drive(k, command)
    return u, d.copy()


def healthy(d):
    """The plain, healthy drive: amplifiers enabled, not braking, full efficiency, no external load."""
    return list(d.flags) == [1.0, 0.0] and np.all(d.efficiency == 1.0) and not d.load.any()


def test_watchdog_disables_after_n_periods_without_a_valid_command_and_holds_the_last_one():
    c = cab(watchdog_ticks=3, disabled='brake', brake_damping=(50.0, 50.0, 50.0))
    u, d = c.drive(0, np.array([1.0, 2.0, 3.0]))
    assert healthy(d) and list(u) == [1.0, 2.0, 3.0]
    u1, _ = c.drive(1, None)
    u2, _ = c.drive(2, None)
    np.testing.assert_array_equal(u2, [1.0, 2.0, 3.0])           # zero-order hold while the watchdog counts
    assert c.enabled
    u3, d3 = c.drive(3, None)                                     # third missing period: trip
    assert not c.enabled and c.trip == 'watchdog'
    assert events(c, 'amplifiers_disabled')[0]['tick'] == 3
    assert list(d3.flags) == [0.0, 1.0] and list(d3.damping) == [50.0] * 3 and not u3.any()   # disabled, braking


def test_nan_command_is_rejected_never_integrated_and_trips():
    c = cab()
    c.drive(0, np.array([1.0, 1.0, 1.0]))
    u, d = c.drive(1, np.array([np.nan, 0.0, np.inf]))
    assert not c.enabled and c.trip == 'invalid_command'
    assert np.all(np.isfinite(u)) and not u.any() and d.flags[0] == 0.0
    assert events(c, 'command_rejected')[0]['tick'] == 1


def test_fatal_following_error_and_warning_levels():
    c = cab(following_warning=(1e-6,) * 3, following_fatal=(1e-5,) * 3)
    c.read(0, np.zeros(3), np.array([0.0, 2e-6, 0.0]))
    assert [e['motor'] for e in events(c, 'following_error_warning')] == [2] and c.enabled
    c.read(1, np.zeros(3), np.array([0.0, 3e-6, 0.0]))      # warned once per episode
    assert len(events(c, 'following_error_warning')) == 1
    c.read(2, np.zeros(3), np.array([0.0, 0.0, -2e-5]))
    trip = events(c, 'amplifiers_disabled')[0]
    assert trip['tick'] == 2 and trip['reason'] == 'fatal_following_error' and trip['motors'] == [3]


def test_soft_limit_trips_on_the_first_reading_outside():
    c = cab(soft_min=(-1.0,) * 3, soft_max=(1.0, 0.005, 1.0))
    c.read(0, np.array([0.0, 0.0049, 0.0]), None)
    assert c.enabled
    c.read(1, np.array([0.0, 0.0051, 0.0]), None)
    assert events(c, 'amplifiers_disabled')[0] == {'tick': 1, 't': 1e-4, 'event': 'amplifiers_disabled',
                                                   'reason': 'soft_limit', 'mode': 'coast', 'motors': [2],
                                                   'position': [0.0051]}


def test_estop_and_reenable():
    c = cab()
    c.estop(5)
    assert not c.enabled and c.trip == 'estop'
    assert c.drive(5, np.ones(3))[1].flags[0] == 0.0
    assert c.enable(9) and c.enabled
    u, d = c.drive(9, np.ones(3))
    assert healthy(d) and list(u) == [1.0] * 3
    assert [e['event'] for e in c.events] == ['estop', 'amplifiers_disabled', 'amplifiers_enabled']


def test_scheduled_faults_start_and_end_at_their_ticks():
    f = (Fault('eff', 'efficiency', start=0.001, duration=0.002, motors=(1,), value=0.85),
         Fault('load', 'load_step', start=0.0005, motors=(2, 3), value=4.0),
         Fault('stuck', 'encoder_stuck', start=0.0002, duration=0.0001, motors=(1,)),
         Fault('late', 'command_delay', start=0.0, duration=0.0003, value=2))
    c = cab(faults=f)
    q = c.read(0, np.array([1e-6, 0, 0]), None)
    assert c.read(2, np.array([5e-6, 0, 0]), None)[0] == q[0]      # stuck for tick 2 only
    assert c.read(3, np.array([6e-6, 0, 0]), None)[0] == 6e-6
    out = [drive(c, k, np.full(3, float(k + 1))) for k in range(31)]
    assert [u[0] for u, _ in out[:4]] == [0.0, 0.0, 1.0, 4.0]            # 2 extra ticks of delay until tick 3
    assert healthy(out[4][1]) and np.all(out[5][1].efficiency == 1.0)   # no efficiency loss before tick 10
    np.testing.assert_array_equal(out[10][1].efficiency, [0.85, 1, 1])
    np.testing.assert_array_equal(out[10][1].load, [0, 4.0, 4.0])
    assert np.all(out[30][1].efficiency == 1.0) and list(out[30][1].load) == [0, 4.0, 4.0]
    starts = {e['fault']: e['tick'] for e in c.events if e['event'] == 'fault_injected'}
    assert starts == {'late': 0, 'stuck': 2, 'load': 5, 'eff': 10}


def test_encoder_dropout_trips_and_refuses_reenable_while_active():
    c = cab(faults=(Fault('drop', 'encoder_dropout', motors=(2,)),))
    c.read(0, np.zeros(3), None)
    c.trigger('drop', 1)
    c.read(1, np.ones(3), None)
    assert c.trip == 'encoder_dropout' and not c.enable(2)
    with pytest.raises(KeyError):
        c.trigger('nope', 3)


def test_dac_saturates_and_quantizes_16_bit():
    lsb = 10.0 / 2 ** 15
    cp = cabinet_params(SafetyParams.off(3, dac_bits=16, dac_full_scale=10.0), 3, TS, 0.0).view
    np.testing.assert_allclose([dac(x, cp) for x in [0.3 * lsb, 0.6 * lsb, 20.0, -20.0]],
                               [0.0, lsb, 10.0 - lsb, -10.0])


def test_an_infinite_full_scale_switches_the_dac_clamp_off(tmp_path):
    """dac.full_scale: .inf from a parameter file: no DAC at all, the command reaches the amplifier unclipped (the
    amplifier's own force_limit is the next saturation); a finite one clips it; a DAC with bits over ±∞ has no
    LSB and is refused naming the key."""
    cfg, _ = short('plant: {ros__parameters: {dac: {full_scale: .inf}}}\n', tmp_path, duration=1e-4)
    assert cfg.plant.safety.dac_full_scale == float('inf')
    cp = cabinet_params(cfg.plant.safety, 3, TS, 1e-7).view
    assert cp.dac_mode == 0 and [dac(x, cp) for x in (1e4, -1e9)] == [1e4, -1e9]
    clipped = cabinet_params(load_run([str(CONFIG / 'tapmp_sim.yaml'), str(CONFIG / 'laws' / 'sc_dc.yaml')])
                             .plant.safety, 3, TS, 1e-7).view
    assert [dac(x, clipped) for x in (1e4, -1e9)] == [300.0, -300.0]         # config/tapmp_sim.yaml: 300 N
    with pytest.raises(ConfigError, match=r'plant\.dac\.full_scale: expected a finite full scale for a 16-bit DAC'):
        short('plant: {ros__parameters: {dac: {full_scale: .inf, bits: 16}}}\n', tmp_path, duration=1e-4)
    with pytest.raises(ValueError, match='needs a finite full scale'):
        cabinet_params(SafetyParams.off(3, dac_bits=16), 3, TS, 0.0)


def short(overlay_text, tmp_path, duration=0.3, extra=()):
    """The default SC–DC experiment with an overlay, cut to ``duration`` seconds (compiled: engine numba)."""
    f = tmp_path / 'o.yaml'
    f.write_text(overlay_text)
    d = tmp_path / 'duration.yaml'
    d.write_text(f"/**: {{ros__parameters: {{duration: {duration}}}}}\n")
    cfg = load_run([str(CONFIG / 'tapmp_sim.yaml'), str(CONFIG / 'laws' / 'sc_dc.yaml'), *extra, str(f), str(d)])
    return cfg, runner.run(cfg, 'numba')


def test_in_process_soft_limit_trip_at_the_tick_the_reference_crosses_it(tmp_path):
    _, ts = short('plant: {ros__parameters: {safety: {soft_max: [0.04, 0.005, 0.04]}}}\n', tmp_path)
    trip = [e for e in ts.meta['events'] if e['event'] == 'amplifiers_disabled'][0]
    first_outside = int(np.argmax(ts.q_meas[:, 1] > 0.005))
    assert trip['tick'] == first_outside
    assert abs(first_outside * TS - np.arcsin(0.5) / (2 * np.pi * 0.4)) < 2e-3   # q2 = X = r sin(2π f t)
    assert not ts.applied[first_outside + 1:].any()                                # amplifiers off from then on


def test_in_process_load_step_trips_fatal_following_error_where_the_error_crosses_the_level(tmp_path):
    _, ts = short('plant: {ros__parameters: {faults: {names: [push], push: {kind: load_step, start: 0.1, '
                  'motors: [2], value: 40.0}}}}\n', tmp_path)
    ev = ts.meta['events']
    assert [e['event'] for e in ev][:2] == ['fault_injected', 'following_error_warning']
    trip = [e for e in ev if e['event'] == 'amplifiers_disabled'][0]
    fe = np.abs(ts.q_ref[:, 1] - ts.q_meas[:, 1])
    assert trip['reason'] == 'fatal_following_error' and trip['tick'] == int(np.argmax(fe > 5e-4))
    assert ev[0]['tick'] == 1000


def test_healthy_default_run_has_no_cabinet_event(tmp_path):
    _, ts = short('{}\n', tmp_path, duration=0.05)
    assert ts.meta['events'] == [] and ts.meta['cabinet']['enabled']


def test_example_fault_overlay_injects_and_clears_at_its_times(tmp_path):
    cfg, ts = short('{}\n', tmp_path, duration=1.7, extra=[str(CONFIG / 'tapmp_faults.yaml')])
    assert [f.name for f in cfg.plant.safety.faults] == ['loss_q1', 'push_q2', 'noisy_q3', 'glitch']
    ev = [(e['event'], e.get('fault'), e['tick']) for e in ts.meta['events'] if 'fault' in e]
    assert ev == [('fault_injected', 'loss_q1', 5000), ('fault_injected', 'push_q2', 10000),
                  ('fault_cleared', 'push_q2', 12000), ('fault_injected', 'noisy_q3', 15000),
                  ('fault_cleared', 'noisy_q3', 16000)]
    assert ts.meta['cabinet']['enabled']                      # SC–DC rides through all of them
    np.testing.assert_allclose(ts.applied[5001:5100, 0] / ts.command[5000:5099, 0], 0.85, rtol=1e-12)
