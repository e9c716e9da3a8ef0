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

"""Sim stamps and QoS profiles: integer nanoseconds exactly, the topics table mapped field by field."""
import pytest
from builtin_interfaces.msg import Duration, Time
from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy

from parasync_core import topics
from parasync_ros import qos, stamps


@pytest.mark.parametrize('ns', [0, 1, 999_999_999, 1_000_000_000, 2_500_000_001, 86_400 * 10**9 + 7])
def test_stamp_nanoseconds(ns):
    sec, nanosec = divmod(ns, 10**9)
    assert stamps.ns_of(Time(sec=sec, nanosec=nanosec)) == stamps.ns_of(Duration(sec=sec, nanosec=nanosec)) == ns


def test_tick_of_10_khz_stamps_is_exact_far_into_a_run():
    tick_ns = topics.tick_ns(1e-4)
    assert tick_ns == 100_000
    for k in (0, 1, 24_999, 10**7 + 3):
        sec, nanosec = divmod(k * tick_ns, 10**9)
        assert stamps.tick_of(Time(sec=sec, nanosec=nanosec), tick_ns) == k
    assert stamps.tick_of_ns(3 * tick_ns + tick_ns // 2 - 1, tick_ns) == 3   # nearest tick


def test_every_topic_profile_is_the_table():
    expect = {'reliable': ReliabilityPolicy.RELIABLE, 'best_effort': ReliabilityPolicy.BEST_EFFORT,
              'volatile': DurabilityPolicy.VOLATILE, 'transient_local': DurabilityPolicy.TRANSIENT_LOCAL}
    for topic, q in topics.QOS.items():
        p = qos.profile(topic)
        assert (p.history, p.depth) == (HistoryPolicy.KEEP_LAST, q.depth)
        assert (p.reliability, p.durability) == (expect[q.reliability], expect[q.durability])
    assert qos.profile(topics.EVENTS).durability == DurabilityPolicy.TRANSIENT_LOCAL
    with pytest.raises(KeyError):
        qos.to_rclpy(topics.Qos(depth=1, reliability='sometimes'))
