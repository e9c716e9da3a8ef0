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

"""The recorder node: every graph topic, serialized bytes as received, into one rosbag2-compatible MCAP bag.

Parameters: ``output`` (the bag folder, required; parent directories are created), ``topics`` (default: all of
:data:`parasync_core.topics.TYPES`), ``stop_on_complete`` (true), ``expect_nodes`` (plant, controller,
trajectory), ``timeout`` (30 s of wall time without any message → close and exit), ``chunk_size`` (bytes),
``queue_depth`` (10000: reader history per topic, whatever the topic's own depth), ``stream_reliability``
(reliable: how the per-tick streams are read, see the parameter's description), ``batch_ms`` (2 ms pause
after each batch of takes, so it wakes a few hundred times per second instead of once per message).

Log time = publish time = the simulated stamp in the message (clock / header.stamp, read from the CDR bytes
without deserializing); /parasync/events (no header) gets the latest /clock stamp (before any /clock: the
latest header stamp, else 0).

Stop protocol: each node ends by publishing ``{"event": "published", "node": …, "counts": {topic: n}}`` on
/parasync/events. Start-up: the recorder publishes ``recorder_ready`` once its subscriptions exist, and
``{"event": "recorder_matched", "node": "recorder", "publishers": {topic: n}}`` whenever the number of
publishers its subscriptions have matched changes: a publisher waits for its topics to be counted there
before its first message (get_subscription_count() alone is one-sided: early samples can still be lost).
With ``stop_on_complete``, once every node in ``expect_nodes`` has done so and the bag
holds at least the announced counts, the recorder closes the bag and exits 0. SIGINT / SIGTERM close the bag
cleanly (summary, footer, metadata) and exit 0; the timeout closes it too and exits 3 (run incomplete).
A write that fails (a full disk) stops the writing, not the recorder: one line in its log, the bag ends after its
last complete chunk (:class:`~.bag_writer.BagWriter`), the recorder goes on taking (and dropping) messages so the
graph runs to its end undisturbed, and exits 5 (:data:`EXIT_WRITE_FAILED`) when every node has announced its counts.
The ``parasync`` metadata record holds the counts, the announced counts and whether the run completed.

Loop: :class:`parasync_ros.graph.Loop`, as every graph node's — one rcl wait set built once, serialized takes
straight from the subscription handles (no deserialization), each message written as it is taken; standalone a
loop of its own, composed into the cabinet that process's. ``main`` is :func:`parasync_ros.graph.main`.
"""
from __future__ import annotations

import importlib
import json
import signal
import sys
import time
from typing import Any, Callable

import rclpy
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from std_msgs.msg import String

from parasync_core import topics as tp
from parasync_core import wire
from parasync_core.params.reader import ConfigError, Reader
from parasync_ros import graph
from parasync_ros.params import flat_from_node, own_sections, params_files, redeclare_described
from parasync_ros.qos import to_rclpy

from .bag_writer import BagWriter
from .qos import offered_profile
from .recorder_params import RECORDER, check_run

EXIT_OK = 0
EXIT_TIMEOUT = 3
#: a write to the bag failed (e.g. ENOSPC): the run went on, the bag ends after its last complete chunk
EXIT_WRITE_FAILED = 5
#: Longest a wait blocks, so signals and the timeout are seen promptly (the loop never waits when busy).
WAIT_S = 0.1
#: The recorder's parameters that may change while it records.
RUNTIME = ('timeout', 'flush_every', 'batch_ms')
_NAME = 'recorder'
#: Names of the signals received (SIGINT / SIGTERM handlers only record them; the loop sees them ≤ 0.1 s later).
_SIGNALLED: list[str] = []


def _on_signal(signum: int, _frame: Any) -> None:
    _SIGNALLED.append(signal.Signals(signum).name)


def message_class(msgtype: str) -> type:
    """The rclpy message class of ``pkg/msg/Type``."""
    pkg, ns, name = msgtype.split('/')
    return getattr(importlib.import_module(f'{pkg}.{ns}'), name)


