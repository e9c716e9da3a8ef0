"""The compiled per-tick controller (``tapmp_engine.make_controller_stepper``, ``controller.engine: numba``) against
``Controller.step``: the same command bit for bit, tick after tick, on a real run's measurements for every law;
the same state semantics (previous command, retune keeps the state); and a lock-step graph run whose controller
and plant nodes are both compiled equals the in-process numpy runner bit for bit."""
import dataclasses
import time

import numpy as np
import pytest

from parasync_core import runner
from parasync_core.config import LAWS, ConfigError, build_controller, controller_from, load_param_files, load_run
from parasync_core.control.controller import Reference
from parasync_core.fast import tapmp_engine as te
from parasync_record import analysis

import graph_runs as gr
from conftest import CONFIG

TICKS = 400


def same(a, b) -> bool:
    """Equal bit for bit (the sign of a zero included)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and a.tobytes() == b.tobytes()


def law_run(law: str, *overlays: str):
    """The default experiment with ``law``: its configuration, the reference arrays and the measured encoders."""
    cfg = load_run([str(CONFIG / 'tapmp_sim.yaml'), str(CONFIG / 'laws' / f'{law}.yaml'), *overlays])
    cfg = dataclasses.replace(cfg, plant=dataclasses.replace(cfg.plant, duration=TICKS * cfg.plant.params.servo_period))
    ts = runner.run(cfg)
    return cfg, runner.reference_arrays(cfg.reference), ts.q_meas


def refs(ref, k: int) -> Reference:
    return Reference(ref['q'][k], ref['qd'][k], ref['qdd'][k], ref['x'][k], ref['xd'][k], ref['xdd'][k])


def lockstep(setup, ref, q_meas, retune_at: int | None = None, new_setup=None):
    numpy_c, fast_c = build_controller(setup), te.make_controller_stepper(setup)
    assert fast_c.previous_command is None
    dt = setup.servo_period
    for k, q in enumerate(q_meas):
        if k == retune_at:
            numpy_c.retune(build_controller(new_setup))
            fast_c.retune(te.make_controller_stepper(new_setup))
        r = refs(ref, k)
        a, b = fast_c.step(q, r, dt), numpy_c.step(q, r, dt)
        assert same(a, b), (k, a, b)
        assert same(fast_c.previous_command, numpy_c.previous_command), k
    return fast_c, numpy_c


@pytest.mark.parametrize('law', LAWS)
def test_compiled_controller_equals_controller_step_for_each_law(law):
    cfg, ref, q_meas = law_run(law)
    assert len(q_meas) == TICKS
    lockstep(cfg.controller, ref, q_meas)


def _overlay(tmp_path, text: str) -> str:
    f = tmp_path / 'ctrl.yaml'
    f.write_text('controller:\n  ros__parameters:\n' + ''.join(f'    {line}\n' for line in text.splitlines()))
    return str(f)


@pytest.mark.parametrize('law', ['sc_dc', 'apd_dc', 'spd_tde'])
@pytest.mark.parametrize('option', ['model_form: exact', 'command_limit: [40.0, 25.0, 60.0]'])
def test_compiled_controller_equals_controller_step_with_other_options(tmp_path, law, option):
    """The controller's exact model form, and a command limit that saturates (clip and the TDE's previous
    command), on the measurements of the default run."""
    cfg, ref, q_meas = law_run(law)
    setup = controller_from(load_param_files([str(CONFIG / 'tapmp_sim.yaml'), str(CONFIG / 'laws' / f'{law}.yaml'),
                                              _overlay(tmp_path, option)])['controller'])
    _, numpy_c = lockstep(setup, ref, q_meas)
    if 'limit' in option:
        assert np.any(np.abs(numpy_c.previous_command) > 0) and setup.parts['command_limit'][1] == 25.0


@pytest.mark.parametrize('law', ['sc_dc', 'apd_dc', 'sc_tde'])
def test_retune_keeps_the_state_like_controller_retune(tmp_path, law):
    cfg, ref, q_meas = law_run(law)
    gains = {'sc_dc': 'gains.sc_dc.lambda_v: [300.0, 300.0, 200.0]',
             'apd_dc': 'gains.apd_dc.kp: [9000.0, 7000.0, 8000.0]', 'sc_tde': 'gains.sc_tde.B: [20.0, 30.0, 40.0]'}[law]
    new = controller_from(load_param_files([str(CONFIG / 'tapmp_sim.yaml'), str(CONFIG / 'laws' / f'{law}.yaml'),
                                            _overlay(tmp_path, gains)])['controller'])
    lockstep(cfg.controller, ref, q_meas, retune_at=TICKS // 2, new_setup=new)


def test_retune_refuses_another_law_and_reset_restarts():
    cfg, ref, q_meas = law_run('sc_dc')
    other = load_run([str(CONFIG / 'tapmp_sim.yaml'), str(CONFIG / 'laws' / 'apd_dc.yaml')]).controller
    c = te.make_controller_stepper(cfg.controller)
    with pytest.raises(ValueError, match='cannot retune sc_dc'):
        c.retune(te.make_controller_stepper(other))
    with pytest.raises(TypeError, match='CompiledController'):
        c.retune(build_controller(cfg.controller))
    first = [c.step(q, refs(ref, k), cfg.controller.servo_period).copy() for k, q in enumerate(q_meas[:50])]
    c.reset()
    assert c.previous_command is None
    again = [c.step(q, refs(ref, k), cfg.controller.servo_period) for k, q in enumerate(q_meas[:50])]
    assert all(same(a, b) for a, b in zip(first, again))


def test_compiled_controller_needs_the_task_reference_where_the_law_does():
    cfg, ref, q_meas = law_run('sc_dc')
    c = te.make_controller_stepper(cfg.controller)
    with pytest.raises(ValueError, match='task-space reference'):
        c.step(q_meas[0], Reference(ref['q'][0], ref['qd'][0], ref['qdd'][0]), cfg.controller.servo_period)
    pd = load_run([str(CONFIG / 'tapmp_sim.yaml'), str(CONFIG / 'laws' / 'pd.yaml')]).controller
    r = Reference(ref['q'][0], ref['qd'][0], ref['qdd'][0])
    assert same(te.make_controller_stepper(pd).step(list(q_meas[0]), r, pd.servo_period),
                build_controller(pd).step(q_meas[0], r, pd.servo_period))


def test_a_step_takes_a_few_microseconds():
    cfg, ref, q_meas = law_run('sc_dc')
    fast_c, numpy_c = te.make_controller_stepper(cfg.controller), build_controller(cfg.controller)
    rs = [refs(ref, k) for k in range(TICKS)]
    dt = cfg.controller.servo_period
    per = {}
    for name, c in (('numba', fast_c), ('numpy', numpy_c)):
        t0 = time.perf_counter()
        for q, r in zip(q_meas, rs):
            c.step(q, r, dt)
        per[name] = (time.perf_counter() - t0) / TICKS
    print(f'per step: numba {per["numba"] * 1e6:.1f} µs, numpy {per["numpy"] * 1e6:.1f} µs')
    assert per['numba'] < 50e-6 and per['numba'] < per['numpy'] / 3


def test_engine_parameter_is_validated(tmp_path):
    def ctrl(extra: str, *base):
        return controller_from(load_param_files([*base, _overlay(tmp_path, extra)])['controller'])
    sim, law = str(CONFIG / 'tapmp_sim.yaml'), str(CONFIG / 'laws' / 'sc_dc.yaml')
    assert ctrl('command_limit: [300.0, 300.0, 300.0]', sim, law).engine == 'numba'   # tapmp_sim.yaml's choice
    assert ctrl('engine: numpy', sim, law).engine == 'numpy'
    assert ctrl('command_limit: [9.0, 9.0, 9.0, 9.0]', par4 := str(CONFIG / 'par4_sim.yaml')).engine == 'numpy'
    with pytest.raises(ConfigError, match='numpy.*numba'):
        ctrl('engine: jax', sim, law)
    with pytest.raises(ConfigError, match='par4'):
        ctrl('engine: numba', par4)
    assert ctrl('engine: numpy', par4).engine == 'numpy'


def test_compiled_controller_refuses_par4():
    setup = load_run([str(CONFIG / 'par4_sim.yaml')]).controller
    with pytest.raises(te.UnsupportedConfig, match='TAPMP only'):
        te.make_controller_stepper(setup)


def test_realtime_overlay_compiles_the_controller():
    flats = load_param_files([str(CONFIG / 'tapmp_sim.yaml'), str(CONFIG / 'tapmp_realtime.yaml'),
                              str(CONFIG / 'laws' / 'sc_dc.yaml')])
    assert controller_from(flats['controller']).engine == 'numba'


def test_graph_with_numpy_controller_and_plant_equals_the_in_process_runner_bit_for_bit(tmp_path):
    # tapmp_sim.yaml compiles both nodes (tests/test_graph.py); the reference engines through the graph too
    gr.assert_graph_equals_in_process_with_engines(tmp_path, 'numpy', 'numpy')


def test_gain_change_mid_run_with_the_compiled_controller(tmp_path, monkeypatch):
    """Through the set-parameters callback: refused with the builders' reason, or applied from the next tick on."""
    import os
    from test_runtime_params import tune_mid_run
    engine = tmp_path / 'engine.yaml'
    engine.write_text('controller:\n  ros__parameters:\n    engine: numba\n')
    bag, cfgs, k = tune_mid_run(tmp_path, monkeypatch, 110 + os.getpid() % 40, {'engine': 'numpy'}, engine)
    g = analysis.load_run(bag)
    # the numpy controller retuned at the same tick, on the graph's own measurements and references
    setup = load_run(cfgs).controller
    new = dataclasses.replace(setup, parts={**setup.parts, 'gains': {**setup.parts['gains'],
                                                                      'lambda_v': np.array([300.0, 300.0, 200.0])}})
    c = build_controller(setup)
    for i in range(len(g.t)):
        if i == k:
            c.retune(build_controller(new))
        r = Reference(g.q_ref[i], g.qd_ref[i], g.qdd_ref[i], g.x_ref[i], g.xd_ref[i], g.xdd_ref[i])
        assert same(c.step(g.q_meas[i], r, setup.servo_period), g.command[i]), i
    assert 0 < k < len(g.t)
