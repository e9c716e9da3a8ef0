"""The compiled per-tick plant transition (``tapmp_engine.make_stepper``, ``plant.engine: numba``) against
``plant.transition``: the same PlantState bit for bit, tick after tick, for every Drive the cabinet hands over;
and a lock-step graph run whose plant node uses it equals the in-process numpy runner bit for bit."""
import dataclasses

import numpy as np
import pytest

from parasync_core import plant as pl
from parasync_core import runner
from parasync_core.config import ConfigError, load_run, plant_from, load_param_files
from parasync_core.fast import tapmp_engine as te

import graph_runs as gr
from conftest import CONFIG

TICKS = 300


def same(a: np.ndarray, b: np.ndarray) -> bool:
    """Equal bit for bit (the sign of a zero included)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and a.tobytes() == b.tobytes()


def assert_same_state(got: pl.PlantState, want: pl.PlantState, k: int) -> None:
    assert got.k == want.k, k
    for f in ('x', 'xd', 'applied'):
        assert same(getattr(got, f), getattr(want, f)), (k, f, getattr(got, f), getattr(want, f))
    assert len(got.pending) == len(want.pending), k
    for a, b in zip(got.pending, want.pending):
        assert same(a, b), (k, 'pending')


@pytest.fixture(scope='module')
def default_run():
    """The default experiment's plant (friction, delay 1, saturation) and the commands its controller gives."""
    cfg = load_run([str(CONFIG / 'tapmp_sim.yaml'), str(CONFIG / 'laws' / 'sc_dc.yaml')])
    cfg = dataclasses.replace(cfg, plant=dataclasses.replace(cfg.plant, duration=TICKS * cfg.plant.params.servo_period))
    ts = runner.run(cfg)
    return cfg, ts.command


def lockstep(params, state, commands, drives):
    step = te.make_stepper(params)
    a = b = state
    for k, (u, d) in enumerate(zip(commands, drives)):
        a, b = step(a, u, d), pl.transition(b, u, params, d)
        assert_same_state(a, b, k)
    return a


def test_stepper_equals_transition_on_the_default_run(default_run):
    cfg, commands = default_run
    p = cfg.plant.params
    assert p.command_delay == 1 and any(p.coulomb) and any(p.viscous) and np.isfinite(p.force_limit).all()
    lockstep(p, runner.start_state(cfg.plant), commands, [None] * len(commands))


def _drives(n: int):
    off_brake = pl.Drive(enabled=False, brake_damping=np.array([200.0, 150.0, 250.0]))
    return {
        'coast': pl.Drive(enabled=False),
        'brake': off_brake,
        'brake with load': dataclasses.replace(off_brake, load=np.array([0.0, 3.0, -1.0])),
        'efficiency': pl.Drive(efficiency=np.array([0.5, 1.0, 0.8])),
        'load': pl.Drive(load=np.array([0.0, 5.0, 0.0])),
        'efficiency and load': pl.Drive(efficiency=np.array([0.3, 0.7, 1.0]), load=np.array([-2.0, 0.0, 4.0])),
        'enabled, ignored brake': pl.Drive(brake_damping=np.array([200.0, 200.0, 200.0])),
    }


@pytest.mark.parametrize('name', list(_drives(0)))
def test_stepper_equals_transition_with_each_drive(default_run, name):
    """Healthy for 100 ticks, then the Drive for the rest (a trip or fault mid-run), with saturating commands."""
    cfg, commands = default_run
    drive = _drives(0)[name]
    u = commands.copy()
    u[150:160] = [400.0, -500.0, 350.0]         # beyond the 300 N amplifier limit
    drives = [None] * 100 + [drive] * (len(u) - 100)
    lockstep(cfg.plant.params, runner.start_state(cfg.plant), u, drives)


@pytest.mark.parametrize('change', [dict(substeps=3), dict(command_delay=0), dict(command_delay=3),
                                    dict(model='eq13'), dict(coulomb=(0.0, 0.0, 0.0), viscous=(0.0, 0.0, 0.0)),
                                    dict(force_per_command_unit=2.5, force_limit=(np.inf, 100.0, np.inf))])
def test_stepper_equals_transition_with_other_plant_options(default_run, change):
    cfg, commands = default_run
    p = dataclasses.replace(cfg.plant.params, **change)
    start = runner.start_state(dataclasses.replace(cfg.plant, params=p))
    drives = [None] * 200 + [pl.Drive(enabled=False, brake_damping=np.array([200.0, 200.0, 200.0]))] * 100
    lockstep(p, start, commands, drives)


def test_stepper_accepts_list_commands_and_keeps_them_queued(default_run):
    cfg, _ = default_run
    p = cfg.plant.params
    s = te.make_stepper(p)(runner.start_state(cfg.plant), [1.0, 2.0, 3.0])
    assert same(s.pending[0], [1.0, 2.0, 3.0]) and same(s.applied, [0.0, 0.0, 0.0])


def test_engine_parameter_is_validated(tmp_path):
    def plant(extra: str, *base):
        f = tmp_path / 'x.yaml'
        f.write_text(f'plant:\n  ros__parameters:\n    {extra}\n')
        return plant_from(load_param_files([*base, f])['plant'])
    sim = str(CONFIG / 'tapmp_sim.yaml')
    assert plant('seed: 1', sim).engine == 'numba'              # tapmp_sim.yaml's choice
    assert plant('engine: numpy', sim).engine == 'numpy'
    assert plant('seed: 1', str(CONFIG / 'par4_sim.yaml')).engine == 'numpy'   # the loader's default
    with pytest.raises(ConfigError, match='numpy.*numba'):
        plant('engine: jax', sim)
    par4 = CONFIG / 'par4_sim.yaml'
    with pytest.raises(ConfigError, match='par4'):
        plant('engine: numba', str(par4))
    assert plant('engine: numpy', str(par4)).engine == 'numpy'


def test_stepper_refuses_par4():
    from parasync_core.par4.plant import Par4PlantParams
    with pytest.raises(te.UnsupportedConfig, match='TAPMP only'):
        te.make_stepper(Par4PlantParams())


def test_graph_with_the_numba_plant_and_numpy_controller_equals_the_in_process_runner_bit_for_bit(tmp_path):
    gr.assert_graph_equals_in_process_with_engines(tmp_path, 'numba', 'numpy')
