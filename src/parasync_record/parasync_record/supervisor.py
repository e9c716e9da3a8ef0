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

"""``parasync-run``: starts a run's nodes, watches them, and ends the run the same way however it is ended.

``scripts/run_experiment.sh`` checks the command line, the configuration and the output paths, takes the bag's lock
and a DDS domain, and then ``exec``s this supervisor (same pid: the lock and the domain claim name it). It

- handles SIGINT, SIGTERM and SIGHUP itself, whatever it inherited: a script started as a background job of a
  non-interactive shell inherits SIGINT *ignored* (bash cannot even trap it), and Python would leave it so;
- starts the nodes in a process group of their own, stdin from /dev/null, each writing ``<logs>/<node>.log``,
  rcl's own log files in ``<logs>/ros`` (``ROS_LOG_DIR``), and forwards a signal to that group as one SIGINT;
- shows the plant's progress, stops the others when a node dies (``--keep-going``: lets them run on);
- after the end: no process of the group is left (stragglers get SIGKILL after :data:`STOP_GRACE` s), the Fast DDS
  shared-memory files the nodes created are removed (:mod:`parasync_ros.fastdds_shm`), the lock and domain claim
  are released, and the exit status says what happened (README "When things go wrong");
- records the pids, the group and the removed files in ``<logs>/supervisor.json``.

The nodes themselves stop with their parent (``PR_SET_PDEATHSIG``), so a SIGKILLed supervisor leaves no process.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from parasync_core import topics
from parasync_core.sim.cabinet import EXIT_CABINET_STOPPED
from parasync_ros import fastdds_shm

from . import outputs
from .recorder_node import EXIT_WRITE_FAILED

EXIT_INTERRUPTED = 130
#: wall seconds the nodes get to stop after SIGINT before the rest of their group is killed (a node's own
#: teardown watchdog is 60 s: parasync_ros.graph.TEARDOWN_TIMEOUT)
STOP_GRACE = 75.0
POLL_S = 0.2
PROGRESS = re.compile(r'tick|complete|error', re.IGNORECASE)
SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


@dataclass
class Node:
    """One process of the run: ``exe`` of ROS package ``pkg``, on the servo CPU or the others."""

    exe: str
    pkg: str
    servo: bool
    extra: tuple[str, ...] = ()        #: the recorder's parameter file, for the processes the recorder runs in
    ns_args: tuple[str, ...] = ()      #: what puts the node in the cabinet's namespace (topics.ros_args)
    proc: subprocess.Popen | None = field(default=None, repr=False)

    @property
    def log(self) -> str:
        return f"{self.exe.removesuffix('_node')}.log"


def nodes_of(deployment: str, rec_params: str, namespace: str = '') -> list[Node]:
    """The run's processes in start order: recorder first, the plant last (it waits for every peer); every one
    under ``namespace`` ('' for none; :func:`parasync_core.topics.ros_args`)."""
    rec, ns = ('--params-file', rec_params), tuple(topics.ros_args(namespace))
    if deployment == 'composed':       # plant + controller + recorder in one process, one loop
        return [Node('trajectory_node', 'parasync_traj', False, (), ns),
                Node('cabinet_node', 'parasync_plant', True, rec, ns)]
    return [Node('recorder_node', 'parasync_record', False, rec, ns),
            Node('trajectory_node', 'parasync_traj', False, (), ns),
            Node('controller_node', 'parasync_control', True, (), ns),
            Node('plant_node', 'parasync_plant', True, (), ns)]


def command(node: Node, params: list[str], pin: list[str]) -> list[str]:
    """``ros2 run <pkg> <exe>`` where a ros2 CLI knows the package, else the console script beside this Python."""
    ros_args = ['--ros-args', *params, *node.extra, *node.ns_args]
    ros2 = shutil.which('ros2')
    if ros2 and subprocess.run([ros2, 'pkg', 'prefix', node.pkg], capture_output=True).returncode == 0:
        return [*pin, ros2, 'run', node.pkg, node.exe, *ros_args]
    return [*pin, str(Path(sys.executable).parent / node.exe), *ros_args]


class Supervisor:
    def __init__(self, args: argparse.Namespace) -> None:
        self.args = args
        self.logs = Path(args.logs)
        self.nodes = nodes_of(args.deployment, args.rec_params, args.namespace)
        self.pgid = 0
        self.signalled: list[str] = []
        self.stopping_at: float | None = None
        self.failed: tuple[str, int] | None = None
        self.write_failed = ''
        self.shm = fastdds_shm.Owned()
        self.progress_at = 0

    # -- signals ------------------------------------------------------------------------------------------
    def on_signal(self, signum: int, _frame) -> None:
        self.signalled.append(signal.Signals(signum).name)   # acted on in the loop (no I/O in a handler)

    def stop_all(self) -> None:
        """SIGINT to every process of the run's group (each stops as after Ctrl-C, the bag closed)."""
        if self.stopping_at is None:
            self.stopping_at = time.monotonic()
        self.killpg(signal.SIGINT)

    def killpg(self, sig: int) -> bool:
        """``sig`` to the run's process group; False if none of it is left."""
        try:
            os.killpg(self.pgid, sig)
        except ProcessLookupError:
            return False
        return True

    # -- the run ------------------------------------------------------------------------------------------
    def start(self) -> None:
        self.logs.mkdir(parents=True, exist_ok=True)
        env = {**os.environ, 'ROS_LOG_DIR': str(self.logs / 'ros')}  # rcl's log files belong to the run
        params = [a for c in self.args.configs for a in ('--params-file', c)]
        for node in self.nodes:
            pin = ['taskset', '-c', self.args.servo_cpus if node.servo else self.args.other_cpus] \
                if self.args.other_cpus != '-' else []
            with open(self.logs / node.log, 'wb') as log:
                node.proc = subprocess.Popen(command(node, params, pin), stdin=subprocess.DEVNULL, stdout=log,
                                             stderr=subprocess.STDOUT, env=env, process_group=self.pgid)
            self.pgid = self.pgid or node.proc.pid
        if self.args.deployment == 'composed':
            for n in ('plant', 'controller', 'recorder'):
                (self.logs / f'{n}.log').symlink_to('cabinet.log')
        self.record()

    def record(self, **more) -> None:
        """``<logs>/supervisor.json``: the group, every node's pid, and what ``more`` adds."""
        data = {'supervisor': os.getpid(), 'group': self.pgid,
                'pids': {n.exe: n.proc.pid for n in self.nodes if n.proc}, **more}
        tmp = self.logs / '.supervisor.json'
        try:
            tmp.write_text(json.dumps(data, indent=1) + '\n')
            tmp.replace(self.logs / 'supervisor.json')
        except OSError:                 # a full disk: the record is what it was
            tmp.unlink(missing_ok=True)

    def supervise(self) -> None:
        """Until every node has ended: act on signals, reap and judge ended nodes, show progress."""
        running = list(self.nodes)
        while running:
            if self.signalled and self.stopping_at is None:
                print(f'[run] interrupted ({self.signalled[0]}): stopping every node (the bag is kept)', flush=True)
                self.stop_all()
            for node in [n for n in running if n.proc.poll() is not None]:
                running.remove(node)
                self.ended(node, node.proc.returncode)
            self.shm.sample([n.proc.pid for n in running])
            self.show_progress()
            if self.stopping_at is not None and time.monotonic() - self.stopping_at > STOP_GRACE:
                print(f'[run] nodes still running {STOP_GRACE:.0f} s after SIGINT: killed', file=sys.stderr)
                self.killpg(signal.SIGKILL)
            time.sleep(POLL_S)
        self.show_progress()

    def ended(self, node: Node, rc: int) -> None:
        rc = 128 - rc if rc < 0 else rc          # killed by signal n: 128 + n, as a shell reports it
        if rc == 0 or self.signalled or self.failed:
            return
        if rc == EXIT_WRITE_FAILED:      # the recorder could not write: the run went on to its end
            self.write_failed = node.exe
            return
        self.failed = (node.exe, rc)
        if self.args.keep_going:
            print(f'[run] {node.exe} exited with status {rc} — the other nodes run on (--keep-going)',
                  file=sys.stderr)
            return
        print(f'[run] {node.exe} exited with status {rc} — stopping the other nodes; last lines of its log:',
              file=sys.stderr)
        lines = (self.logs / node.log).read_text(errors='replace').splitlines()[-5:]
        print('\n'.join(lines), file=sys.stderr, flush=True)
        self.stop_all()

    def show_progress(self) -> None:
        """The plant's progress lines (and errors) as they are logged."""
        try:
            with open(self.logs / 'plant.log', 'rb') as f:
                f.seek(self.progress_at)
                data = f.read()
        except OSError:
            return
        end = data.rfind(b'\n') + 1
        self.progress_at += end
        for line in data[:end].decode(errors='replace').splitlines():
            if PROGRESS.search(line):
                print(line, flush=True)

    def finish(self) -> int:
        """The exit status of the run that has ended (README "When things go wrong"), after the outcome and the
        analysis."""
        print(f'[run] bag: {self.args.bag}', flush=True)
        if self.signalled:
            return EXIT_INTERRUPTED
        if self.failed:
            name, rc = self.failed
            print(f'[run] FAILED: {name} died (status {rc}); partial bag kept, logs in {self.logs}', file=sys.stderr)
            return rc
        if self.write_failed:
            free = shutil.disk_usage(Path(self.args.bag).parent).free
            full = ' — the disk is full' if free < outputs.MIN_FREE else ''
            print(f'[run] the recorder stopped writing ({self.write_failed}, status {EXIT_WRITE_FAILED}): '
                  f'{free // 1024} KiB free where the bag is{full}; the run went on to its end; the bag is readable '
                  'up to its last complete chunk; no analysis', file=sys.stderr, flush=True)
            return EXIT_WRITE_FAILED
        status = subprocess.run([sys.executable, '-m', 'parasync_record.outcome', self.args.bag]).returncode
        if status not in (0, EXIT_CABINET_STOPPED):
            return status
        if self.args.report:
            analysed = subprocess.run([str(Path(sys.executable).parent / 'parasync-analyze'), self.args.bag,
                                       '-o', self.args.report])
            if analysed.returncode:
                return analysed.returncode
        return status

    def clean(self) -> None:
        """No process of the group left, the run's Fast DDS files removed, the lock and the domain released."""
        if self.pgid and self.killpg(0):
            deadline = time.monotonic() + 5.0
            while self.killpg(0) and time.monotonic() < deadline:
                time.sleep(POLL_S)
            if self.killpg(signal.SIGKILL):
                print('[run] processes of the run outlived its nodes: killed', file=sys.stderr)
        removed, kept = self.shm.remove()
        if self.pgid:
            self.record(shm_removed=removed, shm_kept=kept)
        for claim in (self.args.lock, os.environ.get('PARASYNC_DOMAIN_LOCK', '')):
            release(claim)


