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

"""The composed cabinet: the plant, controller and recorder nodes in one process, one thread, one loop.

A PMAC (or STM32) cabinet runs the servo law and drives the motors on one CPU; ``graph.deployment: composed``
(the default) does the same with ParaSync's nodes. They stay ROS 2 nodes — ``plant``, ``controller``,
``recorder``, their own parameters, services, topics and QoS, every message on DDS — but share one
:class:`parasync_ros.graph.Loop`: the controller takes the plant's /joint_states, the plant the command and the
recorder both in the same pass, with no process wake-up (README, "Speed"). The recorder is the recorder node of
parasync_record in its composed form (it writes each message as it is taken); the trajectory node runs in a
process of its own, as in the separate deployment.

    ros2 run parasync_plant cabinet_node --ros-args --params-file config/<platform>_sim.yaml … --params-file rec.yaml

(``rec.yaml``: ``recorder: {ros__parameters: {output: bags/x/run}}``, as scripts/run_experiment.sh writes it).
"""
from __future__ import annotations

from parasync_control.controller_node import ControllerNode
from parasync_record.recorder_node import Recorder
from parasync_ros import graph

from .plant_node import PlantNode

NAME = 'cabinet'


def build() -> tuple:
    """(plant, controller) or, with ``graph.recorder``, (plant, controller, recorder), sharing one loop."""
    plant = PlantNode()
    controller = ControllerNode()
    recorder = Recorder(composed=True) if plant.g.recorder else None
    # one pass of the loop takes in this order: the controller answers the plant's tick k, then the plant
    # finds the answer in the same pass (plant first would need a second pass every tick), then the recorder
    nodes = [controller, plant] + ([recorder] if recorder else [])
    graph.compose(nodes, plant.g.wait)
    return (plant, controller) + ((recorder,) if recorder else ())


def run(nodes: tuple) -> int:
    """The controller's start-up (matched, first reference, ``ready``), the plant's run, the controller's end;
    then the recorder closes the bag once it holds every message the nodes announced (also after an error or
    Ctrl-C: then incomplete, and it says so). A bag that could not be written does not stop the cabinet: the run
    goes to its end and the exit status is the recorder's (5). Returns the exit status."""
    plant, controller, *rec = nodes
    code = 0
    try:
        controller.start()
        plant.run()
        controller.spin_until(controller.done, 'the end of the run')
        controller.end()
        if rec:
            plant.spin_until(rec[0].finished, 'every announced message in the bag', rec[0].timeout)
            rec[0].end_of_run()
    finally:
        if rec:
            rec[0].request_stop('cabinet stopped')
            code = rec[0].close()
    return code


def main() -> None:
    graph.main(NAME, build, run)


if __name__ == '__main__':
    main()
