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

"""What every ParaSync node does around its numerics: events, the start-up handshake, a clean main().

Start-up handshake (lock-step needs every peer matched before tick 0, or a message could be lost):
each node waits until its publishers have their expected subscribers (``get_subscription_count``) and then
announces ``{"event": "ready"}`` on /parasync/events (transient local). The plant starts tick 0 only after the
``ready`` of every peer it is told to wait for. At the end every node announces what it published
(``{"event": "published", "counts": …}``) — the recorder closes the bag when its counts equal those.
"""
from __future__ import annotations

import faulthandler
import json
import os
import signal
import sys
import time
from collections.abc import Callable
from contextlib import ExitStack
from dataclasses import dataclass, fields

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from std_msgs.msg import String

from parasync_core import topics
from parasync_core.params.reader import ConfigError, Flat, Reader
from parasync_core.setups import SHARED, declarations, load_run

from . import fastdds_shm, params
from .lifetime import stop_with_parent
from .qos import profile


TEARDOWN_TIMEOUT = 60.0   # s of wall time destroy_node + shutdown may take before the process is ended: Fast DDS's
#                           teardown spins while a discovery callback runs, tens of seconds even on an idle machine
#                           (eProsima/Fast-DDS#6513); 20 s ended a loaded run's complete recorder with status 1
EXECUTOR_EVERY = 0.05   # s of wall time between executor passes when waiting with the wait set


class WaitSet:
    """One rcl wait set over a list of subscriptions, built once (rclpy's executor rebuilds its own on every
    spin_once). Internal rclpy API, hence this wrapper; ``of`` returns None where it is missing."""

    def __init__(self, subs: list, context, impl) -> None:
        self.subs = subs
        self.ws = impl.WaitSet(len(subs), 0, 0, 0, 0, 0, context.handle)

    @classmethod
    def of(cls, subs: list, context) -> 'WaitSet | None':
        try:
            from rclpy.impl.implementation_singleton import rclpy_implementation as impl
            return cls(subs, context, impl)
        except (ImportError, AttributeError, TypeError):  # pragma: no cover - other rclpy versions
            return None

    def wait(self, timeout: float) -> None:
        """Block until a subscription has data or ``timeout`` s passed (handles held only meanwhile)."""
        with ExitStack() as held:
            self.ws.clear_entities()
            for sub in self.subs:
                held.enter_context(sub.handle)
                self.ws.add_subscription(sub.handle)
            self.ws.wait(int(timeout * 1e9))


class Loop:
    """How a process waits for and dispatches its messages: one executor over its nodes and, with ``graph.wait:
    waitset``, one wait set over all their subscriptions, whose messages are taken straight from the handles.

    One node per process normally. The composed cabinet (``compose``: plant, controller and recorder in one
    process) shares one loop: a message one node publishes is taken by the others in the same pass, with no
    wake-up — a lock-step tick then costs intra-process deliveries instead of cross-process round trips.
    """

    def __init__(self, nodes: list, wait: str) -> None:
        self.nodes = nodes
        self.executor = SingleThreadedExecutor(context=nodes[0].context)
        for node in nodes:
            self.executor.add_node(node)   # a node belongs to one executor: this replaces any earlier one
        named = [(topic, sub) for node in nodes for topic, sub in node.subs.items()]   # topic: the table's name
        self.waitset = WaitSet.of([sub for _, sub in named], nodes[0].context) if wait == 'waitset' else None
        takers = [(topic in topics.STREAMS, (sub.handle, getattr(sub.handle, 'take_message', None),
                                             sub.msg_type, sub.raw, sub.callback)) for topic, sub in named]
        self.hot = [t for hot, t in takers if hot]      # the per-tick streams: every pass
        self.cold = [t for hot, t in takers if not hot]  # events, references: when no stream had data, or 20×/s
        if any(t[1] is None for _, t in takers):  # pragma: no cover - other rclpy versions
            self.waitset = None
        self.executor_at = self.cold_at = 0.0
        # nodes that are not GraphNodes may have periodic work besides their callbacks (the composed recorder)
        self.housekeeping = [node.housekeeping for node in nodes if callable(getattr(node, 'housekeeping', None))]

    def pump(self, timeout: float) -> None:
        """Process what has arrived; if nothing had, wait up to ``timeout`` s for a message first."""
        now = time.monotonic()
        if now - self.executor_at > EXECUTOR_EVERY:
            self.executor_at = now
            self.service()
        if self.waitset is None:
            self.executor.spin_once(timeout_sec=timeout)
            return
        if not self.take():
            self.waitset.wait(timeout)
            self.take()

    def service(self) -> None:
        """What is not a per-tick message: services, parameters, sim time (one executor pass), housekeeping."""
        self.executor.spin_once(timeout_sec=0)
        for work in self.housekeeping:
            work()

    def take(self) -> int:
        """Take every waiting message of the per-tick streams — and of the other subscriptions if the streams
        had none or 50 ms have passed — and run the callbacks, without the executor (a real-time loop cannot
        afford ``spin_once``: ≈ 80 µs and one callback per call; an empty take costs ≈ 2 µs). Handle-level
        ``take_message`` is internal rclpy API (see ``__init__`` for the fallback). Returns how many."""
        if self.waitset is None:
            self.executor.spin_once(timeout_sec=0)
            return 0
        n = self._take(self.hot)
        now = time.monotonic()
        if not n or now - self.cold_at > EXECUTOR_EVERY:
            self.cold_at = now
            n += self._take(self.cold)
        return n

    @staticmethod
    def _take(takers: list) -> int:
        n = 0
        for handle, take, msg_type, raw, callback in takers:
            with handle:
                while (got := take(msg_type, raw)) is not None:
                    callback(got[0])   # GraphNode.subscribe's counted callback, or a composed recorder's
                    n += 1
        return n


