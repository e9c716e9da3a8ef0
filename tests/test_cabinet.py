"""The cabinet's supervision and fault injection: each trip at the expected tick with the expected event."""
import dataclasses

import numpy as np
import pytest

from parasync_core import runner
from parasync_core.cabinet import Cabinet, Fault, SafetyParams, dac
from parasync_core.config import load_run

from conftest import CONFIG

TS = 1e-4


def cab(**kw):
    return Cabinet(SafetyParams(**kw), 3, TS, 1e-7)


def events(c, kind):
    return [e for e in c.events if e['event'] == kind]


def test_watchdog_disables_after_n_periods_without_a_valid_command_and_holds_the_last_one():
    c = cab(watchdog_ticks=3, disabled='brake', brake_damping=(50.0, 50.0, 50.0))
    u, d = c.drive(0, np.array([1.0, 2.0, 3.0]))
    assert d is None and list(u) == [1.0, 2.0, 3.0]
    u1, _ = c.drive(1, None)
    u2, _ = c.drive(2, None)
    np.testing.assert_array_equal(u2, [1.0, 2.0, 3.0])           # zero-order hold while the watchdog counts
    assert c.enabled
    u3, d3 = c.drive(3, None)                                     # third missing period: trip
    assert not c.enabled and c.trip == 'watchdog'
    assert events(c, 'amplifiers_disabled')[0]['tick'] == 3
    assert not d3.enabled and list(d3.brake_damping) == [50.0] * 3 and not u3.any()


def test_nan_command_is_rejected_never_integrated_and_trips():
    c = cab()
    c.drive(0, np.array([1.0, 1.0, 1.0]))
    u, d = c.drive(1, np.array([np.nan, 0.0, np.inf]))
    assert not c.enabled and c.trip == 'invalid_command'
    assert np.all(np.isfinite(u)) and not u.any() and not d.enabled
    assert events(c, 'command_rejected')[0]['tick'] == 1


def test_fatal_following_error_and_warning_levels():
    c = cab(following_warning=(1e-6,) * 3, following_fatal=(1e-5,) * 3)
    rng = np.random.default_rng(0)
    c.read(0, np.zeros(3), np.array([0.0, 2e-6, 0.0]), rng)
    assert [e['motor'] for e in events(c, 'following_error_warning')] == [2] and c.enabled
    c.read(1, np.zeros(3), np.array([0.0, 3e-6, 0.0]), rng)      # warned once per episode
    assert len(events(c, 'following_error_warning')) == 1
    c.read(2, np.zeros(3), np.array([0.0, 0.0, -2e-5]), rng)
    trip = events(c, 'amplifiers_disabled')[0]
    assert trip['tick'] == 2 and trip['reason'] == 'fatal_following_error' and trip['motors'] == [3]


def test_soft_limit_trips_on_the_first_reading_outside():
    c = cab(soft_min=(-1.0,) * 3, soft_max=(1.0, 0.005, 1.0))
    rng = np.random.default_rng(0)
    c.read(0, np.array([0.0, 0.0049, 0.0]), None, rng)
    assert c.enabled
    c.read(1, np.array([0.0, 0.0051, 0.0]), None, rng)
    assert events(c, 'amplifiers_disabled')[0] == {'tick': 1, 't': 1e-4, 'event': 'amplifiers_disabled',
                                                   'reason': 'soft_limit', 'mode': 'coast', 'motors': [2],
                                                   'position': [0.0051]}


def test_estop_and_reenable():
    c = cab()
    c.estop(5)
    assert not c.enabled and c.trip == 'estop'
    assert not c.drive(5, np.ones(3))[1].enabled
    assert c.enable(9) and c.enabled
    u, d = c.drive(9, np.ones(3))
    assert d is None and list(u) == [1.0] * 3
    assert [e['event'] for e in c.events] == ['estop', 'amplifiers_disabled', 'amplifiers_enabled']


def test_scheduled_faults_start_and_end_at_their_ticks():
    f = (Fault('eff', 'efficiency', start=0.001, duration=0.002, motors=(1,), value=0.85),
         Fault('load', 'load_step', start=0.0005, motors=(2, 3), value=4.0),
         Fault('stuck', 'encoder_stuck', start=0.0002, duration=0.0001, motors=(1,)),
         Fault('late', 'command_delay', start=0.0, duration=0.0003, value=2))
    c = cab(faults=f)
    rng = np.random.default_rng(0)
    q = c.read(0, np.array([1e-6, 0, 0]), None, rng)
    assert c.read(2, np.array([5e-6, 0, 0]), None, rng)[0] == q[0]      # stuck for tick 2 only
    assert c.read(3, np.array([6e-6, 0, 0]), None, rng)[0] == 6e-6
    out = [c.drive(k, np.full(3, float(k + 1))) for k in range(31)]
    assert [u[0] for u, _ in out[:4]] == [0.0, 0.0, 1.0, 4.0]            # 2 extra ticks of delay until tick 3
    assert out[4][1] is None and out[5][1].efficiency is None
    np.testing.assert_array_equal(out[10][1].efficiency, [0.85, 1, 1])
    np.testing.assert_array_equal(out[10][1].load, [0, 4.0, 4.0])
    assert out[30][1].efficiency is None and list(out[30][1].load) == [0, 4.0, 4.0]
    starts = {e['fault']: e['tick'] for e in c.events if e['event'] == 'fault_injected'}
    assert starts == {'late': 0, 'stuck': 2, 'load': 5, 'eff': 10}


