"""The same numbers on any CPU: the default experiment of every platform, both engines and the node graph, under
each OpenBLAS kernel this CPU can run, all equal bit for bit.

OpenBLAS picks its kernels per CPU at start-up (``OPENBLAS_CORETYPE`` forces one). No run's numbers may depend on
that choice: the per-tick path calls no BLAS, LAPACK or numpy ufunc (``parasync_core.kernels``). Each kernel is
forced in fresh processes (OpenBLAS reads the variable once); only kernels this CPU can execute are forced
(Haswell needs AVX2 + FMA, Sandybridge AVX, SkylakeX AVX-512; Nehalem and Prescott run anywhere). A host that
sets ``OPENBLAS_CORETYPE`` itself (some do, for OpenBLAS builds that misbehave on their processors) keeps it:
the equality is then checked under its setting alone.
"""
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

import graph_runs as gr
from conftest import CONFIG, venv_bin

EXPERIMENTS = {'tapmp': [CONFIG / 'tapmp_sim.yaml', CONFIG / 'laws' / 'sc_dc.yaml'],
               'par4': [CONFIG / 'par4_sim.yaml', CONFIG / 'par4' / 'case1.yaml', CONFIG / 'laws' / 'spd_tde.yaml']}
FIELDS = ('t', 'q_meas', 'q_ref', 'qd_ref', 'qdd_ref', 'x_ref', 'xd_ref', 'xdd_ref', 'command', 'applied', 'x_true')
GRAPH_FIELDS = ('t', 'q_meas', 'q_ref', 'qd_ref', 'qdd_ref', 'x_ref', 'xd_ref', 'xdd_ref', 'command', 'applied')
#: the kernels to force and the CPU flags each needs
CORETYPES = {'SkylakeX': {'avx512f'}, 'Haswell': {'avx2', 'fma'}, 'Sandybridge': {'avx'}, 'Nehalem': set(),
             'Prescott': set()}


def cpu_flags() -> set[str]:
    try:
        text = Path('/proc/cpuinfo').read_text()
    except OSError:
        return set()
    line = next((ln for ln in text.splitlines() if ln.startswith('flags')), '')
    return set(line.split(':', 1)[-1].split())


def coretypes() -> list[str]:
    """The host's own setting if it has one, else every kernel this CPU can execute."""
    if os.environ.get('OPENBLAS_CORETYPE'):
        return [os.environ['OPENBLAS_CORETYPE']]
    flags = cpu_flags()
    return [name for name, needs in CORETYPES.items() if needs <= flags]


def env_with(coretype: str) -> dict:
    env = os.environ.copy()
    env['OPENBLAS_CORETYPE'] = coretype
    return env


def saved_run(tmp_path: Path, platform: str, engine: str, coretype: str) -> Path:
    out = tmp_path / f'{platform}_{engine}_{coretype}.npz'
    done = subprocess.run([venv_bin('parasync-sim'), '--engine', engine, '--save', str(out),
                           *map(str, EXPERIMENTS[platform])], env=env_with(coretype), capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
    return out


def arrays(path: Path) -> dict:
    with np.load(path) as z:
        return {f: z[f] for f in FIELDS}


@pytest.fixture(scope='module')
def reference(tmp_path_factory) -> dict:
    """The numpy engine's default experiment of each platform under the first kernel: what every other run equals."""
    tmp = tmp_path_factory.mktemp('reference')
    return {p: arrays(saved_run(tmp, p, 'numpy', coretypes()[0])) for p in EXPERIMENTS}


def test_there_is_a_kernel_to_force():
    assert coretypes(), 'no OpenBLAS kernel this CPU can run?'


@pytest.mark.parametrize('coretype', coretypes())
@pytest.mark.parametrize('platform', list(EXPERIMENTS))
def test_both_engines_give_the_same_series_under_every_openblas_kernel(tmp_path, reference, platform, coretype):
    for engine in ('numpy', 'numba'):
        got = arrays(saved_run(tmp_path, platform, engine, coretype))
        for f in FIELDS:
            np.testing.assert_array_equal(got[f], reference[platform][f], err_msg=f'{engine} {coretype} {f}')


@pytest.mark.parametrize('coretype', coretypes())
@pytest.mark.parametrize('platform', list(EXPERIMENTS))
def test_the_graph_gives_the_same_series_under_every_openblas_kernel(tmp_path, reference, platform, coretype,
                                                                      monkeypatch):
    from parasync_record import analysis
    monkeypatch.setenv('OPENBLAS_CORETYPE', coretype)
    bag = tmp_path / 'run.mcap'
    done = gr.run(bag, [str(p) for p in EXPERIMENTS[platform]], '--no-analysis', timeout=600)
    assert done.returncode == 0, done.stdout
    g = analysis.load_run(bag)
    for f in GRAPH_FIELDS:
        np.testing.assert_array_equal(getattr(g, f), reference[platform][f], err_msg=f'graph {coretype} {f}')
