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

"""parasync_core.topics QoS data → rclpy QoSProfile."""
from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from parasync_core import topics

_RELIABILITY = {'reliable': ReliabilityPolicy.RELIABLE, 'best_effort': ReliabilityPolicy.BEST_EFFORT}
_DURABILITY = {'volatile': DurabilityPolicy.VOLATILE, 'transient_local': DurabilityPolicy.TRANSIENT_LOCAL}


def to_rclpy(qos: topics.Qos) -> QoSProfile:
    """A keep-last ``qos.depth`` profile with ``qos``'s reliability and durability (KeyError for others)."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=int(qos.depth),
                      reliability=_RELIABILITY[qos.reliability], durability=_DURABILITY[qos.durability])


def profile(topic: str) -> QoSProfile:
    """The graph's QoS for ``topic`` (every publisher and subscriber uses the same profile)."""
    return to_rclpy(topics.QOS[topic])
