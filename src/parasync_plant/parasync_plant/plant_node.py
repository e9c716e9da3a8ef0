"""The plant node: the stand-in for the PMAC cabinet and the TAPMP it drives.

Lock-step servo cycle, one tick k at sim time t_k = k Ts:
  1. publish /clock = t_k and /joint_states (encoder reading q_k, backward-difference velocity, the force applied
     over the last period);
  2. wait for the /joint_commands message stamped t_k;
  3. advance the core plant one servo period (``parasync_core.plant.transition``).
After tick N − 1 it publishes the final state (tick N), announces ``run_complete`` and its counts, and exits.
The physics, the noise generator and their order of use are exactly those of ``parasync_core.runner.run``.
"""
from __future__ import annotations

import sys
import time

import numpy as np
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from parasync_core import plant as pl
from parasync_core import topics
from parasync_core.config import plant_from
from parasync_core.runner import start_state
from parasync_ros import graph, params
from parasync_ros.stamps import tick_of, time_msg

NAME = 'plant'


class PlantNode(graph.GraphNode):
    def __init__(self) -> None:
        super().__init__(NAME)
        flat = params.flat_from_node(self, sys.argv)
        self.setup = plant_from(flat)
        params.redeclare_described(self, flat, lambda key: False)
        g = graph.GraphOptions.read(flat)
        self.peers, self.with_recorder, self.progress_every, self.timeout = list(g.peers), g.recorder, g.progress_every, g.timeout
        self.clock_every = g.clock_every
        self.p = self.setup.params
        self.tick_ns = topics.tick_ns(self.p.servo_period)
        self.names = topics.joint_names(self.p.n_joints)
        self.rng = np.random.default_rng(self.setup.seed)
        self.state = start_state(self.setup)
        self.command: dict[int, np.ndarray] = {}
        self.clock_pub = self.publisher(Clock, topics.CLOCK)
        self.js_pub = self.publisher(JointState, topics.JOINT_STATES)
        self.subscribe(JointState, topics.JOINT_COMMANDS, self.on_command)

    def on_command(self, msg: JointState) -> None:
        self.command[tick_of(msg.header.stamp, self.tick_ns)] = np.asarray(msg.effort, dtype=float)

    def publish_tick(self, k: int, q: np.ndarray, q_prev: np.ndarray | None) -> None:
        stamp = time_msg(k * self.tick_ns)
        if k % self.clock_every == 0 or k == self.setup.ticks:
            self.clock_pub.publish(Clock(clock=stamp))
            self.count(topics.CLOCK)
        msg = JointState(name=self.names)
        msg.header.stamp = stamp
        msg.position = q.tolist()
        msg.velocity = ((q - q_prev) / self.p.servo_period).tolist() if q_prev is not None else [0.0] * len(q)
        msg.effort = self.state.applied.tolist()
        self.js_pub.publish(msg)
        self.count(topics.JOINT_STATES)

    def handshake(self) -> None:
        n_sub = 1 + self.with_recorder
        self.wait_for_subscribers({topics.JOINT_STATES: self.js_pub, topics.CLOCK: self.clock_pub}, n_sub)
        self.wait_for_publishers([topics.JOINT_COMMANDS])
        waiting = self.peers + (['recorder'] if self.with_recorder else [])
        self.spin_until(lambda: all(self.seen('ready', n) or self.seen('recorder_ready', n) for n in waiting),
                        f'ready events from {waiting}')
        if self.with_recorder:
            self.wait_for_recorder([topics.CLOCK, topics.JOINT_STATES, topics.JOINT_COMMANDS,
                                    topics.REFERENCE_JOINT, topics.REFERENCE_TASK])
        self.event('run_info', servo_period=self.p.servo_period, ticks=self.setup.ticks, n_joints=self.p.n_joints,
                   L1=self.p.body.L1, platform='tapmp', seed=self.setup.seed, sources=params.params_files(sys.argv))

    def run(self) -> None:
        self.handshake()
        N, q_prev, t0, last = self.setup.ticks, None, time.monotonic(), time.monotonic()
        for k in range(N):
            q = pl.measure(self.state, self.rng, self.p)
            self.publish_tick(k, q, q_prev)
            self.spin_until(lambda: k in self.command, f'the command for tick {k}')
            self.state = pl.transition(self.state, self.command.pop(k), self.p)
            q_prev = q
            if time.monotonic() - last >= self.progress_every:
                last = time.monotonic()
                self.get_logger().info(f'tick {k + 1}/{N} ({(k + 1) / (last - t0):.0f} ticks/s)')
        self.publish_tick(N, pl.measure(self.state, self.rng, self.p), q_prev)
        wall = time.monotonic() - t0
        self.event('run_complete', ticks=N, wall_time=wall, ticks_per_second=N / wall if wall > 0 else None)
        self.get_logger().info(f'run complete: {N} ticks in {wall:.2f} s ({N / wall:.0f} ticks/s)')
        self.finish()


def main() -> None:
    graph.main(NAME, PlantNode, lambda node: node.run())


if __name__ == '__main__':
    main()
