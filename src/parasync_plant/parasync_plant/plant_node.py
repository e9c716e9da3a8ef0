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

"""The plant node: the stand-in for the cabinet (PMAC, STM32) and the robot it drives.

Per servo tick k at sim time t_k = k Ts (``parasync_core.sim``: the plant's ``measure``, the cabinet's ``read``
and ``drive``, the plant's ``transition`` — the in-process runner's kernels, in its order):
  1. read the encoders through the cabinet (encoder faults, following-error and soft-limit checks);
  2. publish /clock (every ``graph.clock_every`` ticks), /joint_states (reading, backward-difference
     velocity, the force applied over the last period) and, with ``graph.truth``, /parasync/truth (the true joint
     positions and pose: simulation only, what no rig can publish);
  3. get the command for tick k — lock-step: wait for it (a run is reproducible bit for bit); real time: take
     the newest command that has arrived by the tick's deadline;
  4. pass it through the cabinet (validation, watchdog, DAC, injected faults, e-stop) and advance one period.
After tick N − 1 it publishes the final state (tick N), ``run_complete`` with the servo statistics, and exits.

Services (std_srvs/Trigger): ``~/estop``, ``~/enable``, and ``~/fault/<name>`` for every configured fault.
Cabinet events go to /parasync/events; /diagnostics carries servo, amplifier, following-error and fault status.
"""
from __future__ import annotations

import sys
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

from parasync_core import topics, wire
from parasync_core.control.controller import Reference
from parasync_core.refbuffer import ReferenceBuffer
from parasync_core.servo_stats import ServoStats
from parasync_core.setups import plant_from
from parasync_core.sim.plant import NoiseStream
from parasync_core.sim.reference import reading_before
from parasync_core.sim.runner import noise_width
from parasync_core.sim.servo import Rig
from parasync_ros import graph, params
from parasync_ros.stamps import tick_of_ns

NAME = 'plant'
SERVICE_EVERY = 50   # real time: ticks between executor passes (services, events)


