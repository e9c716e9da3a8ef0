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

"""Helpers for tests that run the real node graph (separate processes over Fast DDS on localhost)."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

from conftest import CONFIG, ROOT  # noqa: F401 (CONFIG re-exported for tests)

SCRIPT = ROOT / 'scripts' / 'run_experiment.sh'


def short_config(tmp: Path, duration: float, **shared) -> Path:
    """A /** overlay shortening the run (and any other shared keys)."""
    lines = ['/**:', '  ros__parameters:', f'    duration: {duration}']
    lines += [f'    {k}: {v}' for k, v in shared.items()]
    path = tmp / f'short_{duration}.yaml'
    path.write_text('\n'.join(lines) + '\n')
    return path


def configs(law: str, *overlays: Path) -> list[str]:
    return [str(CONFIG / 'tapmp_sim.yaml'), str(CONFIG / 'laws' / f'{law}.yaml'), *map(str, overlays)]


def start(bag: Path, cfgs: list[str], *extra: str, env: dict | None = None) -> subprocess.Popen:
    """Start run_experiment.sh in its own process group (so a test can Ctrl-C it like a terminal would), with
    ``env`` added to the environment."""
    return subprocess.Popen(['bash', str(SCRIPT), '--bag', str(bag), *extra, *cfgs], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True,
                            env={**os.environ, **(env or {})})


def shared_domain() -> dict:
    """The environment that starts a run in this test process's own claimed domain (tests/domains.py), not in one
    of its own: several cabinets in one domain."""
    return {'PARASYNC_DOMAIN_ID': os.environ['ROS_DOMAIN_ID']}


def run(bag: Path, cfgs: list[str], *extra: str, timeout: float = 180) -> subprocess.CompletedProcess:
    p = start(bag, cfgs, *extra)
    out, _ = p.communicate(timeout=timeout)
    return subprocess.CompletedProcess(p.args, p.returncode, out)


def wait_for_progress(log: Path, min_lines: int = 1, timeout: float = 180) -> None:
    """Block until the plant has logged progress (the lock-step loop is running)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if log.exists() and log.read_text().count('tick ') >= min_lines:
            return
        time.sleep(0.1)
    raise TimeoutError(f'no progress in {log}')


def node_pid(logs: Path, exe: str, timeout: float = 120) -> int:
    """The pid of node ``exe`` of a run, from its supervisor's record ``<logs>/supervisor.json`` (the nodes run in a
    process group of their own, not the script's)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            return json.loads((logs / 'supervisor.json').read_text())['pids'][exe]
        except (OSError, ValueError, KeyError):
            time.sleep(0.05)
    raise TimeoutError(f'no pid of {exe} in {logs}')


def kill_node(logs: Path, exe: str, sig: int = signal.SIGKILL) -> None:
    os.kill(node_pid(logs, exe), sig)


def ctrl_c(p: subprocess.Popen) -> None:
    os.killpg(p.pid, signal.SIGINT)


def assert_graph_equals_in_process_with_engines(tmp: Path, plant: str, controller: str) -> None:
    """A 0.1 s SC–DC graph run with the given node engines equals the in-process runner (numpy) bit for bit."""
    import numpy as np
    from parasync_core.sim import runner
    from parasync_record import analysis
    engine = tmp / 'engine.yaml'
    engine.write_text(f'plant:\n  ros__parameters:\n    engine: {plant}\n'
                      f'controller:\n  ros__parameters:\n    engine: {controller}\n')
    cfgs = configs('sc_dc', short_config(tmp, 0.1), engine)
    bag = tmp / 'engines.mcap'
    done = run(bag, cfgs)
    assert done.returncode == 0, done.stdout
    g, r = analysis.load_run(bag), runner.run_files(cfgs)
    assert len(g.t) == len(r.t) == 1000
    for f in ('t', 'q_meas', 'q_ref', 'qd_ref', 'qdd_ref', 'x_ref', 'xd_ref', 'xdd_ref', 'command', 'applied',
              'x_true', 'q_true'):
        np.testing.assert_array_equal(getattr(g, f), getattr(r, f), err_msg=f)
