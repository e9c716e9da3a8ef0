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

"""The launch files' one implementation (``launch/*.launch.py``, for ``ros2 launch`` on a ROS 2 install): the
processes of a run per ``graph.deployment``, in the order ``scripts/run_experiment.sh`` starts them, each with
every parameter file, as the script does (tests/test_launch.py holds the two together).

The recorder starts first and the plant last: the plant waits for every peer's ``ready`` before tick 0. The
processes marked ``recorder`` also get the run's recorder file (``recorder: {ros__parameters: {output: BAG}}``),
written beside the bag folder as ``<name>.recorder.yaml``. launch and launch_ros are imported only by
:func:`experiment`, so the rest runs (and is tested) without them.
"""
from __future__ import annotations

import os
import time
from pathlib import Path
from typing import NamedTuple

from parasync_core.params.reader import load_param_files
from parasync_core.topics import ros_args
from parasync_record.outputs import new_bag, new_file
from parasync_record.supervisor import nodes_of
from parasync_ros.graph import GraphOptions

PACKAGE = 'parasync_plant'


class Process(NamedTuple):
    package: str
    executable: str
    recorder: bool = False      # the recorder runs in this process: it gets the recorder file


#: the run supervisor's processes (``parasync_record.supervisor.nodes_of``, what the run script starts), per deployment
NODES: dict[str, tuple[Process, ...]] = {
    d: tuple(Process(n.pkg, n.exe, bool(n.extra)) for n in nodes_of(d, '')) for d in ('composed', 'separate')}


def run_files(config_dir: str | Path, template: str, values: dict[str, str], extra: str) -> list[str]:
    """The run's parameter files: ``template`` (names relative to ``config_dir``, ``{arg}`` the launch arguments)
    followed by the ``extra`` overlays (space-separated; relative names are the package's too)."""
    return [os.path.join(config_dir, f) for f in (template.format(**values).split() + extra.split())]


def deployment_of(configs: list[str]) -> str:
    """``graph.deployment`` of the run the parameter files describe (the plant's value, as the run script reads it)."""
    return GraphOptions.read(load_param_files(configs)['plant']).deployment


def recorder_file(bag: str | os.PathLike) -> Path:
    """Write the recorder's parameter file for ``bag`` beside it and return its path; neither may exist yet (a run
    never overwrites: :class:`parasync_record.outputs.OutputError` names the path)."""
    bag_path = new_bag(bag, '--bag')
    path = new_file(bag_path.parent / f'{bag_path.name}.recorder.yaml', 'recorder file')
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(f'recorder:\n  ros__parameters:\n    output: {bag_path}\n', encoding='utf-8')
    return path


def experiment(template: str, arguments: dict[str, tuple[str, str]]):
    """A LaunchDescription of one run: ``arguments`` (name → (default, description)) fill ``template``; ``config``
    adds overlays, ``namespace`` puts the cabinet below one (:func:`parasync_core.topics.ros_args`, as the run
    script's ``--namespace``) and ``bag`` names the bag folder (default bags/<date-time>/run below the working
    directory).
    DDS stays on this machine (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST) with the package's Fast DDS profile; the
    domain is the caller's ROS_DOMAIN_ID."""
    from ament_index_python.packages import get_package_share_directory
    from launch import LaunchDescription
    from launch.actions import DeclareLaunchArgument, OpaqueFunction, SetEnvironmentVariable
    from launch.substitutions import LaunchConfiguration
    from launch_ros.actions import Node

    config_dir = os.path.join(get_package_share_directory(PACKAGE), 'config')

    def processes(context):
        names = (*arguments, 'config', 'bag', 'namespace')
        arg = {name: LaunchConfiguration(name).perform(context) for name in names}
        configs = run_files(config_dir, template, arg, arg['config'])
        bag = arg['bag'] or os.path.join(os.getcwd(), 'bags', time.strftime('%Y%m%d-%H%M%S'), 'run')
        recorder = str(recorder_file(bag))
        return [Node(package=p.package, executable=p.executable, output='screen',
                     ros_arguments=ros_args(arg['namespace']),
                     parameters=[*configs, *([recorder] if p.recorder else [])])
                for p in NODES[deployment_of(configs)]]

    return LaunchDescription([
        *(DeclareLaunchArgument(name, default_value=default, description=text)
          for name, (default, text) in arguments.items()),
        DeclareLaunchArgument('config', default_value='', description='overlays, space-separated (relative: the '
                              "package's config/), after the others"),
        DeclareLaunchArgument('bag', default_value='', description='the bag folder to record (refused if it exists)'),
        DeclareLaunchArgument('namespace', default_value='', description="the cabinet's namespace, e.g. /cab1 "
                              '(every node, topic and service below it, /clock too)'),
        SetEnvironmentVariable('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST'),
        SetEnvironmentVariable('FASTRTPS_DEFAULT_PROFILES_FILE', os.environ.get(
            'FASTRTPS_DEFAULT_PROFILES_FILE', os.path.join(config_dir, 'fastdds.xml'))),
        OpaqueFunction(function=processes),
    ])
