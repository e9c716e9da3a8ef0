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

"""The in-process runner: determinism, stability, and the paper's headline comparison (000 Tables 1–2)."""
import subprocess
import sys

import numpy as np
import pytest

from parasync_core import metrics, platforms
from parasync_core.setups import load_run
from parasync_core.sim import runner

from conftest import CONFIG

BASE = str(CONFIG / 'tapmp_sim.yaml')


def short(tmp_path, paths, duration=0.05, engine='numpy', **plant):
    """A run of ``paths`` cut to ``duration`` seconds, with some plant parameters overridden."""
    f = tmp_path / 'short.yaml'
    body = ', '.join(f'{k}: {v}' for k, v in plant.items())
    f.write_text(f"/**: {{ros__parameters: {{duration: {duration}}}}}\nplant: {{ros__parameters: {{{body}}}}}\n")
    return runner.run(load_run([*paths, str(f)]), engine)


def test_same_seed_same_arrays_other_seed_other_noise(tmp_path):
    a, b = short(tmp_path, [BASE]), short(tmp_path, [BASE])
    for f in ('q_meas', 'command', 'applied', 'x_true', 'q_true'):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f))
    c = short(tmp_path, [BASE], seed=2)
    assert not np.array_equal(a.q_meas, c.q_meas)


@pytest.fixture(scope='module')
def paper_runs():
    """The default experiment (Section 5.2, 2.5 s at 10 kHz) with each law (compiled: engine numba)."""
    return {law: runner.run_files([BASE, str(CONFIG / 'laws' / f'{law}.yaml')], 'numba') for law in ('apd_dc', 'sc_dc')}


def summaries(runs):
    out = {}
    for law, ts in runs.items():
        task = platforms.get(ts.meta['platform']).task_errors(ts.x_ref, ts.q_meas, ts.meta['rig'])   # x_d − FK(q)
        out[law] = metrics.summary(metrics.error_series(ts.t, ts.q_ref, ts.q_meas, task))
    return out


def test_sc_dc_beats_apd_dc_by_70_percent_on_every_motor(paper_runs):
    s = summaries(paper_runs)
    for group in ('tracking', 'synchronization'):
        red = metrics.reduction_percent(np.array(s['apd_dc'][group]['mae']), np.array(s['sc_dc'][group]['mae']))
        assert np.all(red >= 70.0), (group, red)


def test_errors_are_micrometre_level_with_table_1_pattern(paper_runs):
    s = summaries(paper_runs)
    apd = np.array(s['apd_dc']['tracking']['mae']) * 1e6
    sc = np.array(s['sc_dc']['tracking']['mae']) * 1e6
    assert np.all((1 < apd) & (apd < 50)) and np.all((0.2 < sc) & (sc < 10))
    assert apd[1] == apd.max()        # Table 1: the middle motor q2 is APD–DC's worst


def test_runs_are_stable_no_saturation_bounded_rms_force(paper_runs):
    for ts in paper_runs.values():
        assert np.all(np.isfinite(ts.applied))
        assert np.abs(ts.applied).max() < 0.2 * 300.0            # far from the 300 N amplifier limit
        rms = np.sqrt(np.mean(ts.applied ** 2, axis=0))
        hold = 1.842 * 9.8 / (2 * np.sqrt(3) / 3)                   # gravity share of motors 1 and 3 [N]
        assert np.all(rms < 2 * hold)
        # no limit cycle: the command's tick-to-tick jumps stay small compared with the force itself
        assert np.percentile(np.abs(np.diff(ts.applied, axis=0)), 99) < 1.0


def test_the_core_imports_and_runs_without_rclpy(tmp_path):
    overlay = tmp_path / 'short.yaml'
    overlay.write_text('/**: {ros__parameters: {duration: 0.01}}\n')
    code = ("import sys\n"
            "class Block:\n"
            "    def find_spec(self, name, *a):\n"
            "        if name.split('.')[0] in ('rclpy', 'rosidl_runtime_py'): raise ImportError('blocked ' + name)\n"
            "sys.meta_path.insert(0, Block())\n"
            "import parasync_core, parasync_core.sim.runner, parasync_core.metrics, parasync_core.topics\n"
            "from parasync_core import setups\n"
            "from parasync_core.sim import runner\n"
            f"cfg = setups.load_run([{BASE!r}, {str(overlay)!r}])\n"
            "ts = runner.run(cfg)\n"
            "assert 'rclpy' not in sys.modules\n"
            "print(ts.q_meas.shape)\n")
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == '(100, 3)'