def test_encoder_dropout_trips_and_refuses_reenable_while_active():
    c = cab(faults=(Fault('drop', 'encoder_dropout', motors=(2,)),))
    rng = np.random.default_rng(0)
    c.read(0, np.zeros(3), None, rng)
    c.trigger('drop', 1)
    c.read(1, np.ones(3), None, rng)
    assert c.trip == 'encoder_dropout' and not c.enable(2)
    with pytest.raises(KeyError):
        c.trigger('nope', 3)


def test_dac_saturates_and_quantizes_16_bit():
    lsb = 10.0 / 2 ** 15
    np.testing.assert_allclose(dac(np.array([0.3 * lsb, 0.6 * lsb, 20.0, -20.0]), 16, 10.0),
                               [0.0, lsb, 10.0 - lsb, -10.0])


def short(overlay_text, tmp_path, duration=0.3):
    f = tmp_path / 'o.yaml'
    f.write_text(overlay_text)
    cfg = load_run([str(CONFIG / 'tapmp_sim.yaml'), str(CONFIG / 'laws' / 'sc_dc.yaml'), str(f)])
    return runner.run(dataclasses.replace(cfg, plant=dataclasses.replace(cfg.plant, duration=duration),
                                          reference=dataclasses.replace(cfg.reference, duration=duration)))


def test_in_process_soft_limit_trip_at_the_tick_the_reference_crosses_it(tmp_path):
    ts = short('plant: {ros__parameters: {safety: {soft_max: [0.04, 0.005, 0.04]}}}\n', tmp_path)
    trip = [e for e in ts.meta['events'] if e['event'] == 'amplifiers_disabled'][0]
    first_outside = int(np.argmax(ts.q_meas[:, 1] > 0.005))
    assert trip['tick'] == first_outside
    assert abs(first_outside * TS - np.arcsin(0.5) / (2 * np.pi * 0.4)) < 2e-3   # q2 = X = r sin(2π f t)
    assert not ts.applied[first_outside + 1:].any()                                # amplifiers off from then on


def test_in_process_load_step_trips_fatal_following_error_where_the_error_crosses_the_level(tmp_path):
    ts = short('plant: {ros__parameters: {faults: {names: [push], push: {kind: load_step, start: 0.1, '
               'motors: [2], value: 40.0}}}}\n', tmp_path)
    ev = ts.meta['events']
    assert [e['event'] for e in ev][:2] == ['fault_injected', 'following_error_warning']
    trip = [e for e in ev if e['event'] == 'amplifiers_disabled'][0]
    fe = np.abs(ts.q_ref[:, 1] - ts.q_meas[:, 1])
    assert trip['reason'] == 'fatal_following_error' and trip['tick'] == int(np.argmax(fe > 5e-4))
    assert ev[0]['tick'] == 1000


def test_healthy_default_run_has_no_cabinet_event(tmp_path):
    ts = short('{}\n', tmp_path, duration=0.05)
    assert ts.meta['events'] == [] and ts.meta['cabinet']['enabled']


def test_example_fault_overlay_injects_and_clears_at_its_times():
    cfg = load_run([str(CONFIG / 'tapmp_sim.yaml'), str(CONFIG / 'laws' / 'sc_dc.yaml'),
                    str(CONFIG / 'tapmp_faults.yaml')])
    assert [f.name for f in cfg.plant.safety.faults] == ['loss_q1', 'push_q2', 'noisy_q3', 'glitch']
    ts = runner.run(dataclasses.replace(cfg, plant=dataclasses.replace(cfg.plant, duration=1.7),
                                        reference=dataclasses.replace(cfg.reference, duration=1.7)))
    ev = [(e['event'], e.get('fault'), e['tick']) for e in ts.meta['events'] if 'fault' in e]
    assert ev == [('fault_injected', 'loss_q1', 5000), ('fault_injected', 'push_q2', 10000),
                  ('fault_cleared', 'push_q2', 12000), ('fault_injected', 'noisy_q3', 15000),
                  ('fault_cleared', 'noisy_q3', 16000)]
    assert ts.meta['cabinet']['enabled']                      # SC–DC rides through all of them
    np.testing.assert_allclose(ts.applied[5001:5100, 0] / ts.command[5000:5099, 0], 0.85, rtol=1e-12)
