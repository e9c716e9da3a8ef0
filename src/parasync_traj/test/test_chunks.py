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

"""A reference chunk: the stamp of its first tick, point j at j·Ts, the values as given."""
import numpy as np

from parasync_core import wire
from parasync_traj.trajectory_node import chunk_message


def test_chunk_stamps_and_points():
    tick_ns, k0 = 100_000, 2_500                       # 10 kHz, the chunk starting at t = 0.25 s
    pos = np.arange(12.0).reshape(4, 3) * 1e-3
    msg = wire.decode_joint_trajectory(chunk_message(['q1', 'q2', 'q3'], k0, tick_ns, pos, 2 * pos, 3 * pos))
    assert msg.names == ['q1', 'q2', 'q3']
    assert msg.stamp_ns == 250_000_000
    assert msg.time_from_start.tolist() == [0, 100_000, 200_000, 300_000]
    assert np.array_equal(msg.positions, pos) and np.array_equal(msg.accelerations, 3 * pos)
    assert np.array_equal(msg.velocities, 2 * pos)