class PlantNode(graph.GraphNode):
    def __init__(self) -> None:
        super().__init__(NAME)
        self.setup, _, self.g = self.configure(plant_from)
        self.platform = self.setup.platform
        self.timeout = self.g.timeout
        self.ts = self.setup.servo_period
        self.tick_ns = topics.tick_ns(self.ts)
        self.names = topics.joint_names(self.setup.n_joints)
        self.widths = noise_width(self.setup)
        self.noise = NoiseStream(self.setup.seed, sum(self.widths))
        self.rig = Rig(self.setup)          # the per-tick kernels on plant.engine (compiled in tick 0, or loaded)
        self.cabinet = self.rig.cabinet
        self.stats = ServoStats(self.ts)
        self.requests: list[tuple[str, str | None]] = []
        self.sent_events = 0
        self.command: dict[int, np.ndarray] = {}
        self.references = ReferenceBuffer()
        self.clock_pub = self.publisher(Clock, topics.CLOCK)
        self.js_pub = self.publisher(JointState, topics.JOINT_STATES)
        self.js_codec = wire.JointStateCodec(self.names)
        self.truth_pub = self.publisher(JointState, topics.TRUTH) if self.g.truth else None
        self.truth_codec = wire.JointStateCodec(topics.truth_names(self.setup.n_joints, self.platform.task_axes))
        self.diag_pub = self.publisher(DiagnosticArray, topics.DIAGNOSTICS)
        self.subscribe(JointState, topics.JOINT_COMMANDS, self.on_command, raw=True)
        self.subscribe(JointTrajectory, topics.REFERENCE_JOINT, self.on_reference, raw=True)
        self.create_service(Trigger, '~/estop', lambda req, res: self.request(res, 'estop'))
        self.create_service(Trigger, '~/enable', lambda req, res: self.request(res, 'enable'))
        for f in self.setup.safety.faults:
            self.create_service(Trigger, f'~/fault/{f.name}', lambda req, res, n=f.name: self.request(res, 'fault', n))
        self.start_loop(self.g.wait)

    # -- callbacks (serialized messages: parasync_core.wire) -----------------------------------------------
    def on_command(self, data: bytes) -> None:
        stamp_ns, _, _, _, effort = wire.decode_joint_state(data)
        self.command[tick_of_ns(stamp_ns, self.tick_ns)] = effort

    def on_reference(self, data: bytes) -> None:
        ref = wire.decode_joint_trajectory(data)
        self.references.add('joint', tick_of_ns(ref.stamp_ns, self.tick_ns), ref.positions, ref.velocities,
                            ref.accelerations)

    def request(self, res: Trigger.Response, what: str, fault: str | None = None) -> Trigger.Response:
        """Service requests take effect at the start of the next tick (never in the middle of one)."""
        self.requests.append((what, fault))
        res.success, res.message = True, f'{what} {fault or ""}'.strip() + ' at the next tick'
        return res

    # -- one tick ----------------------------------------------------------------------------------------
    def apply_requests(self, k: int) -> None:
        for what, fault in self.requests:
            if what == 'estop':
                self.cabinet.estop(k)
            elif what == 'enable':
                self.cabinet.enable(k)
            else:
                self.cabinet.trigger(fault, k)
        self.requests.clear()

    def reference(self, k: int, wait: bool) -> Reference | None:
        """The joint reference of tick k for the following-error check (lock-step waits for it)."""
        if wait:
            self.spin_until(lambda: self.references.get(k, need_task=False) is not None,
                            f'the reference for tick {k}')
        ref = self.references.get(k, need_task=False)
        self.references.release_before(k)
        return ref

    def reading_before_start(self, q: np.ndarray, ref: Reference | None) -> np.ndarray | None:
        """The reading a flying start implies one period before tick 0 (so tick 0's velocity is that of the
        motion, as the controller's differentiator starts; ``parasync_core.control.controller``), else None."""
        if ref is None or self.setup.start != 'on_trajectory':
            return None
        return np.array([reading_before(a, v, acc, self.ts) for a, v, acc in zip(q, ref.qd, ref.qdd)])

    def publish_tick(self, k: int, q: np.ndarray, q_prev: np.ndarray | None) -> None:
        if k % self.g.clock_every == 0 or k == self.setup.ticks:
            self.clock_pub.publish(wire.encode_clock(k * self.tick_ns))
            self.count(topics.CLOCK)
        velocity = (q - q_prev) / self.ts if q_prev is not None else [0.0] * len(q)
        self.js_pub.publish(self.js_codec.encode(k * self.tick_ns, q, velocity, self.rig.plant.state.applied))
        self.count(topics.JOINT_STATES)
        if self.truth_pub is not None:
            q_true, x_true = self.rig.truth()
            self.truth_pub.publish(self.truth_codec.encode(k * self.tick_ns, [*q_true, *x_true]))
            self.count(topics.TRUTH)

    def publish_events(self) -> None:
        for e in self.cabinet.events[self.sent_events:]:
            self.event(e['event'], **{key: v for key, v in e.items() if key != 'event'})
        self.sent_events = len(self.cabinet.events)

    def publish_diagnostics(self, k: int) -> None:
        st, servo = self.cabinet.status(), self.stats.summary()
        kv = lambda d: tuple((str(a), str(b)) for a, b in d.items())  # noqa: E731
        ok, warn, err = 0, 1, 2                     # diagnostic_msgs/DiagnosticStatus OK, WARN, ERROR
        Status = wire.DiagnosticStatus
        self.diag_pub.publish(wire.encode_diagnostics(k * self.tick_ns, [
            Status(warn if servo['overruns'] or servo['missed_commands'] else ok, 'parasync/plant: servo loop',
                   f'{self.g.mode}, tick {k}', self.platform.name, kv({'tick': k, **servo})),
            Status(ok if st['enabled'] else err, 'parasync/plant: amplifiers',
                   'enabled' if st['enabled'] else f"disabled: {st['trip']}", self.platform.name,
                   kv({'enabled': st['enabled'], 'trip': st['trip'], 'command_unit': self.setup.command_unit})),
            Status(warn if self.cabinet.warning.any() else ok, 'parasync/plant: following error',
                   f'max |q_d − q| [{self.platform.units.joint}]', self.platform.name,
                   kv(dict(zip(self.names, st['max_following_error'])))),
            Status(warn if st['active_faults'] else ok, 'parasync/plant: faults',
                   ', '.join(st['active_faults']) or 'none', self.platform.name, kv({'active': st['active_faults']}))]))
        self.count(topics.DIAGNOSTICS)

    def command_lockstep(self, k: int) -> np.ndarray | None:
        """Wait for the command of tick k; after the first miss only one servo period (the watchdog counts).
        With the amplifiers off the loop still waits: the controller keeps computing and nothing is lost."""
        first = self.cabinet.missing == 0
        self.wait_for(lambda: k in self.command, self.setup.safety.command_wait if first else self.ts)
        u = self.command.pop(k, None)
        if u is None and first:
            self.get_logger().warning(f'lock-step: no command for tick {k} within {self.setup.safety.command_wait:g} '
                                      's of wall time; going on without it (the watchdog counts), so this run no '
                                      'longer equals its in-process run')
        return u

    def command_realtime(self, k: int) -> np.ndarray | None:
        """The newest command answering tick k − 1 or later; older ones arrived too late."""
        self.loop.take()
        if k % SERVICE_EVERY == 0:
            self.loop.service()  # services, parameters, a composed recorder's flush, a few times per second
        fresh = None
        for j in sorted(self.command):
            u = self.command.pop(j)
            if j >= k - 1:
                fresh = u
            else:
                self.stats.late_commands += 1
        if fresh is None and k > 0:
            self.stats.missed_commands += 1
        return fresh

    def normals(self) -> tuple[np.ndarray | None, np.ndarray | None]:
        """This tick's standard normals of the encoder noise and of the noise bursts (one draw per tick from the
        noise stream, in the in-process runner's order)."""
        z = self.noise.tick()
        a, b = self.widths
        return (z[:a] if a else None), (z[a:a + b] if b else None)

    def step(self, k: int, q_prev: np.ndarray | None, realtime: bool) -> np.ndarray:
        self.apply_requests(k)
        ref = self.reference(k, not realtime)
        q = self.rig.sense(k, *self.normals(), None if ref is None else ref.q)
        if k == 0:
            q_prev = self.reading_before_start(q, ref)
        if not realtime or k % self.g.publish_every == 0:
            self.publish_tick(k, q, q_prev)
        u = self.command_realtime(k) if realtime and k > 0 else self.command_lockstep(k)
        self.rig.actuate(k, u)
        self.publish_events()
        if k % self.g.diagnostics_every == 0:
            self.publish_diagnostics(k)
        return q

    # -- the run -----------------------------------------------------------------------------------------
    def handshake(self) -> None:
        n_sub = 1 + self.g.recorder
        self.wait_for_subscribers({topics.JOINT_STATES: self.js_pub, topics.CLOCK: self.clock_pub}, n_sub)
        self.wait_for_publishers([topics.JOINT_COMMANDS, topics.REFERENCE_JOINT])
        waiting = list(self.g.peers) + (['recorder'] if self.g.recorder else [])
        self.spin_until(lambda: all(self.seen('ready', n) or self.seen('recorder_ready', n) for n in waiting),
                        f'ready events from {waiting}')
        if self.g.recorder:
            self.wait_for_recorder([topics.CLOCK, topics.JOINT_STATES, topics.JOINT_COMMANDS,
                                    topics.REFERENCE_JOINT, topics.REFERENCE_TASK, topics.DIAGNOSTICS]
                                   + [topics.TRUTH] * self.g.truth)
        self.event('run_info', servo_period=self.ts, ticks=self.setup.ticks, n_joints=self.setup.n_joints,
                   platform=self.platform.name, scenario=self.setup.scenario, effort_limit=self.setup.effort_limit,
                   seed=self.setup.seed, mode=self.g.mode, sources=params.params_files(sys.argv),
                   rig=self.setup.run_info())

    def run(self) -> None:
        self.handshake()
        realtime = self.g.mode == 'realtime'
        if realtime:  # first calls are slow (lazy imports, caches): make them before the clock starts
            warm = Rig(self.setup)
            warm.sense(0)
            warm.actuate(0, np.zeros(self.setup.n_joints))
            self.publish_diagnostics(0)
        N, Ts, q_prev = self.setup.ticks, self.ts, None
        t0 = last = time.monotonic()
        for k in range(N):
            scheduled = t0 + k * Ts
            if realtime:
                self.sleep_until(scheduled)
            started = time.monotonic()
            q_prev = self.step(k, q_prev, realtime)
            if realtime and k == 0:   # tick 0 waits for the controller's first answer, then the clock runs
                t0 = time.monotonic()
                continue
            self.stats.tick(scheduled if realtime else started, started, time.monotonic())
            if started - last >= self.g.progress_every:
                last = started
                self.get_logger().info(f'tick {k + 1}/{N} ({(k + 1) / (started - t0):.0f} ticks/s)')
        self.publish_tick(N, self.rig.plant.measure(self.normals()[0]), q_prev)
        self.publish_diagnostics(N)
        wall = time.monotonic() - t0
        servo = self.stats.summary() if realtime else {}
        self.event('run_complete', ticks=N, wall_time=wall, ticks_per_second=N / wall if wall > 0 else None,
                   mode=self.g.mode, servo=servo, cabinet=self.cabinet.status())
        self.get_logger().info(f'run complete: {N} ticks in {wall:.2f} s ({N / wall:.0f} ticks/s)'
                               + (f', servo {servo}' if realtime else ''))
        self.finish()

    @staticmethod
    def sleep_until(deadline: float) -> None:
        """Sleep to the tick's scheduled start (no busy wait: on 2 cores it would starve the DDS threads)."""
        left = deadline - time.monotonic()
        if left > 0:
            time.sleep(left)


def main() -> None:
    graph.main(NAME, PlantNode, lambda node: node.run())


if __name__ == '__main__':
    main()