class Recorder(Node):
    """Subscribes to the graph's topics and writes them to a BagWriter; see the module docstring."""

    def __init__(self, composed: bool = False, argv: list[str] | None = None, **kwargs):
        """``composed``: the recorder shares a process and its wait loop with other nodes (the composed cabinet,
        ``parasync_ros.graph.Loop``) and ``run`` is not used; standalone it records on a Loop of its own. Either
        way each message is written from its subscription's callback and the loop calls ``housekeeping``.
        ``argv``: the command line (default sys.argv), whose parameter files are checked as ``parasync-sim
        --check`` checks them."""
        argv = sys.argv if argv is None else argv
        super().__init__(_NAME, parameter_overrides=own_sections(_NAME, argv), **kwargs)
        self.composed = composed
        r = self._read_parameters(argv)
        self.output = r('output')
        r.require('output', bool(self.output), 'the bag folder to write', self.output)
        self.topics = list(r('topics'))
        self.stop_on_complete = r('stop_on_complete')
        self.expect_nodes = list(r('expect_nodes'))
        self.timeout = r('timeout')
        chunk_size = r('chunk_size')
        self.queue_depth = r('queue_depth')
        self.stream_reliability = r('stream_reliability')
        self.batch_s = r('batch_ms') * 1e-3
        self.flush_every = r('flush_every')
        self._flushed_at = time.monotonic()

        try:
            self.bag = BagWriter(self.output, chunk_size=chunk_size)
        except OSError as exc:       # an existing bag (never overwritten), an unusable directory
            raise ConfigError(f'output: {self.output}: {exc.strerror or exc}') from exc
        try:
            self._setup()
        except BaseException:
            self.bag.close(extra_metadata={'node': _NAME, 'completed': 'false', 'stop_reason': 'setup failed'})
            raise

    def _setup(self) -> None:
        for topic in self.topics:     # recorded under the names this node resolves (namespace, remaps)
            self.bag.add_topic(topic, tp.TYPES[topic], name=self.resolve_topic_name(topic))
        self._unoffered = set(self.topics)       # topics whose offered QoS the bag has not been given yet
        self.published: dict[str, dict[str, int]] = {}
        self.events_seen = 0
        self.clock_ns: int | None = None
        self.header_ns = 0
        self.completed = False
        self.stop_reason = ''
        self.last_message = time.monotonic()
        self.first_message: float | None = None
        self._stamped = {t: tp.TYPES[t] in wire.STAMPED_TYPES for t in self.topics}
        self.received = 0                        # messages taken (written, or dropped after a write failed)
        self._seen = 0                           # ``received`` when activity was last noted

        self.subs = {topic: self.create_subscription(message_class(tp.TYPES[topic]), topic, self._write_cb(topic),
                                                     self._reader_qos(topic), raw=True)
                     for topic in self.topics}
        self.matched: dict[str, int] = {}
        self.loop: graph.Loop | None = None if self.composed else graph.Loop([self], 'waitset')
        self.events_pub = self.create_publisher(String, tp.EVENTS, to_rclpy(tp.EVENTS_QOS))
        mode = 'composed' if self.loop is None else 'waitset' if self.loop.waitset else 'executor'
        self.get_logger().info(f'recording {len(self.topics)} topics to {self.output} ({mode})')
        self.publish_event({'event': 'recorder_ready', 'node': _NAME, 'output': self.output,
                            'topics': self.topics})

    def _read_parameters(self, argv: list[str]) -> Reader:
        """The recorder's parameters (:data:`~parasync_record.recorder_params.RECORDER`): the run's parameter files
        checked first, as ``parasync-sim --check`` checks them (:func:`~.recorder_params.check_run`); then every
        parameter declared with its default, the values rclpy holds (files and ``-p``) validated by the core's
        :class:`~parasync_core.params.reader.Reader`, and re-declared with their descriptors (read only but the
        timing ones), so rclpy's own range checks never see a value the core has not checked."""
        if params_files(argv):
            check_run(params_files(argv))
        for p in RECORDER:
            default = list(p.default) if isinstance(p.default, tuple) else p.default
            self.declare_parameter(p.name, default, ParameterDescriptor(dynamic_typing=True))
        flat = flat_from_node(self, argv)
        r = Reader(flat, RECORDER)
        for p in RECORDER:
            r(p.name)
        redeclare_described(self, flat, RECORDER, lambda key: key in RUNTIME)
        return r

    def _reader_qos(self, topic: str):
        """The graph's QoS for ``topic`` with a history of at least ``queue_depth``: a KEEP_LAST reader whose
        history is full drops its oldest unread sample silently (reliability does not help), and reader
        depth is local, so publishers' (shallow) profiles stay compatible. The per-tick streams
        (``topics.STREAMS``) are read with ``stream_reliability``."""
        q = tp.QOS[topic]
        rel = self.stream_reliability if topic in tp.STREAMS else q.reliability
        return to_rclpy(tp.Qos(max(q.depth, self.queue_depth), rel, q.durability))

    def _write_cb(self, topic: str) -> Callable[[bytes], None]:
        return lambda data: self.write(topic, data)

    def _note_activity(self, now: float) -> bool:
        """Whether messages were written since the last call (then ``last_message`` = now)."""
        if self.received == self._seen:
            return False
        self._seen = self.received
        if self.first_message is None:
            self.first_message = now
        self.last_message = now
        return True

    def housekeeping(self) -> None:
        """Besides writing (the loop calls this every 50 ms): note activity, announce matched publishers, flush a
        chunk every ``flush_every`` s."""
        now = time.monotonic()
        self._note_activity(now)
        if self.flush_every and now - self._flushed_at >= self.flush_every and self.bag.failed is None:
            self._flushed_at = now
            try:
                self.bag.flush()
            except OSError as exc:
                self._stop_writing(exc)
        self.announce_matched()

    def announce_matched(self) -> bool:
        """Publish ``recorder_matched`` with the publishers each subscription has matched, if that changed.

        A publisher's own get_subscription_count() only says that its writer matched the recorder; samples
        sent before the recorder's reader matched the writer are lost (volatile QoS). Publishers that must
        not lose their first messages wait for this event to count them too.
        """
        counts = {topic: sub.get_publisher_count() for topic, sub in self.subs.items()}
        if counts == self.matched:
            return False
        for topic in self.topics:
            self.offer(topic)
        self.matched = counts
        self.publish_event({'event': 'recorder_matched', 'node': _NAME, 'publishers': counts})
        return True

    def offer(self, topic: str) -> None:
        """Hand the bag the QoS profiles the publishers of ``topic`` offer, as their endpoints report them."""
        self.bag.offer(topic, [endpoint_profile(i.qos_profile) for i in self.get_publishers_info_by_topic(
            self.resolve_topic_name(topic))])
        self._unoffered.discard(topic)

    # -- receiving ----------------------------------------------------------------------------------------
    def publish_event(self, event: dict) -> None:
        self.events_pub.publish(String(data=json.dumps(event)))

    def write(self, topic: str, data: bytes) -> None:
        """Record one serialized message at its sim stamp (log and publish time: the bag's origin + stamp; a
        String at the latest /clock, else the latest JointState stamp); a topic's first message comes with the
        profiles its publishers offer. After a failed write it is only taken (see the module docstring)."""
        self.received += 1
        if topic in self._unoffered:
            self.offer(topic)
        if self._stamped[topic]:
            t = wire.stamp_ns(data)
            if topic == tp.CLOCK:
                self.clock_ns = t
            elif t > self.header_ns and topic in (tp.JOINT_STATES, tp.JOINT_COMMANDS):
                self.header_ns = t
        else:
            t = self.clock_ns if self.clock_ns is not None else self.header_ns
        if self.bag.failed is None:
            try:
                self.bag.write(topic, data, t)
            except OSError as exc:
                self._stop_writing(exc)
        if topic == tp.EVENTS:
            self._on_event(data)

    def _stop_writing(self, exc: OSError) -> None:
        """The bag could not be written: say so once; the writer has cut the file back to its last whole record."""
        self.get_logger().error(f'stopped writing {self.output} at t = {self.header_ns * 1e-9:.4f} s: '
                                f'{exc.strerror or exc}; the bag ends after its last complete chunk, the run goes on')

    def _on_event(self, data: bytes) -> None:
        self.events_seen += 1
        try:
            event = json.loads(wire.decode_string(data))
        except ValueError:
            return
        if isinstance(event, dict) and event.get('event') == 'published' and isinstance(event.get('counts'), dict):
            node = str(event.get('node', ''))
            self.published[node] = {str(k): int(v) for k, v in event['counts'].items()}
            self.get_logger().info(f'{node} published {self.published[node]}')

    def expected_counts(self) -> dict[str, int]:
        """Announced counts of the expected nodes, summed per recorded topic."""
        want: dict[str, int] = {}
        for node in self.expect_nodes:
            for topic, n in self.published.get(node, {}).items():
                if topic in self._stamped:
                    want[topic] = want.get(topic, 0) + n
        return want

    def is_complete(self) -> bool:
        if not all(n in self.published for n in self.expect_nodes) or self.bag.failed is not None:
            return False
        have = self.bag.counts()
        return all(have.get(t, 0) >= n for t, n in self.expected_counts().items())

    def finished(self) -> bool:
        """The run is over for the recorder: the bag holds every announced message, or (after a failed write)
        every expected node has announced its counts."""
        if self.bag.failed is not None:
            return all(n in self.published for n in self.expect_nodes)
        return self.is_complete()

    def end_of_run(self) -> None:
        """Stop once :meth:`finished`: complete, or with the write failure as the reason."""
        self.completed = self.is_complete()
        self.request_stop('complete' if self.completed else 'write failed')

    # -- main loop ----------------------------------------------------------------------------------------
    def request_stop(self, reason: str) -> None:
        if not self.stop_reason:
            self.stop_reason = reason

    def run(self) -> int:
        """Record until complete, signalled or timed out (standalone); closes the bag; returns the exit code."""
        while not self.stop_reason:
            if _SIGNALLED:
                self.request_stop(_SIGNALLED[0])
                break
            self.loop.pump(WAIT_S)            # what has arrived, written; else a wait for it; housekeeping
            now = time.monotonic()
            took = self._note_activity(now)
            if self.stop_on_complete and self.published and self.finished():
                self.end_of_run()
                break
            if took:
                if self.batch_s > 0:
                    time.sleep(self.batch_s)  # let messages accumulate: fewer wake-ups, less CPU stolen
                continue
            if self.timeout > 0 and now - self.last_message > self.timeout:
                self.get_logger().warning(f'no message for {self.timeout:g} s: giving up')
                self.request_stop('timeout')
                break
            if not rclpy.ok(context=self.context):
                self.request_stop('shutdown')
                break
        return self.close()

    def close(self) -> int:
        """Take what is still queued, close the bag with the ``parasync`` record; returns the exit code."""
        if self.bag.closed:
            return self._exit_code()
        try:
            while self.loop is not None and self.loop.take():
                pass
        except Exception as exc:  # noqa: BLE001 - never lose the bag over a late message
            self.get_logger().error(f'final drain failed: {exc}')
        if not self.completed and self.stop_on_complete and self.published and self.is_complete():
            self.completed = True
        counts = self.bag.counts()
        try:
            self._close_bag(counts)
        except OSError as exc:
            self._stop_writing(exc)
        total = sum(counts.values())
        span = self.last_message - self.first_message if self.first_message is not None else 0.0
        rate = f', {total / span:.0f} msg/s over {span:.2f} s' if span > 0 else ''
        written = 'closed' if self.bag.failed is None else 'cut after its last complete chunk:'
        self.get_logger().info(f'{written} {self.output} ({self.stop_reason}, completed={self.completed}{rate}): '
                               f'{counts}')
        return self._exit_code()

    def _close_bag(self, counts: dict[str, int]) -> None:
        self.bag.close(extra_metadata={
            'node': _NAME,
            'completed': json.dumps(self.completed),
            'stop_reason': self.stop_reason or 'closed',
            'counts': json.dumps(counts),
            'expected_counts': json.dumps(self.expected_counts()),
            'published': json.dumps(self.published),
            'expect_nodes': json.dumps(self.expect_nodes),
            'topics': json.dumps(self.topics),
            'namespace': self.get_namespace(),
        })

    def _exit_code(self) -> int:
        if self.bag.failed is not None:
            return EXIT_WRITE_FAILED
        return EXIT_TIMEOUT if self.stop_reason == 'timeout' and self.stop_on_complete else EXIT_OK

    def destroy_node(self) -> None:
        """Close the bag first if it is still open (an error or a signal ended the run)."""
        if not self.bag.closed:
            self.close()
        super().destroy_node()


def endpoint_profile(q) -> dict[str, Any]:
    """The rosbag2 form of the QoSProfile an endpoint reports (a remote writer's history is ``unknown``, depth 0:
    discovery does not carry them)."""
    return offered_profile(q.history.name.lower(), q.depth, q.reliability.name.lower(), q.durability.name.lower(),
                           q.deadline.nanoseconds, q.lifespan.nanoseconds, q.liveliness.name.lower(),
                           q.liveliness_lease_duration.nanoseconds, q.avoid_ros_namespace_conventions)


def main() -> None:
    """Console script ``recorder_node``: ``recorder_node --ros-args -p output:=bags/run``."""
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, _on_signal)
    graph.main(_NAME, Recorder, Recorder.run, signals=False)


if __name__ == '__main__':
    main()
