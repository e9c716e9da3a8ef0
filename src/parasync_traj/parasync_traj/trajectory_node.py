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

"""The trajectory node: streams the reference ahead of time, like a host feeding PMAC's rotary buffer.

It computes the whole reference once (``parasync_core.sim.reference.reference_arrays``, the in-process runner's
own kernels) and publishes it in chunks of ``chunk_points`` points on /reference/joint (q1 … qn) and
/reference/task (the platform's task axes) as trajectory_msgs/JointTrajectory: header.stamp = time of the chunk's
first point, point j at time_from_start = j Ts. It keeps ``lead_chunks`` chunks ahead of the plant's /clock.
"""
from __future__ import annotations

import numpy as np
from rosgraph_msgs.msg import Clock
from trajectory_msgs.msg import JointTrajectory

from parasync_core import topics, wire
from parasync_core.setups import reference_from
from parasync_core.sim.reference import reference_arrays
from parasync_ros import graph
from parasync_ros.stamps import tick_of

NAME = 'trajectory'


def chunk_message(names: list[str], k0: int, tick_ns: int, pos: np.ndarray, vel: np.ndarray,
                  acc: np.ndarray) -> bytes:
    """One chunk of reference points starting at tick ``k0``, serialized (published as it is)."""
    return wire.encode_joint_trajectory(k0 * tick_ns, names, pos, vel, acc,
                                        np.arange(len(pos), dtype=np.int64) * tick_ns)


class TrajectoryNode(graph.GraphNode):
    def __init__(self) -> None:
        super().__init__(NAME)
        self.setup, _, opts = self.configure(reference_from)
        self.with_recorder, self.timeout = opts.recorder, opts.timeout
        self.tick_ns = topics.tick_ns(self.setup.servo_period)
        self.ref = reference_arrays(self.setup)
        self.next_chunk = 0
        self.n_chunks = -(-self.setup.ticks // self.setup.chunk_points)
        self.clock_tick = -1
        self.pubs = {topics.REFERENCE_JOINT: self.publisher(JointTrajectory, topics.REFERENCE_JOINT),
                     topics.REFERENCE_TASK: self.publisher(JointTrajectory, topics.REFERENCE_TASK)}
        self.subscribe(Clock, topics.CLOCK, self.on_clock)
        self.start_loop(opts.wait)

    def on_clock(self, msg: Clock) -> None:
        self.clock_tick = tick_of(msg.clock, self.tick_ns)
        self.stream()

    def stream(self) -> None:
        """Publish chunks until ``lead_chunks`` of them lie ahead of the current clock tick."""
        n = self.setup.chunk_points
        current = max(self.clock_tick, 0) // n
        while self.next_chunk < self.n_chunks and self.next_chunk < current + self.setup.lead_chunks:
            k0 = self.next_chunk * n
            sl = slice(k0, min(k0 + n, self.setup.ticks))
            r = self.ref
            self.pubs[topics.REFERENCE_JOINT].publish(chunk_message(
                topics.joint_names(r.q.shape[1]), k0, self.tick_ns, r.q[sl], r.qd[sl], r.qdd[sl]))
            self.pubs[topics.REFERENCE_TASK].publish(chunk_message(
                list(self.setup.platform.task_axes), k0, self.tick_ns, r.x[sl], r.xd[sl], r.xdd[sl]))
            self.count(topics.REFERENCE_JOINT)
            self.count(topics.REFERENCE_TASK)
            self.next_chunk += 1

    def run(self) -> None:
        # /reference/joint feeds the controller and the plant's following-error check, /reference/task the
        # controller's dynamics compensation; the recorder takes both
        self.wait_for_subscribers({topics.REFERENCE_JOINT: self.pubs[topics.REFERENCE_JOINT]}, 2 + self.with_recorder)
        self.wait_for_subscribers({topics.REFERENCE_TASK: self.pubs[topics.REFERENCE_TASK]}, 1 + self.with_recorder)
        if self.with_recorder:
            self.wait_for_recorder(list(self.pubs))
        self.stream()
        self.event('ready', chunks=self.n_chunks, chunk_points=self.setup.chunk_points)
        self.spin_until(lambda: self.seen('run_complete', 'plant'), 'the end of the run')
        self.finish()


def main() -> None:
    graph.main(NAME, TrajectoryNode, lambda node: node.run())


if __name__ == '__main__':
    main()
