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

"""Shared test set-up: ROS discovery confined to this machine, one DDS domain per test process."""
from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / 'config'

# The network rule: DDS discovery never leaves localhost, and parallel runs do not share a domain.
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
if 'ROS_DOMAIN_ID' not in os.environ:           # claimed like the scripts' domains (tests/domains.py)
    sys.path.insert(0, str(Path(__file__).parent))
    import domains
    os.environ['ROS_DOMAIN_ID'] = str(domains.claim())
# the Fast DDS writer defaults every script uses (scripts/ros_env.sh, config/fastdds.xml)
os.environ.setdefault('FASTRTPS_DEFAULT_PROFILES_FILE', str(CONFIG / 'fastdds.xml'))


@pytest.fixture
def default_config() -> list[str]:
    """The main job's configuration files (default experiment, SC–DC)."""
    return [str(CONFIG / 'tapmp_sim.yaml'), str(CONFIG / 'laws' / 'sc_dc.yaml')]


PLATFORMS_DIR = ROOT / 'tests' / 'platforms'


@pytest.fixture
def stage(monkeypatch):
    """The test-only platform ``stage2`` (tests/platforms) on sys.path (this process) and on PYTHONPATH (the nodes a
    test starts)."""
    from parasync_core import platforms
    monkeypatch.syspath_prepend(str(PLATFORMS_DIR))
    monkeypatch.setenv('PYTHONPATH', os.pathsep.join([str(PLATFORMS_DIR), os.environ.get('PYTHONPATH', '')]))
    platforms.rescan()
    yield platforms.get('stage2')
    sys.modules.pop('parasync_stage2', None)
    monkeypatch.undo()
    platforms.rescan()


def venv_bin(name: str) -> str:
    """An executable installed next to the running interpreter (the project venv's console scripts)."""
    return str(Path(sys.executable).parent / name)


# The suite in two parts (README "Tests"). ``graph``: the modules whose tests start processes (node graphs over DDS,
# the run and job scripts, colcon and pip builds, Dask workers, nodes that check parameters). ``slow``: long
# in-process comparisons (every law × platform × option in both engines). Everything else, with the packages' own
# tests (src/<pkg>/test), is the fast unit subset: ``scripts/test.sh -m "not graph and not slow"``. A module of
# mostly fast tests marks its few others itself (``@pytest.mark.graph``: test_truth, test_sweep).
MARKED = {
    'graph': frozenset({'test_cabinet_graph', 'test_colcon', 'test_ctl', 'test_exit_status', 'test_faults_table',
                        'test_graph',
                        'test_isolation', 'test_outputs', 'test_par4_graph', 'test_parameter_schema',
                        'test_platform_registry', 'test_portability', 'test_realtime', 'test_recorder_node',
                        'test_runtime_params', 'test_tune'}),
    'slow': frozenset({'test_calibrate', 'test_engines'}),
}


def pytest_collection_modifyitems(config, items) -> None:
    for item in items:
        for marker, modules in MARKED.items():
            if item.path.stem in modules:
                item.add_marker(marker)
