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

"""The controller node: one of the synchronization laws (SC–DC, APD–DC, …) between encoders and amplifiers.

Per /joint_states message for tick k it looks up the reference for tick k in its buffer (streamed ahead by the
trajectory node), runs ``Controller.step`` of parasync_core — the law's kernels the in-process runner runs, on
``controller.engine`` (numpy or numba: the same numbers) — and publishes the command on /joint_commands stamped
t_k.
A tick whose reference has not arrived is held until it does (never acted on without one). It stops when the plant
announces ``run_complete``.
"""
from __future__ import annotations

import sys

import numpy as np
from rcl_interfaces.msg import SetParametersResult
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from parasync_core import topics, wire
from parasync_core.control.controller import Controller, Reference
from parasync_core.params.reader import ConfigError, Flat
from parasync_core.refbuffer import ReferenceBuffer
from parasync_core.setups import controller_from
from parasync_ros import graph, params
from parasync_ros.stamps import tick_of_ns

NAME = 'controller'


def warm_up(setup) -> None:
    """Compile the law's kernels now (or load them from numba's cache), with one step of a throwaway controller of
    ``setup`` (they are built once per process: the node's controller calls the same compiled code). Else the
    first step compiles them — seconds from a cold cache, inside tick 0, while the plant waits only
    ``safety.command_wait`` for that tick's command and then goes on without it."""
    if setup.engine == 'numba':
        q, x = np.zeros(setup.n_joints), np.zeros(setup.task_dims)
        Controller(setup).step(q, Reference(q, q, q, x, x, x), setup.servo_period)


def tunable(setup, declaration, key: str) -> bool:
    """Only the active law's gains may change during a run (their declarations say ``runtime``)."""
    return bool(declaration and declaration.runtime and key.startswith(f'gains.{setup.law.name}.'))


def overflowed(missing: int, first: int, depth: int) -> str:
    """What a gap in the ticks taken means. /joint_states is reliable and the plant skips no tick, so ticks
    ``missing`` … ``first`` − 1 arrived and were dropped from a full history (``depth`` samples): the controller
    fell behind by more than its queue holds (paused, or starved of CPU) while the plant went on without it."""
    ticks = f'tick {missing}' if first == missing + 1 else f'ticks {missing}…{first - 1}'
    return (f'{topics.JOINT_STATES} of {ticks} lost to a full queue (depth {depth}; tick {first} was taken next): '
            'the controller fell behind — paused or starved of CPU — while the plant went on without its commands')


class ControllerNode(graph.GraphNode):
    def __init__(self) -> None:
        super().__init__(NAME)
        self.setup, self.flat, opts = self.configure(controller_from, tunable)
        self.with_recorder, self.timeout = opts.recorder, opts.timeout
        self.controller = Controller(self.setup)   # the law's kernels on controller.engine (compiled here, or loaded)
        warm_up(self.setup)
        self.retuned: tuple[dict, object] | None = None
        self.add_on_set_parameters_callback(self.on_set_parameters)
        self.tick_ns = topics.tick_ns(self.setup.servo_period)
        self.need_task = self.setup.law.needs_task
        self.buffer = ReferenceBuffer()
        self.measurements: dict[int, np.ndarray] = {}
        self.next_tick = 0
        self.lost: str | None = None
        self.codec: wire.JointStateCodec | None = None   # /joint_commands, with the names /joint_states has
        self.cmd_pub = self.publisher(JointState, topics.JOINT_COMMANDS)
        self.subscribe(JointState, topics.JOINT_STATES, self.on_state, raw=True)
        for topic, space in ((topics.REFERENCE_JOINT, 'joint'), (topics.REFERENCE_TASK, 'task')):
            self.subscribe(JointTrajectory, topic, lambda m, s=space: self.on_reference(m, s), raw=True)
        self.start_loop(opts.wait)

    def on_set_parameters(self, changes) -> SetParametersResult:
        """Validate a gain change with the same builders as start-up; apply it from the next tick on."""
        values = {**self.flat.values, **{p.name: params.plain(p.value) for p in changes}}
        flat = Flat(self.flat.node, values, {**self.flat.origin, **{p.name: '<set_parameters>' for p in changes}})
        try:
            new = Controller(controller_from(flat))
        except (ConfigError, ValueError) as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        self.flat = flat
        self.retuned = ({p.name: params.plain(p.value) for p in changes}, new)
        return SetParametersResult(successful=True)

    def apply_retune(self, k: int) -> None:
        changes, new = self.retuned
        self.retuned = None
        self.controller.retune(new)
        self.event('parameters_changed', tick=k, changes=changes)
        self.get_logger().info(f'gains changed from tick {k}: {changes}')

    # -- callbacks (serialized messages: parasync_core.wire) -----------------------------------------------
    def on_reference(self, data: bytes, space: str) -> None:
        ref = wire.decode_joint_trajectory(data)
        self.buffer.add(space, tick_of_ns(ref.stamp_ns, self.tick_ns), ref.positions, ref.velocities,
                        ref.accelerations)
        self.answer_ready_ticks()

    def on_state(self, data: bytes) -> None:
        stamp_ns, names, position, _, _ = wire.decode_joint_state(data)
        if self.codec is None or self.codec.names != names:
            self.codec = wire.JointStateCodec(names)
        self.measurements[tick_of_ns(stamp_ns, self.tick_ns)] = position
        self.answer_ready_ticks()

    def answer_ready_ticks(self) -> None:
        """Answer every buffered measurement, in tick order, whose reference is here."""
        if self.measurements and self.next_tick not in self.measurements and min(self.measurements) > self.next_tick:
            self.lost = overflowed(self.next_tick, min(self.measurements), topics.QOS[topics.JOINT_STATES].depth)
        while self.next_tick in self.measurements:
            k = self.next_tick
            ref = self.buffer.get(k, self.need_task)
            if ref is None:
                return
            if self.retuned is not None:
                self.apply_retune(k)
            u = self.controller.step(self.measurements.pop(k), ref, self.setup.servo_period)
            self.cmd_pub.publish(self.codec.encode(k * self.tick_ns, effort=u))
            self.count(topics.JOINT_COMMANDS)
            self.next_tick = k + 1
            self.buffer.release_before(k + 1)

    def run(self) -> None:
        self.start()
        self.spin_until(self.done, 'the end of the run')
        self.end()

    def start(self) -> None:
        """Matched, the first reference here: announce ``ready`` (from then on callbacks do the work)."""
        self.wait_for_subscribers({topics.JOINT_COMMANDS: self.cmd_pub}, 1 + self.with_recorder)
        self.wait_for_publishers([topics.JOINT_STATES])
        self.spin_until(lambda: self.buffer.get(0, self.need_task) is not None, 'the reference for tick 0')
        self.event('ready', law=self.setup.law.name)
        self.event('controller_info', law=self.setup.law.name, servo_period=self.setup.servo_period,
                   command_limit=self.setup.command_limit, tde_condition=self.setup.tde_condition,
                   sources=params.params_files(sys.argv))

    def done(self) -> bool:
        return self.seen('run_complete', 'plant') or self.lost is not None

    def end(self) -> None:
        if self.lost:
            raise RuntimeError(f'lock-step broken: {self.lost}')
        self.finish()


def main() -> None:
    graph.main(NAME, ControllerNode, lambda node: node.run())


if __name__ == '__main__':
    main()
