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

"""The same numbers on any CPU: the default experiment of every platform, both engines and the node graph, under
each OpenBLAS kernel this CPU can run and with the C library's CPU-specific functions masked, all equal bit for
bit.

OpenBLAS picks its kernels per CPU at start-up (``OPENBLAS_CORETYPE`` forces one). No run's numbers may depend on
that choice: the per-tick path calls no BLAS, LAPACK or numpy ufunc (``parasync_core.kernels``). Each kernel is
forced in fresh processes (OpenBLAS reads the variable once); only kernels this CPU can execute are forced
(Haswell needs AVX2 + FMA, Sandybridge AVX, SkylakeX AVX-512; Nehalem and Prescott run anywhere). A host that
sets ``OPENBLAS_CORETYPE`` itself (some do, for OpenBLAS builds that misbehave on their processors) keeps it:
the equality is then checked under its setting alone.

glibc too picks its ``sin``, ``cos``, ``tanh``, ``atan``… per CPU (FMA variants where the CPU has FMA and AVX2);
``GLIBC_TUNABLES=glibc.cpu.hwcaps=-…`` masks the features, as on a CPU without them. The per-tick path calls none
of them (``parasync_core.elementary``), so masking must change nothing, while it does change ``math.sin``'s bits
(checked first, so that the test proves something on this machine).
"""
import platform as host
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

import graph_runs as gr
from conftest import CONFIG, venv_bin

EXPERIMENTS = {'tapmp': [CONFIG / 'tapmp_sim.yaml', CONFIG / 'laws' / 'sc_dc.yaml'],
               'par4': [CONFIG / 'par4_sim.yaml', CONFIG / 'par4' / 'case1.yaml', CONFIG / 'laws' / 'spd_tde.yaml']}
FIELDS = ('t', 'q_meas', 'q_ref', 'qd_ref', 'qdd_ref', 'x_ref', 'xd_ref', 'xdd_ref', 'command', 'applied', 'x_true',
          'q_true')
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


#: glibc's x86-64 function variants and the CPU flags that select them
GLIBC_MASKS = {'AVX2': 'avx2', 'FMA': 'fma', 'FMA4': 'fma4', 'AVX': 'avx'}
LIBM_PROBE = ('import math, hashlib, struct; xs = [0.001 * k + 0.0003 for k in range(-200000, 200000)]; '
              'print(hashlib.sha1(struct.pack("400000d", *[math.sin(x) + math.tanh(x) for x in xs])).hexdigest())')


def env_with(coretype: str, tunables: str = '') -> dict:
    env = os.environ.copy()
    env['OPENBLAS_CORETYPE'] = coretype
    if tunables:
        env['GLIBC_TUNABLES'] = tunables
    return env


def glibc_mask() -> str:
    """GLIBC_TUNABLES masking every glibc x86-64 function variant this CPU would select ('' if none applies)."""
    if host.machine() not in ('x86_64', 'AMD64') or host.libc_ver()[0] != 'glibc' or os.environ.get('GLIBC_TUNABLES'):
        return ''
    have = [name for name, flag in GLIBC_MASKS.items() if flag in cpu_flags()]
    return 'glibc.cpu.hwcaps=' + ','.join('-' + n for n in have) if have else ''


def saved_run(tmp_path: Path, platform: str, engine: str, coretype: str, tunables: str = '') -> Path:
    out = tmp_path / f'{platform}_{engine}_{coretype}{"_masked" if tunables else ""}.npz'
    done = subprocess.run([venv_bin('parasync-sim'), '--engine', engine, '--save', str(out),
                           *map(str, EXPERIMENTS[platform])], env=env_with(coretype, tunables),
                          capture_output=True, text=True, timeout=600)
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


@pytest.mark.parametrize('platform', list(EXPERIMENTS))
def test_the_c_librarys_cpu_specific_functions_change_nothing(tmp_path, reference, platform):
    mask = glibc_mask()
    if not mask:
        pytest.skip('no glibc x86-64 function variant to mask here (or the host sets GLIBC_TUNABLES itself)')
    probe = [subprocess.run([venv_bin('python'), '-c', LIBM_PROBE], env=env_with(coretypes()[0], t),
                            capture_output=True, text=True, check=True).stdout for t in ('', mask)]
    if probe[0] == probe[1]:
        pytest.skip(f'{mask} does not change the C library\'s sin/tanh on this machine: nothing to prove')
    for engine in ('numpy', 'numba'):
        got = arrays(saved_run(tmp_path, platform, engine, coretypes()[0], mask))
        for f in FIELDS:
            np.testing.assert_array_equal(got[f], reference[platform][f], err_msg=f'{engine} {mask} {f}')


LOOP_PROBE = '''
import json, sys
from parasync_core import loop
from parasync_core.setups import load_run
lp = loop.linearize(load_run(sys.argv[1:]))
print(json.dumps([lp.spectral_radius] + [[m.gain_db, m.phase_deg, m.gain_crossover_hz] for m in lp.margins()]))
'''


def loop_numbers(platform: str, coretype: str) -> list:
    import json
    done = subprocess.run([venv_bin('python'), '-c', LOOP_PROBE, *map(str, EXPERIMENTS[platform])],
                          env=env_with(coretype), capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


@pytest.mark.parametrize('platform', list(EXPERIMENTS))
def test_the_loop_margins_use_lapack_and_agree_across_kernels_to_a_few_ulps(platform):
    """The linearized loop's margins are whole-array analysis on LAPACK (``parasync_core.loop``), so unlike the runs
    they are not bit-equal across OpenBLAS kernels; measured here: ≤ 3e-13 relative, ρ ≤ 1e-13. A margin test
    against a limit (the tuner's 6 dB / 45°) can therefore differ between CPUs only for a candidate that close to
    its limit."""
    ref, *others = [loop_numbers(platform, c) for c in coretypes()]
    for got in others:
        assert got[0] == pytest.approx(ref[0], rel=0, abs=1e-11)
        for a, b in zip(got[1:], ref[1:]):
            assert a == pytest.approx(b, rel=1e-10)
