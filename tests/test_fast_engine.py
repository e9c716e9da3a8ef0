"""The numba engine (parasync_core.fast, issue 7) against the reference numpy path: equal bit for bit.

The reference path stays the definition. Exact equality is demanded — not a tolerance — because with the 100 nm
grating any last-bit difference grows: below one LSB the quantized loop is blind, and the platform's open-loop
B mode amplifies a 1e-22 m difference ×15 every 0.2 s until readings round differently (≈ 1.6 s into the default
run). An engine that agrees only to rounding would part from the reference there; this one reproduces numpy's
BLAS, LAPACK and SIMD arithmetic (``tapmp_engine.exactness_report``), so whole runs are identical.

Runs are short (≤ 0.5 s simulated) to keep the suite fast; the kernel compiles once (~10 s, then cached).
"""
import dataclasses
import json
import subprocess
import sys

import numpy as np
import pytest

from parasync_core import bench, metrics, runner
from parasync_core.cabinet import Fault
from parasync_core.config import LAWS, load_run
from parasync_core.fast import batch
from parasync_core.fast import tapmp_engine as te

from conftest import CONFIG

BASE = str(CONFIG / 'tapmp_sim.yaml')
FIELDS = ('t', 'q_meas', 'q_ref', 'qd_ref', 'qdd_ref', 'x_ref', 'xd_ref', 'xdd_ref', 'command', 'applied', 'x_true')

# gains for the laws the default file has none for (eq 40 magnitudes; SPD/TDE in command units of N)
OTHER_GAINS = """
controller:
  ros__parameters:
    gains:
      pd: {kp: [8000.0, 8000.0, 8850.0], kd: [150.0, 158.5, 108.5]}
      spd: {kp: [8000.0, 8000.0, 8850.0], kd: [150.0, 158.5, 108.5], beta: [0.5, 0.5, 0.5]}
      spd_tde: {kp_star: [1200.0, 1200.0, 1200.0], kd_star: [60.0, 60.0, 60.0], beta_star: [0.3, 0.3, 0.3],
                M_bar: [6.0, 4.0, 6.0]}
      sc_tde: {lambda_p: [8000.0, 8000.0, 8850.0], lambda_v: [150.0, 158.5, 108.5], B: [0.0005, 8.1, 1.5],
               D: [200.0, 200.0, 200.0], M_bar: [6.0, 4.0, 6.0]}
"""


@pytest.fixture(scope='module')
def laws(tmp_path_factory):
    """Overlay files for every law of config.LAWS (the default file has gains for SC–DC and APD–DC only)."""
    d = tmp_path_factory.mktemp('laws')
    (d / 'gains.yaml').write_text(OTHER_GAINS)
    out = {}
    for law in LAWS:
        (d / f'{law}.yaml').write_text(f'controller: {{ros__parameters: {{law: {law}}}}}\n')
        out[law] = [str(d / 'gains.yaml'), str(d / f'{law}.yaml')]
    return out


def config(files=(), duration=0.05, params=None, safety=None, parts=None, **plant):
    """The default experiment (plus overlay ``files``), ``duration`` s long, with plant/cabinet/controller changes."""
    cfg = load_run([BASE, *files])
    p = dataclasses.replace(cfg.plant.params, **(params or {}))
    s = dataclasses.replace(cfg.plant.safety, **(safety or {}))
    setup = dataclasses.replace(cfg.plant, duration=duration, params=p, safety=s, **plant)
    ctrl = dataclasses.replace(cfg.controller, parts={**cfg.controller.parts, **(parts or {})})
    return dataclasses.replace(cfg, plant=setup, controller=ctrl,
                               reference=dataclasses.replace(cfg.reference, duration=duration))


def assert_identical(a, b):
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)
    assert json.dumps(a.meta, sort_keys=True) == json.dumps(b.meta, sort_keys=True)   # NaN-aware


def both(cfg):
    a, b = runner.run(cfg), runner.run(cfg, engine='numba')
    assert_identical(a, b)
    return a


def test_every_primitive_equals_numpy_on_this_machine():
    """3×3 products (BLAS FMA chains), solve (OpenBLAS getf2/getrs), tanh/arcsin (numpy's loops), sin/cos, pow."""
    report = te.exactness_report(500)
    assert all(v == 1.0 for v in report.values()), report


@pytest.mark.parametrize('law', ['sc_dc', 'apd_dc'])
def test_default_experiment_bit_for_bit(law):
    """The README experiment (all non-idealities, 100 nm grating, seeded noise, cabinet) for 0.5 s."""
    a = both(config([str(CONFIG / 'laws' / f'{law}.yaml')], duration=0.5))
    s = metrics.summary(metrics.error_series(a.t, a.q_ref, a.q_meas, a.x_ref, a.meta['L1']))
    assert s['tracking']['mae'][0] > 0 and not a.meta['events']


@pytest.mark.parametrize('law', ['pd', 'spd', 'spd_tde', 'sc_tde'])
def test_other_laws_bit_for_bit(law, laws):
    a = both(config(laws[law], duration=0.1))
    assert a.meta['law'] == law and np.all(np.isfinite(a.command))