def release(claim: str) -> None:
    """Remove a claim directory (bag lock, DDS domain) if this process holds it."""
    if not claim:
        return
    try:
        holder = int((Path(claim) / 'pid').read_text().strip())
    except (OSError, ValueError):
        return
    if holder == os.getpid():
        shutil.rmtree(claim, ignore_errors=True)


def parse(argv: list[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog='parasync-run', description='Run the node graph of one experiment '
                                '(started by scripts/run_experiment.sh, which checks everything first).')
    p.add_argument('--bag', required=True)
    p.add_argument('--logs', required=True)
    p.add_argument('--rec-params', required=True, help="the recorder's parameter file (its output)")
    p.add_argument('--report', default='', help='analyse the bag into this directory (empty: no analysis)')
    p.add_argument('--lock', default='', help="the bag's lock directory, released at the end")
    p.add_argument('--deployment', choices=('composed', 'separate'), default='composed')
    p.add_argument('--servo-cpus', default='-')
    p.add_argument('--other-cpus', default='-', help="CPUs of the other nodes ('-': nothing pinned)")
    p.add_argument('--keep-going', action='store_true')
    p.add_argument('--namespace', default='', help="the cabinet's namespace (every node's __ns; '' for none)")
    p.add_argument('configs', nargs='+')
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> None:
    args = parse(sys.argv[1:] if argv is None else argv)
    sup = Supervisor(args)
    for sig in SIGNALS:              # also when inherited as ignored (a background job of a non-interactive shell)
        signal.signal(sig, sup.on_signal)
    try:
        sup.start()
        sup.supervise()
        status = sup.finish()
    finally:
        sup.clean()
    sys.exit(status)


if __name__ == '__main__':
    main()
