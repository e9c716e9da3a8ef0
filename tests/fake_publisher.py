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

"""A stand-in for the graph, for the recorder's tests and throughput measurement (rclpy).

Waits until a recorder subscribes and announces (``recorder_matched``) that it matched our writers, publishes
``count`` ticks (/joint_states and /clock, stamps k · tick_ns, JointState position[i] = k + i), optionally paced
at ``rate`` ticks/s (0: as fast as possible), then the stop-protocol event ``{"event": "published", "node":
<node>, "counts": {…}}``, and waits for the acks. Prints what it did, and the reliability of the readers its
stream writers matched.

    python tests/fake_publisher.py --count 500 --node fake
"""
from __future__ import annotations

import argparse
import json
import sys
import time

import rclpy
from rclpy.duration import Duration
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from parasync_core import topics as tp

from parasync_ros.qos import to_rclpy


def _wait(cond, timeout: float, node) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        rclpy.spin_once(node, timeout_sec=0.02)
    return cond()


def _writer_qos(topic: str, depth: int):
    q = tp.QOS[topic]
    return to_rclpy(tp.Qos(max(q.depth, depth), q.reliability, q.durability))


def run(count: int, node_name: str = 'fake', tick_ns: int = 100_000, rate: float = 0.0, joints: int = 6,
        wait: float = 15.0, depth: int = 10000) -> dict:
    """Publish as described in the module docstring; returns timing info.

    ``depth``: writer history (at least the topic's): a reliable KEEP_LAST writer drops its oldest sample
    when that many are unacknowledged, which an unpaced burst reaches (the lock-stepped graph does not).
    """
    node = rclpy.create_node(node_name)
    try:
        js_pub = node.create_publisher(JointState, tp.JOINT_STATES, _writer_qos(tp.JOINT_STATES, depth))
        clk_pub = node.create_publisher(Clock, tp.CLOCK, _writer_qos(tp.CLOCK, depth))
        ev_pub = node.create_publisher(String, tp.EVENTS, to_rclpy(tp.EVENTS_QOS))
        pubs = (js_pub, clk_pub, ev_pub)
        matched: dict[str, int] = {}

        def on_event(msg: String) -> None:
            ev = json.loads(msg.data)
            if ev.get('event') == 'recorder_matched':
                matched.update(ev.get('publishers', {}))

        node.create_subscription(String, tp.EVENTS, on_event, to_rclpy(tp.EVENTS_QOS))
        if not _wait(lambda: all(p.get_subscription_count() > 0 for p in pubs)
                     and all(matched.get(t, 0) >= node.count_publishers(t) for t in (tp.JOINT_STATES, tp.CLOCK)),
                     wait, node):
            raise TimeoutError(f'no recorder subscribed and matched within {wait} s (matched: {matched})')
        readers = {t: sorted({i.qos_profile.reliability.name.lower()
                              for i in node.get_subscriptions_info_by_topic(t)}) for t in (tp.JOINT_STATES, tp.CLOCK)}
        names = tp.joint_names(joints)
        js = JointState(name=names, velocity=[0.0] * joints, effort=[0.0] * joints)
        clk = Clock()
        t0 = time.perf_counter()
        for k in range(count):
            ns = k * tick_ns
            sec, nsec = divmod(ns, 1_000_000_000)
            clk.clock.sec, clk.clock.nanosec = sec, nsec
            js.header.stamp.sec, js.header.stamp.nanosec = sec, nsec
            js.position = [float(k + i) for i in range(joints)]
            clk_pub.publish(clk)
            js_pub.publish(js)
            if rate > 0:
                delay = t0 + (k + 1) / rate - time.perf_counter()
                if delay > 0:
                    time.sleep(delay)
        elapsed = time.perf_counter() - t0
        counts = {tp.JOINT_STATES: count, tp.CLOCK: count}
        ev_pub.publish(String(data=json.dumps({'event': 'published', 'node': node_name, 'counts': counts})))
        for p in pubs:
            p.wait_for_all_acked(Duration(seconds=10))
        return {'count': count, 'elapsed_s': elapsed, 'ticks_per_s': count / elapsed if elapsed else 0.0,
                'readers': readers}
    finally:
        node.destroy_node()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--count', type=int, default=500)
    ap.add_argument('--node', default='fake')
    ap.add_argument('--tick-ns', type=int, default=100_000)
    ap.add_argument('--rate', type=float, default=0.0, help='ticks/s, 0 = as fast as possible')
    ap.add_argument('--joints', type=int, default=6)
    ap.add_argument('--wait', type=float, default=15.0, help='seconds to wait for the recorder')
    ap.add_argument('--depth', type=int, default=10000, help='writer history depth (at least the topic QoS)')
    a = ap.parse_args(argv)
    rclpy.init()
    try:
        info = run(a.count, a.node, a.tick_ns, a.rate, a.joints, a.wait, a.depth)
        print(json.dumps(info), flush=True)
        return 0
    except TimeoutError as exc:
        print(f'fake_publisher: {exc}', file=sys.stderr)
        return 2
    finally:
        rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main())