def compose(nodes: list, wait: str) -> Loop:
    """Let ``nodes`` (built in this process; GraphNodes, or nodes with a ``subs`` dict of raw subscriptions and
    optionally a ``housekeeping()`` method) share one :class:`Loop`."""
    loop = Loop(nodes, wait)
    for node in nodes:
        node.loop = loop
    return loop


@dataclass(frozen=True)
class GraphOptions:
    """The ``graph.*`` keys: how the nodes find each other and wait (not part of the numerics). Declared with the
    shared parameters (``parasync_core.setups.SHARED``: meanings, defaults, ranges); in short:

    recorder, peers       a recorder is part of the graph; the nodes the plant waits for before tick 0
    progress_every        wall s between progress lines of the plant;  timeout: wall s a node waits for a peer
    mode                  'lockstep' (the plant waits for each command: reproducible bit for bit) | 'realtime'
    publish_every         real time: /joint_states every this many ticks;  diagnostics_every: /diagnostics
    wait                  'waitset' (one rcl wait set built once, messages taken straight from the subscriptions,
                          the executor every 50 ms for services) | 'executor' (rclpy's spin_once for everything);
                          both block in the kernel while nothing has arrived
    deployment            'composed' (plant, controller and recorder nodes in one process, ``cabinet_node``,
                          sharing one loop) | 'separate' (one process per node): the run script reads it
    cpu_affinity          'split' (the lock-step process(es) on the first usable CPU, the others elsewhere) | 'none'
    clock_every           /clock every this many ticks: lock-step logic never reads a clock, /clock only drives
                          the nodes' ROS time, and every message wakes every use_sim_time node
    truth                 the plant publishes its true state on /parasync/truth (simulation only)
    """

    recorder: bool
    peers: tuple[str, ...]
    progress_every: float
    timeout: float
    clock_every: int
    mode: str
    publish_every: int
    diagnostics_every: int
    wait: str
    deployment: str
    cpu_affinity: str
    truth: bool

    @classmethod
    def read(cls, flat: Flat) -> 'GraphOptions':
        r = Reader(flat, SHARED)
        return cls(**{f.name: r(f'graph.{f.name}') for f in fields(cls)})


DEFAULT_TIMEOUT = SHARED.get('graph.timeout').default


