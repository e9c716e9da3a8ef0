"""A reference chunk: the stamp of its first tick, point j at j·Ts, the values as given."""
import numpy as np

from parasync_ros.stamps import ns_of
from parasync_traj.trajectory_node import chunk_message


def test_chunk_stamps_and_points():
    tick_ns, k0 = 100_000, 2_500                       # 10 kHz, the chunk starting at t = 0.25 s
    pos = np.arange(12.0).reshape(4, 3) * 1e-3
    msg = chunk_message(['q1', 'q2', 'q3'], k0, tick_ns, pos, 2 * pos, 3 * pos)
    assert msg.joint_names == ['q1', 'q2', 'q3']
    assert ns_of(msg.header.stamp) == 250_000_000
    assert [ns_of(p.time_from_start) for p in msg.points] == [0, 100_000, 200_000, 300_000]
    assert np.array_equal([p.positions for p in msg.points], pos)
    assert np.array_equal([p.accelerations for p in msg.points], 3 * pos)
