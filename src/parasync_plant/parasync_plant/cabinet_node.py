"""The composed cabinet: the plant node and the controller node in one process, one thread, one loop.

A PMAC (or STM32) cabinet runs the servo law and drives the motors on one CPU; ``graph.deployment: composed``
(the default) does the same with ParaSync's two nodes. They stay two ROS 2 nodes — names ``plant`` and
``controller``, their own parameters, services, topics and QoS, every message on DDS and in the bag — but share
one :class:`parasync_ros.graph.Loop`: the plant's /joint_states is taken by the controller, and its
/joint_commands by the plant, in the same pass, with no process wake-up in between (README, "Speed"). The
trajectory and recorder nodes run in their own processes as in the separate deployment.

    ros2 run parasync_plant cabinet_node --ros-args --params-file config/tapmp_sim.yaml …
"""
from __future__ import annotations

from parasync_control.controller_node import ControllerNode
from parasync_ros import graph

from .plant_node import PlantNode

NAME = 'cabinet'


def build() -> tuple[PlantNode, ControllerNode]:
    plant, controller = PlantNode(), ControllerNode()
    # one pass of the loop takes in this order: the controller answers the plant's tick k, then the plant
    # finds the answer in the same pass (plant first would need a second pass every tick)
    graph.compose([controller, plant], plant.g.wait)
    return plant, controller


def run(nodes: tuple[PlantNode, ControllerNode]) -> None:
    """The controller's start-up (matched, first reference, ``ready``), the plant's run, the controller's end."""
    plant, controller = nodes
    controller.start()
    plant.run()
    controller.spin_until(controller.done, 'the end of the run')
    controller.end()


def main() -> None:
    graph.main(NAME, build, run)


if __name__ == '__main__':
    main()