class GraphNode(Node):
    """A node with the graph's event channel and a private executor for explicit waiting loops."""

    def __init__(self, name: str):
        super().__init__(name, automatically_declare_parameters_from_overrides=True,
                         parameter_overrides=params.own_sections(name, sys.argv))
        self.events_pub = self.publisher(String, topics.EVENTS)
        self.activity = 0
        self.subs: dict = {}
        self.subscribe(String, topics.EVENTS, self._on_event)
        self.loop: Loop | None = None
        self.peer_events: list[dict] = []
        self.published: dict[str, int] = {}
        self.timeout = DEFAULT_TIMEOUT

    def configure(self, build: Callable, tunable: Callable | None = None, argv: list[str] | None = None) -> tuple:
        """This node's parameters through the core's builder ``build`` (``plant_from`` …, the very validation
        ``parasync-sim --check`` runs, which checks the whole run's parameter files first), re-declared with the
        descriptors of their declarations — read only unless ``tunable(setup, declaration, key)``; returns (setup,
        flat parameters, graph options)."""
        argv = sys.argv if argv is None else argv
        if params.params_files(argv):
            load_run(params.params_files(argv))   # the run's files as parasync-sim --check sees them: a bad file,
            # or sections that disagree (servo periods, durations), stop every node with the same message
        flat = params.flat_from_node(self, argv)
        options = GraphOptions.read(flat)
        setup = build(flat)
        decls = declarations(self.get_name(), setup.platform)
        allow = (lambda key: tunable(setup, decls.get(key), key)) if tunable else (lambda key: False)
        params.redeclare_described(self, flat, decls, allow)
        return setup, flat, options

    def subscribe(self, msg_type, topic: str, callback: Callable, raw: bool = False) -> None:
        """Subscribe with the graph's QoS for ``topic``; every message counts as activity (see spin_until).
        ``raw``: the callback gets the serialized CDR bytes (parasync_core.wire decodes the data path)."""
        def counted(msg):
            self.activity += 1
            callback(msg)
        self.subs[topic] = self.create_subscription(msg_type, topic, counted, profile(topic), raw=raw)

    def publisher(self, msg_type, topic: str):
        """A publisher with the graph's QoS for ``topic``."""
        return self.create_publisher(msg_type, topic, profile(topic))

    def event(self, kind: str, /, **fields) -> None:  # positional-only: cabinet events carry a 'kind' field
        self.events_pub.publish(String(data=json.dumps({'event': kind, 'node': self.get_name(), **fields})))

    def _on_event(self, msg: String) -> None:
        try:
            self.peer_events.append(json.loads(msg.data))
        except json.JSONDecodeError:
            self.get_logger().warning(f'ignoring a malformed event: {msg.data[:80]!r}')

    def seen(self, kind: str, node: str | None = None) -> bool:
        return any(e.get('event') == kind and (node is None or e.get('node') == node) for e in self.peer_events)

    def count(self, topic: str) -> None:
        self.published[topic] = self.published.get(topic, 0) + 1

    def spin_until(self, done: Callable[[], bool], what: str, timeout: float | None = None) -> None:
        """Process callbacks until ``done()``. ``timeout`` seconds of wall time with no message received is a
        hard error naming what was awaited (a dead peer must not hang the graph)."""
        timeout = self.timeout if timeout is None else timeout
        seen, deadline = self.activity, time.monotonic() + timeout
        while not done():
            if self.activity != seen:
                seen, deadline = self.activity, time.monotonic() + timeout
            elif time.monotonic() > deadline:
                raise TimeoutError(f'{self.get_name()}: nothing received for {timeout:.0f} s while waiting for {what}')
            self.pump(0.05)

    def start_loop(self, wait: str) -> None:
        """Give this node its own :class:`Loop` (call after creating every subscription; ``compose`` instead
        shares one loop between the nodes of one process)."""
        self.loop = Loop([self], wait)

    def pump(self, timeout: float) -> None:
        """Wait up to ``timeout`` s for a message and process what arrived (this process's :class:`Loop`)."""
        self.loop.pump(timeout)

    def wait_for(self, done: Callable[[], bool], seconds: float) -> bool:
        """Process callbacks until ``done()`` or ``seconds`` of wall time passed; returns ``done()``."""
        deadline = time.monotonic() + seconds
        while not done():
            left = deadline - time.monotonic()
            if left <= 0:
                return False
            self.pump(min(left, 0.05))
        return True

    def wait_for_subscribers(self, publishers: dict, expected: int, timeout: float | None = None) -> None:
        """Block until every publisher in ``publishers`` (topic → publisher) has ``expected`` subscribers."""
        for topic, pub in publishers.items():
            self.spin_until(lambda: pub.get_subscription_count() >= expected,
                            f'{expected} subscriber(s) on {topic}', timeout)

    def wait_for_publishers(self, names: list[str], timeout: float | None = None) -> None:
        """Block until each of our subscriptions has matched a publisher (the reader side of the match)."""
        for topic in names:
            self.spin_until(lambda: self.subs[topic].get_publisher_count() >= 1, f'a publisher on {topic}', timeout)

    def recorder_has(self, names: list[str]) -> bool:
        """True once the recorder reported that its subscriptions matched a publisher on each topic."""
        return any(e.get('event') == 'recorder_matched'
                   and all(e.get('publishers', {}).get(t, 0) >= 1 for t in names) for e in self.peer_events)

    def wait_for_recorder(self, names: list[str]) -> None:
        """Both sides matched before the first message: get_subscription_count() only shows our writer's side,
        a sample sent before the recorder's reader matched us would be lost."""
        self.spin_until(lambda: self.recorder_has(names), f'the recorder to match {names}')

    def finish(self) -> None:
        """Announce the published counts and make sure every reliable message has been acknowledged."""
        self.event('published', counts=self.published)
        for pub in self.publishers:
            pub.wait_for_all_acked(rclpy.duration.Duration(seconds=5.0))


