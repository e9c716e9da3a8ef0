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

"""parasync-sim: validation only, and a run saved with either engine gives the same arrays."""
import numpy as np

from parasync_record.sim_cli import main
from parasync_core.timeseries import TimeSeries

from conftest import CONFIG


def test_check_and_both_engines_save_identical_runs(tmp_path, capsys):
    short = tmp_path / 'short.yaml'
    short.write_text('/**: {ros__parameters: {duration: 0.02}}\n')
    files = [str(CONFIG / 'tapmp_sim.yaml'), str(CONFIG / 'laws' / 'sc_dc.yaml'), str(short)]
    assert main([*files, '--check']) == 0 and 'law sc_dc, 200 ticks' in capsys.readouterr().out
    for engine in ('numpy', 'numba'):
        assert main([*files, '--engine', engine, '--save', str(tmp_path / f'{engine}.npz')]) == 0
    a, b = TimeSeries.load(tmp_path / 'numpy.npz'), TimeSeries.load(tmp_path / 'numba.npz')
    for f in ('q_meas', 'command', 'applied'):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f))
    bad = tmp_path / 'bad.yaml'
    bad.write_text('plant: {ros__parameters: {seed: 1.5}}\n')
    assert main([*files, str(bad), '--check']) == 2
    assert 'bad.yaml: plant.seed: 1.5 would be ignored by node plant' in capsys.readouterr().err   # rcl keeps 1
