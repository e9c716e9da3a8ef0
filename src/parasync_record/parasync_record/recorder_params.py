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

"""The recorder node's parameters, declared as data (``parasync_core.params.declare``): the node declares them
with their descriptors, ``parasync-sim --check`` validates a file's ``recorder`` section with them."""
from __future__ import annotations

from parasync_core import topics as tp
from pathlib import Path

from parasync_core.params.declare import Declarations, Param
from parasync_core.params.reader import Reader, load_param_files
from parasync_core.setups import ROS_NAME, RunConfig, declarations, load_run, platform_of


from .bag_writer import DEFAULT_CHUNK_SIZE

DEFAULT_QUEUE_DEPTH = 10000         # reader history per topic: ≥ 3 s of the graph's ≈ 3,000 messages/s per topic

RECORDER = Declarations.of([
    Param('output', 'string', '', '', 'the bag folder to write (required; rosbag2 layout: <name>/<name>_0.mcap and '
          'metadata.yaml; refused if it exists)'),
    Param('topics', 'string_array', tuple(tp.TYPES), '', 'topics to record', choices=tuple(tp.TYPES)),
    Param('stop_on_complete', 'bool', True, '', 'close and exit once every expected node announced its counts and '
          'they are all recorded'),
    Param('expect_nodes', 'string_array', ('plant', 'controller', 'trajectory'), '', 'nodes whose "published" event '
          'ends the run', name_pattern=ROS_NAME),
    Param('timeout', 'double', 30.0, 's', 'wall time without any message after which the recorder closes the bag '
          'and exits', low=0.0, open_low=True, high=1e6),
    Param('chunk_size', 'integer', DEFAULT_CHUNK_SIZE, 'bytes', 'MCAP chunk size (a killed recorder loses at most '
          'the open chunk)', low=1024, high=1 << 30),
    Param('queue_depth', 'integer', DEFAULT_QUEUE_DEPTH, '', "history depth of each subscription (at least the "
          "topic's own): unread messages the recorder can fall behind by before DDS drops the oldest",
          low=1, high=1_000_000),
    Param('stream_reliability', 'string', 'reliable', '', "QoS of the recorder's readers of the per-tick streams "
          '(/clock, /joint_states, /joint_commands): a reliable reader in another process costs the lock-step '
          'loop ≈ 20–50 µs per publish, a best-effort one less but may drop what it cannot keep up with',
          choices=('reliable', 'best_effort')),
    Param('flush_every', 'double', 0.5, 's', 'wall time between forced chunk flushes: a killed recorder loses at '
          'most this much (0: flush only when a chunk is full)', low=0.0, high=3600.0),
    Param('batch_ms', 'double', 2.0, 'ms', 'after taking messages, sleep this long before the next take (0: take '
          'as soon as data arrive)', low=0.0, high=1000.0),
])


def check_run(paths: list[str | Path]) -> RunConfig:
    """The run configuration of ``paths`` with every section validated, the recorder's included (a ConfigError
    naming file, node and key): what ``parasync-sim --check`` and every node of the graph refuse."""
    cfg = load_run(paths)
    flat = load_param_files(paths)['recorder']
    platform = platform_of(flat)
    Reader(flat, declarations('recorder', platform) + RECORDER, platform.n_joints).check_unknown()
    return cfg