def _interrupted(_signum: int, _frame) -> None:
    """The first SIGINT / SIGTERM stops the node (KeyboardInterrupt); later ones are ignored, so they cannot break
    into its teardown (the bag's close): when the run script dies, ``PR_SET_PDEATHSIG`` sends one SIGINT per thread
    of the node, a burst of them."""
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)
    raise KeyboardInterrupt


def main(node_name: str, build: Callable[[], Node | tuple[Node, ...]], run: Callable[..., int | None],
         signals: bool = True) -> None:
    """The Jazzy-style main of ros2/demos talker.py: init, run, clean shutdown; config errors exit 2. ``build`` makes
    the process's node (or nodes: the composed cabinet), ``run`` gets what it made and returns the exit status
    (None: 0). ``signals=False``: rclpy installs no SIGINT/SIGTERM handler, the node handles them itself (the
    recorder closes its bag and exits 0)."""
    params.preflight(sys.argv, node_name)
    if signals:                  # before rclpy.init: rclpy's own handler shuts the context down, then calls this one
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, _interrupted)
    stop_with_parent()
    rclpy.init(args=sys.argv, signal_handler_options=None if signals else SignalHandlerOptions.NO)
    built = None
    code = 0
    try:
        built = build()
        code = run(built) or 0
    except ConfigError as exc:
        code = 2
        print(f'[{node_name}] configuration error: {exc}', file=sys.stderr, flush=True)
    except (TimeoutError, RuntimeError) as exc:
        if rclpy.ok():
            code = 3
            print(f'[{node_name}] {exc}', file=sys.stderr, flush=True)
        else:       # a signal shut the context down under a publish or a wait: interrupted, not failed
            code = 130
    except (KeyboardInterrupt, ExternalShutdownException):
        code = 130
    finally:
        # Fast DDS can busy-wait forever in DomainParticipant::set_listener while tearing a participant down
        # (eProsima/Fast-DDS#6513; seen once here, a trajectory node at 90 % CPU for minutes). It holds the GIL,
        # so only faulthandler's C watchdog can end it: stack to stderr, exit status 1, the run script names it.
        faulthandler.dump_traceback_later(TEARDOWN_TIMEOUT, exit=True)
        shm = fastdds_shm.held_by(os.getpid())   # this process's Fast DDS files: removed below once released
        for node in (built if isinstance(built, tuple) else () if built is None else (built,)):
            node.destroy_node()
        rclpy.try_shutdown()
        faulthandler.cancel_dump_traceback_later()
        for name in shm:                          # Fast DDS leaves port segments behind even on a clean exit
            fastdds_shm.remove_if_unused(name)
    # Every file is closed and every participant gone: skip the interpreter's finalization, which spends ≈ 0.5 s
    # tearing numba's LLVM and Fast DDS's statics down after the run (per run of a job of many runs).
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