VARIANTS = {
    'no quantization': dict(params={'encoder_lsb': 0.0}),
    'ideal rig': dict(params={'encoder_lsb': 0.0, 'noise_std': 0.0, 'viscous': (0.0,) * 3, 'coulomb': (0.0,) * 3,
                              'command_delay': 0}),
    'plant eq 13': dict(params={'model': 'eq13'}),
    'controller exact model': dict(parts={'model_form': 'exact'}),
    'substeps 3, delay 3': dict(params={'substeps': 3, 'command_delay': 3}),
    'at rest': dict(start='at_rest'),
    'DAC 12 bits': dict(safety={'dac_bits': 12}),
    'saturated amplifier, κ 0.9, fatal trip, brake': dict(params={'force_limit': (6.0, 6.0, 6.0),
                                                                  'force_per_command_unit': 0.9}, duration=0.2),
    'soft limit, coast': dict(safety={'soft_max': (0.004, 0.04, 0.04), 'disabled': 'coast'}, duration=0.3),
    'other seed': dict(seed=7),
}


@pytest.mark.parametrize('name', VARIANTS)
def test_plant_and_cabinet_options_bit_for_bit(name):
    v = dict(VARIANTS[name])
    a = both(config(**v))
    if 'trip' in name or 'soft' in name:
        assert a.meta['cabinet']['trip'] in ('fatal_following_error', 'soft_limit'), a.meta['cabinet']
        k = a.meta['events'][-1]['tick']
        assert np.all(a.applied[k:] == 0.0)


def test_rejected_command_trip_bit_for_bit(laws):
    """An unstable loop with every limit off ends in non-finite commands: rejected, amplifiers off, brake."""
    inf3 = (np.inf,) * 3
    cfg = config(laws['pd'], duration=0.01, params={'force_limit': inf3},
                 safety={'following_fatal': inf3, 'soft_min': (-np.inf,) * 3, 'soft_max': inf3,
                         'dac_full_scale': np.inf},
                 parts={'gains': {'kp': np.full(3, 1e9), 'kd': np.full(3, 150.0)}, 'command_limit': np.full(3, np.inf)})
    with np.errstate(all='ignore'):
        a = both(cfg)
    assert a.meta['cabinet']['trip'] == 'invalid_command'
    assert sum(e['event'] == 'command_rejected' for e in a.meta['events']) > 10


def test_unsupported_configurations_are_refused():
    with pytest.raises(ValueError, match='engine'):
        runner.run(config(), engine='fortran')
    faulty = config(safety={'faults': (Fault('f', 'load_step', 0.01, 0.01, (), 1.0),)})
    with pytest.raises(te.UnsupportedConfig, match='fault'):
        runner.run(faulty, engine='numba')
    par4 = load_run([str(CONFIG / 'par4_sim.yaml')])
    with pytest.raises(te.UnsupportedConfig, match='TAPMP only'):
        runner.run(par4, engine='numba')
    with pytest.raises(te.UnsupportedConfig):
        batch.run_batch([config(), par4])


def test_batch_equals_single_runs():
    base = config(duration=0.05)
    g = base.controller.parts['gains']
    sweep = [dataclasses.replace(base, controller=dataclasses.replace(
        base.controller, parts={**base.controller.parts, 'gains': {**g, 'lambda_v': g['lambda_v'] * s}}))
        for s in (0.8, 1.0, 1.2)] + [config(duration=0.03)]
    out = batch.run_batch(sweep, workers=2)
    assert len(out) == 4 and not np.array_equal(out[0].command, out[2].command)
    assert_identical(out[1], runner.run(sweep[1]))
    for cfg, ts in zip(sweep, out):
        assert_identical(ts, runner.run(cfg, engine='numba'))


def test_bench_prints_every_figure(capsys):
    assert bench.main([BASE, '--seconds', '0.01', '--fast-seconds', '0.05', '--batch', '2', '--repeat', '1',
                       '--laws', 'sc_dc']) == 0
    out = capsys.readouterr().out
    for label in ('reference', 'fast', 'speed-up', 'real time', 'batch of 2', 'single fast run', 'bit for bit'):
        assert label in out, out
    us, rtf = bench.measure([BASE], 'sc_dc', 0.01, engine='numba')   # the helpers scripts/bench calls
    agg, threads = bench.measure_batch([BASE], 'sc_dc', 0.01, size=2)
    assert us > 0 and rtf > 0 and agg > 0 and threads >= 1


def test_the_core_imports_without_numba():
    """numba is loaded only by parasync_core.fast's engine modules, never by importing the core."""
    code = ("import sys\n"
            "class Block:\n"
            "    def find_spec(self, name, *a):\n"
            "        if name.split('.')[0] in ('numba', 'llvmlite', 'rclpy'): raise ImportError('blocked ' + name)\n"
            "sys.meta_path.insert(0, Block())\n"
            "import parasync_core, parasync_core.runner, parasync_core.bench, parasync_core.fast\n"
            "import dataclasses; from parasync_core import config, runner\n"
            f"cfg = config.load_run([{BASE!r}])\n"
            "cfg = dataclasses.replace(cfg, plant=dataclasses.replace(cfg.plant, duration=0.002))\n"
            "print(runner.run(cfg).q_meas.shape)\n"
            "try:\n"
            "    runner.run(cfg, engine='numba')\n"
            "except ImportError as e:\n"
            "    print('no numba:', e)\n")
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0] == '(20, 3)' and lines[1].startswith('no numba: blocked '), lines
