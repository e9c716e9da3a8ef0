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

"""Every configuration the package ships validates as the nodes validate it: each file's own example command, every
law on both platforms, every Par4 case; and the Fast DDS profile sets the writers' 50 ms heartbeat."""
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from parasync_core.control.laws import LAWS
from parasync_record.recorder_params import check_run

CONFIG = Path(__file__).resolve().parents[1] / 'config'
EXAMPLE = re.compile(r'run_experiment\.sh((?: config/\S+\.yaml)+)')


def examples() -> list[list[str]]:
    """The file lists of the ``scripts/run_experiment.sh config/…`` commands in the files' header comments."""
    return [[str(CONFIG / f.removeprefix('config/')) for f in m.group(1).split()]
            for p in sorted(CONFIG.rglob('*.yaml')) for m in EXAMPLE.finditer(p.read_text(encoding='utf-8'))]


def test_every_top_level_file_has_an_example_that_validates():
    runs = examples()
    named = {Path(f).name for run in runs for f in run}
    assert {p.name for p in CONFIG.glob('*.yaml')} <= named
    for run in runs:
        assert check_run(run).plant.ticks > 0, run


@pytest.mark.parametrize('law', sorted(LAWS))
def test_every_law_on_both_platforms(law):
    tapmp = check_run([str(CONFIG / 'tapmp_sim.yaml'), str(CONFIG / 'laws' / f'{law}.yaml')])
    assert (tapmp.controller.law.name, tapmp.plant.platform.name, tapmp.plant.ticks) == (law, 'tapmp', 25_000)
    for case in ('case1', 'case2', 'case3'):
        par4 = check_run([str(CONFIG / 'par4_sim.yaml'), str(CONFIG / 'par4' / f'{case}.yaml'),
                          str(CONFIG / 'laws' / f'{law}.yaml')])
        assert (par4.controller.law.name, par4.plant.platform.name, par4.plant.ticks) == (law, 'par4', 8_000)


def test_fastdds_profile_sets_a_50_ms_writer_heartbeat():
    ns = {'f': 'http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles'}
    writer = ET.parse(CONFIG / 'fastdds.xml').getroot().find('f:data_writer', ns)
    assert writer.get('is_default_profile') == 'true'
    beat = writer.find('f:times/f:heartbeatPeriod', ns)
    assert (int(beat.find('f:sec', ns).text), int(beat.find('f:nanosec', ns).text)) == (0, 50_000_000)
