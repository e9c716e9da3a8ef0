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

"""Bad inputs and faults, one table: every case runs the commands a user runs (the run script, parasync-sim,
parasync-analyze, the recorder) and asserts the exit status, a message, no traceback, and the disk afterwards:
the files of an earlier run byte-identical, nothing written outside the case's run folder, no process of the run
left (by the run's process groups and the pids its supervisor recorded), no rcl log of its pids in ~/.ros/log, and
the Fast DDS shared-memory files the run's processes held removed.

Cases that only need an existing bag share one completed run (``shared``); graph runs are kept to the faults
that need the graph."""
from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import signal
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import pytest

import graph_runs as gr
from conftest import CONFIG, ROOT, venv_bin
from parasync_ros import fastdds_shm
from parasync_core import topics
from parasync_record import bag_reader

BASE = str(CONFIG / 'tapmp_sim.yaml')
SCRIPT = str(ROOT / 'scripts' / 'run_experiment.sh')
OLD = b'the bag of an earlier run\n'
ROS_LOG = Path(os.environ.get('ROS_LOG_DIR') or Path.home() / '.ros' / 'log')
TRIPS = [BASE, str(CONFIG / 'laws' / 'pd.yaml')]   # no gravity compensation: it sags
# the flying start (differentiator on the motion, the delay line holding PD's first command) reaches the fatal
# following error at tick 241
STOP = 'amplifiers disabled at tick 241 (t = 0.0241 s): fatal_following_error, motor 3'


@dataclass
class Result:
    code: int
    out: str
    group: int                                    # the process group (session) the command was started in
    logs: Path | None = None                      # the run's <name>.logs, if it made one
    held: set = field(default_factory=set)        # Fast DDS segments the test saw the run's processes hold
    t0: float = 0.0                               # when it started (time.time())


@dataclass
class Ctx:
    tmp: Path
    shared: 'Shared'

    @property
    def run(self) -> Path:
        return self.tmp / 'run'

    def file(self, name: str, text: str | bytes) -> str:
        p = self.tmp / 'in' / name
        p.parent.mkdir(exist_ok=True)
        p.write_bytes(text if isinstance(text, bytes) else text.encode())
        return str(p)

    def overlay(self, text: str) -> str:
        return self.file('bad.yaml', text + '\n')

    def short(self, duration: float = 0.02, **shared) -> str:
        return self.file(f'short_{duration}.yaml', '\n'.join(
            ['/**:', '  ros__parameters:', f'    duration: {duration}', *(f'    {k}: {v}' for k, v in shared.items())])
            + '\n')


def start(ctx: Ctx, argv: list[str]) -> subprocess.Popen:
    (ctx.tmp / 'cwd').mkdir(exist_ok=True)
    p = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=ctx.tmp / 'cwd',
                         start_new_session=True, env=os.environ.copy())
    p.t0 = time.time()
    return p


def finish(p: subprocess.Popen, logs: Path | None = None, timeout: float = 240, held=()) -> Result:
    out, _ = p.communicate(timeout=timeout)
    return Result(p.returncode, out, p.pid, logs if logs and logs.exists() else None, set(held), p.t0 - 1.0)


def cmd(ctx: Ctx, *argv: str) -> Result:
    return finish(start(ctx, list(argv)))


def script(ctx: Ctx, *args: str, bag: str = 'run/x') -> Result:
    bag_path = ctx.tmp / bag
    return finish(start(ctx, ['bash', SCRIPT, '--bag', str(bag_path), *args]), logs_of(bag_path))


def logs_of(bag: Path) -> Path:
    """The logs beside a run's bag folder."""
    return bag.with_name(bag.name + '.logs')


def record(logs: Path, timeout: float = 120) -> dict:
    """The supervisor's record of a run that has started its nodes."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            return json.loads((logs / 'supervisor.json').read_text())
        except (OSError, ValueError):
            time.sleep(0.05)
    raise TimeoutError(f'no supervisor record in {logs}')


def last_tick(log: Path) -> int:
    ticks = re.findall(r'tick (\d+)/', log.read_text(errors='replace')) if log.exists() else []
    return int(ticks[-1]) if ticks else -1


def graph_run(ctx: Ctx, duration: float, deployment: str = 'composed', *more: str, lines: int = 1) -> tuple:
    """A run script started on a run of ``duration`` s with progress every 0.2 s, once the plant has logged
    ``lines`` progress lines; (process, bag, logs)."""
    bag = ctx.run / 'x'
    cfg = ctx.short(duration, **{'graph.progress_every': 0.2, 'graph.deployment': deployment})
    p = start(ctx, ['bash', SCRIPT, '--no-analysis', '--bag', str(bag), BASE, cfg, *more])
    gr.wait_for_progress(logs_of(bag) / 'plant.log', min_lines=lines)
    return p, bag, logs_of(bag)


def held_now(pids) -> set:
    return set().union(*(fastdds_shm.held_by(pid) for pid in pids))


# -- the shared completed run --------------------------------------------------------------------------------
@dataclass
class Shared:
    dir: Path
    result: Result
    hashes: dict

    @property
    def bag(self) -> Path:
        return self.dir / 'run'

    def unchanged(self) -> bool:
        return digest(self.dir) == self.hashes


def digest(root: Path) -> dict:
    return {str(p.relative_to(root)): (hashlib.sha256(p.read_bytes()).hexdigest() if p.is_file() else 'dir')
            for p in sorted(root.rglob('*')) if not p.is_symlink()}


@pytest.fixture(scope='module')
def shared(tmp_path_factory) -> Shared:
    """One completed run (0.05 s, SC–DC, composed, analysed), started over the stale lock of a run that is gone."""
    d = tmp_path_factory.mktemp('shared')
    dead = subprocess.Popen(['true'])
    dead.wait()
    (d / '.run.lock').mkdir()
    (d / '.run.lock' / 'pid').write_text(str(dead.pid))
    ctx = Ctx(d, None)
    res = finish(start(ctx, ['bash', SCRIPT, '--bag', str(d / 'run'), BASE, ctx.short(0.05)]), logs_of(d / 'run'))
    shutil.rmtree(d / 'in')
    shutil.rmtree(d / 'cwd')
    return Shared(d, res, digest(d))


# -- the cases -----------------------------------------------------------------------------------------------
def config_case(overlay: str) -> Callable[[Ctx], Result]:
    return lambda c: script(c, BASE, c.overlay(overlay))


def existing(name: str) -> Callable[[Ctx], Result]:
    def act(c: Ctx) -> Result:
        c.run.mkdir()
        (c.run / name).write_bytes(OLD)
        return script(c, BASE, c.short())
    return act


def live_lock(c: Ctx) -> Result:
    c.run.mkdir()
    (c.run / '.x.lock').mkdir()
    (c.run / '.x.lock' / 'pid').write_text(str(os.getpid()))
    return script(c, BASE, c.short())


def under_a_file(c: Ctx) -> Result:
    c.run.mkdir()
    (c.run / 'afile').write_bytes(OLD)
    return script(c, BASE, c.short(), bag='run/afile/sub/x')


def foreign_folder(*options: str) -> Callable[[Ctx], Result]:
    """A folder at the bag's path that no run made (it holds another file): refused, --overwrite or not."""
    def act(c: Ctx) -> Result:
        (c.run / 'dir').mkdir(parents=True)
        (c.run / 'dir' / 'notes.txt').write_bytes(OLD)
        return script(c, *options, BASE, c.short(), bag='run/dir')
    return act


def bag_folder(c: Ctx) -> Path:
    """A bag folder as a run leaves it, its storage file holding OLD."""
    c.run.mkdir()
    (c.run / 'x').mkdir()
    (c.run / 'x' / 'x_0.mcap').write_bytes(OLD)
    return c.run / 'x'


def sim_existing(option: str, name: str) -> Callable[[Ctx], Result]:
    def act(c: Ctx) -> Result:
        c.run.mkdir()
        target = c.run / (name if name.endswith('.npz') else name + '.npz')
        target.write_bytes(OLD)
        return cmd(c, venv_bin('parasync-sim'), option, str(c.run / name), BASE, c.short())
    return act


def sim_under_a_file(c: Ctx) -> Result:
    c.run.mkdir()
    (c.run / 'afile').write_bytes(OLD)
    return cmd(c, venv_bin('parasync-sim'), '--bag', str(c.run / 'afile' / 'x.mcap'), BASE, c.short())


def analyze_out(under: bool) -> Callable[[Ctx], Result]:
    def act(c: Ctx) -> Result:
        c.run.mkdir()
        (c.run / 'afile').write_bytes(OLD)
        out = c.run / 'afile' / 'report' if under else c.run / 'afile'
        return cmd(c, venv_bin('parasync-analyze'), str(c.shared.bag), '-o', str(out))
    return act


def analyze_bag(content: bytes | None) -> Callable[[Ctx], Result]:
    def act(c: Ctx) -> Result:
        bag = c.run / 'bad.mcap'
        c.run.mkdir()
        if content is not None:
            bag.write_bytes(content)
        return cmd(c, venv_bin('parasync-analyze'), str(bag), '-o', str(c.run / 'report'))
    return act


def foreign_mcap(c: Ctx) -> Result:
    from mcap.writer import Writer
    c.run.mkdir()
    with open(c.run / 'foreign.mcap', 'wb') as f:
        w = Writer(f)
        w.start('x-custom', 'other tool')
        ch = w.register_channel('/chatter', 'json', 0)
        w.add_message(ch, 1, b'{"a": 1}', 1)
        w.finish()
    return cmd(c, venv_bin('parasync-analyze'), str(c.run / 'foreign.mcap'), '-o', str(c.run / 'report'))


def unequal_runs(c: Ctx) -> Result:
    c.run.mkdir()
    made = cmd(c, venv_bin('parasync-sim'), '--bag', str(c.run / 'short.mcap'), BASE, c.short(0.02))
    assert made.code == 0, made.out
    return cmd(c, venv_bin('parasync-analyze'), str(c.shared.bag), str(c.run / 'short.mcap'), '-o',
               str(c.run / 'report'))


def recorder_existing(c: Ctx) -> Result:
    return cmd(c, venv_bin('recorder_node'), '--ros-args', '-p', f'output:={bag_folder(c)}')


def sim_trip(c: Ctx) -> Result:
    return cmd(c, venv_bin('parasync-sim'), *TRIPS, c.short(0.05))


def graph_trip(c: Ctx) -> Result:
    return script(c, *TRIPS, c.short(0.05))


def signalled(how: str) -> Callable[[Ctx], Result]:
    """SIGINT / SIGTERM to a run mid-way: to the terminal's process group, or to the script's pid alone."""
    def act(c: Ctx) -> Result:
        p, bag, logs = graph_run(c, 8.0)
        pid = record(logs)['supervisor']
        if how == 'terminal':
            os.killpg(p.pid, signal.SIGINT)
        else:
            os.kill(pid, signal.SIGTERM if how == 'sigterm' else signal.SIGINT)
        return finish(p, logs)
    return act


def background_sigint(c: Ctx) -> Result:
    """The script as a background job of a non-interactive shell (SIGINT ignored on entry), SIGINT to its pid."""
    bag = c.run / 'x'
    cfg = c.short(8.0, **{'graph.progress_every': 0.2})
    p = start(c, ['bash', '-c', 'bash "$@" & wait $!', 'sh', SCRIPT, '--no-analysis', '--bag', str(bag), BASE, cfg])
    gr.wait_for_progress(logs_of(bag) / 'plant.log')
    pid = record(logs_of(bag))['supervisor']
    os.kill(pid, signal.SIGINT)
    return finish(p, logs_of(bag))


def background_sigint_at_once(c: Ctx) -> Result:
    """The same, SIGINT as soon as the script runs (in its checks, or, on a fast machine, already supervising)."""
    bag = c.run / 'x'
    p = start(c, ['bash', '-c', 'bash "$@" & wait $!', 'sh', SCRIPT, '--no-analysis', '--bag', str(bag), BASE,
                  c.short(8.0)])
    pid = started_script(p.pid)
    os.kill(pid, signal.SIGINT)
    return finish(p, logs_of(bag))


def started_script(shell: int, timeout: float = 60) -> int:
    """The pid of the background script of ``shell`` once it runs with SIGINT no longer ignored."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        for child in Path(f'/proc/{shell}/task/{shell}/children').read_text().split():
            try:
                ignored = int(next(line.split()[1] for line in Path(f'/proc/{child}/status').read_text()
                                   .splitlines() if line.startswith('SigIgn:')), 16)
            except (OSError, StopIteration):
                continue
            if not ignored & (1 << (signal.SIGINT - 1)):
                return int(child)
        time.sleep(0.005)
    raise TimeoutError('the background script never ran with SIGINT handled')


def script_killed(deployment: str) -> Callable[[Ctx], Result]:
    def act(c: Ctx) -> Result:
        p, bag, logs = graph_run(c, 20.0, deployment)
        rec = record(logs)
        held = held_now(rec['pids'].values())
        os.kill(rec['supervisor'], signal.SIGKILL)      # the script alone: its nodes stop with their parent
        return finish(p, logs, held=held)
    return act


def node_killed(exe: str, deployment: str) -> Callable[[Ctx], Result]:
    def act(c: Ctx) -> Result:
        p, bag, logs = graph_run(c, 8.0, deployment, lines=4)     # a few chunks are in the bag
        pid = record(logs)['pids'][exe]
        held = fastdds_shm.held_by(pid)
        os.kill(pid, signal.SIGKILL)
        return finish(p, logs, held=held)
    return act


def paused_controller(c: Ctx) -> Result:
    """SIGSTOP the controller until the plant, going on without commands, is 1,500 ticks further (more than the
    controller's /joint_states queue holds), then SIGCONT."""
    wait = c.file('wait.yaml', 'plant:\n  ros__parameters:\n    safety: {command_wait: 0.002}\n')
    p, bag, logs = graph_run(c, 20.0, 'separate', wait)
    pid = record(logs)['pids']['controller_node']
    os.kill(pid, signal.SIGSTOP)
    paused_at = last_tick(logs / 'plant.log')
    deadline = time.monotonic() + 180
    while last_tick(logs / 'plant.log') < paused_at + 1500 and time.monotonic() < deadline:
        time.sleep(0.2)
    os.kill(pid, signal.SIGCONT)
    return finish(p, logs)


def can_mount_privately() -> str:
    """'' if a tmpfs can be mounted in a private mount namespace here ('-m' as root, else '-Urm'), else why not."""
    if not shutil.which('unshare'):
        return 'no unshare(1) on this machine'
    for opts in (['-m'], ['-Urm']):
        mounted = subprocess.run(['unshare', *opts, 'mount', '-t', 'tmpfs', 'tmpfs', '/mnt'], capture_output=True)
        if mounted.returncode == 0:
            return ''
    return 'cannot mount a tmpfs in a private mount namespace (neither root nor unprivileged user namespaces)'


def in_namespace(c: Ctx, script_text: str) -> Result:
    """``script_text`` run by bash in a private mount namespace (``unshare -m`` as root, else ``-Urm``)."""
    opts = '-m' if subprocess.run(['unshare', '-m', 'true'], capture_output=True).returncode == 0 else '-Urm'
    return finish(start(c, ['unshare', opts, 'bash', '-c', script_text]))


def full_disk(c: Ctx) -> Result:
    """A real full file system: a 24 MiB tmpfs in a private mount namespace holds the run's bag and logs; once the
    run is under way (three progress lines, chunks written every 0.1 s) another process fills it. The bag and logs
    are copied out before the namespace ends."""
    disk, copy = c.run / 'disk', c.run / 'copy'
    disk.mkdir(parents=True)
    flush = c.file('flush.yaml', 'recorder:\n  ros__parameters:\n    flush_every: 0.1\n')
    cfg = c.short(8.0, **{'graph.progress_every': 0.2})
    res = in_namespace(c, f'set -u; mount -t tmpfs -o size=24m tmpfs {disk} || exit 97\n'
                       f'( while [ "$(cat {disk}/x.logs/plant.log 2>/dev/null | grep -c "tick ")" -lt 3 ]; do\n'
                       f'    sleep 0.05; done; dd if=/dev/zero of={disk}/filler bs=64k 2>/dev/null ) &\n'
                       f'bash {SCRIPT} --bag {disk}/x {BASE} {cfg} {flush}; rc=$?\n'
                       f'wait; mkdir {copy}; cp -a {disk}/x {disk}/x.logs {copy}/; exit $rc\n')
    res.logs = copy / 'x.logs'
    return res


def no_room(c: Ctx) -> Result:
    """A file system with less room than a run needs (an 8 MiB tmpfs): refused before anything starts."""
    disk = c.run / 'disk'
    disk.mkdir(parents=True)
    return in_namespace(c, f'mount -t tmpfs -o size=8m tmpfs {disk} || exit 97\n'
                        f'bash {SCRIPT} --bag {disk}/x {BASE} {c.short()}; rc=$?\n'
                        f'[ -z "$(ls -A {disk})" ] || {{ echo "written: $(ls -A {disk})"; exit 98; }}; exit $rc\n')


# -- after-checks on the run folder --------------------------------------------------------------------------
def bag_closed(c: Ctx, r: Result) -> None:
    info = bag_reader.inspect(c.run / 'x')
    assert not info.truncated and info.counts.get(topics.JOINT_STATES, 0) > 0
    assert (c.run / 'x' / 'metadata.yaml').is_file()                       # closed: rosbag2's metadata written


def bag_and_report(c: Ctx, r: Result) -> None:
    bag_closed(c, r)
    assert (c.run / 'x.report' / 'report.md').exists()


def bag_truncated(c: Ctx, r: Result) -> None:
    info = bag_reader.inspect(c.run / 'x')
    assert info.truncated and info.counts.get(topics.JOINT_STATES, 0) > 0


def bag_readable_to_last_chunk(c: Ctx, r: Result) -> None:
    from parasync_record import analysis
    info = bag_reader.inspect(c.run / 'copy' / 'x')
    assert info.truncated and info.counts[topics.JOINT_STATES] > 0
    assert analysis.analyse(c.run / 'copy' / 'x')['ended'].startswith('truncated at tick')
    assert 'stopped writing' in (r.logs / 'cabinet.log').read_text(errors='replace')


def shared_complete(c: Ctx, r: Result) -> None:
    from parasync_record import analysis
    d = c.shared.dir
    assert not (d / '.run.lock').exists() and (d / 'run.report' / 'report.md').exists()
    assert analysis.analyse(d / 'run')['ended'] == 'complete'
    assert list((d / 'run.logs' / 'ros').iterdir()), 'rcl logs belong to the run'


def report_refused(c: Ctx, r: Result) -> None:
    assert not (c.run / 'report').exists()


@dataclass
class Case:
    id: str
    act: Callable[[Ctx], Result]
    status: int
    message: str
    writes: Callable[[Ctx, Result], None] | None = None   # None: the case writes nothing anywhere
    needs_mount: bool = False


#: configuration files: refused before any node starts, one line naming file, node and key (exit 2)
#: (name, overlay file, message)
CONFIG_CASES = [
    ('not YAML', '{unclosed: [1, 2', 'bad.yaml: not valid YAML'),
    ('a list, not a mapping', '[1, 2, 3]', 'expected a mapping of node names, got list'),
    ('unknown node section', 'tracker: {ros__parameters: {a: 1}}', "unknown node section 'tracker'"),
    ('ros__parameters not a mapping', 'plant: {ros__parameters: [1, 2]}', "'ros__parameters' must be a mapping"),
    ('key typo', 'controller: {ros__parameters: {typo_key: 1}}', 'controller.typo_key: unknown parameter'),
    ('gain not a number', 'controller: {ros__parameters: {gains: {sc_dc: {lambda_v: "fast"}}}}',
     'controller.gains.sc_dc.lambda_v: expected 3 finite numbers > 0'),
    ('wrong length', 'plant: {ros__parameters: {force_limit: [300.0, 300.0]}}',
     'plant.force_limit: expected 3 numbers > 0 [N] (one per joint), got [300.0, 300.0]'),
    ('NaN', 'plant: {ros__parameters: {body: {m2: .nan}}}', 'plant.body.m2: expected a finite'),
    ('inf', 'controller: {ros__parameters: {gains: {sc_dc: {lambda_p: [.inf, 1.0, 1.0]}}}}',
     'controller.gains.sc_dc.lambda_p: expected 3 finite numbers > 0'),
    ('negative gain', 'controller: {ros__parameters: {gains: {sc_dc: {lambda_v: [150.0, -1.0, 108.5]}}}}',
     'got [150.0, -1.0, 108.5]'),
    ('zero servo period', '/**: {ros__parameters: {servo_period: 0.0}}',
     'servo_period: expected a finite number 1e-06 … 1 [s], got 0.0'),
    ('negative servo period', '/**: {ros__parameters: {servo_period: -1.0e-4}}',
     'servo_period: expected a finite number 1e-06 … 1 [s], got -0.0001'),
    ('servo periods disagree', 'trajectory: {ros__parameters: {servo_period: 5.0e-3}}',
     "differs from the plant's servo period"),
    ('unknown law', 'controller: {ros__parameters: {law: lqr}}', 'controller.law: expected one of'),
    ('gains of a misspelled law', 'controller: {ros__parameters: {gains: {sc_dcc: {lambda_v: [1.0, 1.0, 1.0]}}}}',
     'controller.gains.sc_dcc.lambda_v: unknown parameter'),
    ('graph key typo', '/**: {ros__parameters: {graph: {deploymnt: composed}}}', 'graph.deploymnt: unknown parameter'),
    ('absurd duration', '/**: {ros__parameters: {duration: 1.0e9}}', 'duration: expected a finite'),
    ('negative K_T1', 'controller: {ros__parameters: {gains: {apd_dc: {K_T1: [-1.0, 1.0, 1.0]}}}}',
     'controller.gains.apd_dc.K_T1: expected 3 finite numbers ≥ 0 (one per joint), got [-1.0, 1.0, 1.0]'),
    ('duplicate fault names', 'plant: {ros__parameters: {faults: {names: [a, a], a: {kind: load_step}}}}',
     'distinct fault names'),
    ('efficiency above 1',
     'plant: {ros__parameters: {faults: {names: [a], a: {kind: efficiency, motors: [1], value: 1.5}}}}',
     'plant.faults.a.value: expected an efficiency α in (0, 1]'),
    ('fault name not a ROS name', 'plant: {ros__parameters: {faults: {names: [a-b], a-b: {kind: load_step}}}}',
     'expected a list of strings matching [A-Za-z][A-Za-z0-9_]*'),
    ('a string rcl would ignore', 'plant: {ros__parameters: {encoder_lsb: "fine"}}',
     "plant.encoder_lsb: 'fine' would be ignored by node plant"),
    ('a boolean for a number', 'plant: {ros__parameters: {encoder_lsb: on}}',
     'plant.encoder_lsb: expected a finite number'),
]
CASES = [
    # configuration files that cannot even be read (exit 2); the rest: CONFIG_CASES
    Case('missing file', lambda c: script(c, BASE, str(c.tmp / 'in' / 'nope.yaml')), 2, 'nope.yaml: cannot read'),
    Case('not UTF-8', lambda c: script(c, BASE, c.file('bad.yaml', b'\xff\xfe plant')), 2, 'not UTF-8 text'),
    # the command line and the output paths (exit 2, one line naming the path or option, nothing written)
    Case('existing bag', lambda c: script(c, BASE, c.short(), bag=str(c.shared.bag)), 2, 'run exists'),
    Case('existing bag named by its .mcap', lambda c: script(c, BASE, c.short(), bag=f'{c.shared.bag}.mcap'), 2,
         'run exists'),
    Case('existing logs', existing('x.logs'), 2, 'x.logs exists'),
    Case('existing report', existing('x.report'), 2, 'x.report exists'),
    Case('existing recorder file', existing('x.recorder.yaml'), 2, 'x.recorder.yaml exists'),
    Case('bag of a live run', live_lock, 2, f'is being written by another run (pid {os.getpid()})'),
    Case('bag under a file', under_a_file, 2, "cannot write the bag's directory"),
    Case('bag folder not a run\'s', foreign_folder(), 2, 'dir exists'),
    Case('bag folder not a run\'s, --overwrite', foreign_folder('--overwrite'), 2, "dir is not a run's bag folder"),
    Case('--namespace not a namespace', lambda c: script(c, '--namespace', 'cab1', BASE, c.short()), 2,
         "[run] --namespace: namespace 'cab1': expected /name"),
    Case('no room for the bag', no_room, 2, 'KiB free on its file system', needs_mount=True),
    Case('unknown option', lambda c: cmd(c, 'bash', SCRIPT, '--frobnicate', BASE), 2,
         '[run] unknown option --frobnicate'),
    Case('--bag without its value', lambda c: cmd(c, 'bash', SCRIPT, '--bag'), 2, '[run] --bag needs a path'),
    Case('--bag empty', lambda c: cmd(c, 'bash', SCRIPT, '--bag', '', BASE), 2, '[run] --bag needs a path'),
    Case('no configuration', lambda c: cmd(c, 'bash', SCRIPT), 2, 'usage:'),
    Case('parasync-sim --save exists', sim_existing('--save', 'x.npz'), 2, 'x.npz: exists'),
    Case('parasync-sim --save, .npz added', sim_existing('--save', 'x'), 2, 'x.npz: exists'),
    Case('parasync-sim --bag exists', lambda c: cmd(c, venv_bin('parasync-sim'), '--bag', str(bag_folder(c)), BASE,
                                                    c.short()), 2, 'x: exists'),
    Case('parasync-sim --bag under a file', sim_under_a_file, 2, 'afile is not a directory'),
    Case('parasync-analyze -o a file', analyze_out(False), 2, 'exists and is not a directory'),
    Case('parasync-analyze -o under a file', analyze_out(True), 2, 'afile is not a directory'),
    Case('recorder given an existing bag', recorder_existing, 2, 'File exists'),
    # bags the analysis cannot use (one line, exit 2)
    Case('missing bag', analyze_bag(None), 2, 'bad.mcap', report_refused),
    Case('empty bag', analyze_bag(b''), 2, 'bad.mcap', report_refused),
    Case('random bytes', analyze_bag(os.urandom(4096)), 2, 'bad.mcap', report_refused),
    Case('foreign MCAP', foreign_mcap, 2, 'foreign.mcap', report_refused),
    Case('runs of different lengths', unequal_runs, 2, '--unequal', report_refused),
    # runs: how they end
    Case('completed run over a stale lock', lambda c: c.shared.result, 0, 'Report:', shared_complete),
    Case('cabinet trip, in-process', sim_trip, 4, f'parasync-sim: cabinet: {STOP}'),
    Case('cabinet trip, graph', graph_trip, 4, f'[run] cabinet: {STOP}', bag_and_report),
    Case('Ctrl-C in a terminal', signalled('terminal'), 130, '[run] interrupted (SIGINT)', bag_closed),
    Case('SIGINT to the pid', signalled('sigint'), 130, '[run] interrupted (SIGINT)', bag_closed),
    Case('SIGTERM to the pid', signalled('sigterm'), 130, '[run] interrupted (SIGTERM)', bag_closed),
    Case('SIGINT to a background job of a script', background_sigint, 130, '[run] interrupted (SIGINT)', bag_closed),
    Case('SIGINT to a background job at once', background_sigint_at_once, 130, '', lambda c, r: None),
    Case('run script SIGKILLed, composed', script_killed('composed'), -9, '', bag_closed),
    Case('run script SIGKILLed, separate', script_killed('separate'), -9, '', bag_closed),
    Case('controller SIGKILLed', node_killed('controller_node', 'separate'), 137, 'controller_node died (status 137)',
         bag_closed),
    Case('cabinet SIGKILLed', node_killed('cabinet_node', 'composed'), 137, 'cabinet_node died (status 137)',
         bag_truncated),
    Case('controller paused past its queue', paused_controller, 3, 'lost to a full queue (depth 1000', bag_closed),
    Case('disk full during the run', full_disk, 5, 'the recorder stopped writing', bag_readable_to_last_chunk,
         needs_mount=True),
] + [Case(name, config_case(overlay), 2, message) for name, overlay, message in CONFIG_CASES]


def snapshot(root: Path) -> dict:
    return digest(root) if root.exists() else {}


def alive(pid: int) -> bool:
    try:
        stat = Path(f'/proc/{pid}/stat').read_text()
    except OSError:
        return False
    return stat.rsplit(') ', 1)[-1][0] != 'Z'


def group_alive(pgid: int) -> bool:
    """Whether a live (not zombie) process belongs to process group ``pgid`` (orphans whose new parent has not
    reaped them yet are zombies: gone)."""
    for d in Path('/proc').iterdir():
        if d.name.isdigit():
            try:
                fields = (d / 'stat').read_text().rsplit(') ', 1)[-1].split()
            except OSError:
                continue
            if int(fields[2]) == pgid and fields[0] != 'Z':
                return True
    return False


def locked_files() -> set[str]:
    """'major:minor:inode' of the files someone holds a flock on (/proc/locks: read only, unlike trying the lock)."""
    return {line.split()[5] for line in Path('/proc/locks').read_text().splitlines() if line.split()[1] == 'FLOCK'}


def file_id(path: Path) -> str:
    st = path.stat()
    return f'{os.major(st.st_dev):02x}:{os.minor(st.st_dev):02x}:{st.st_ino}'


def leftovers(candidates: set, before: set) -> set:
    """Fast DDS segments among ``candidates`` that are still there, were not there before the case, and whose lock
    no live process holds (a port segment another process listens on now is that process's)."""
    locked = locked_files()
    left = set()
    for name in (candidates & fastdds_shm.names()) - before:
        try:
            lock = file_id(fastdds_shm.SHM / f'{name}_el')
        except FileNotFoundError:
            lock = ''
        if lock not in locked:
            left.add(name)
    return left


def assert_nothing_left(r: Result, shm_before: set) -> None:
    """No process of the run: its session / process groups and the pids its supervisor recorded are gone (nodes
    stopping after their parent was SIGKILLed get 60 s), their rcl logs are not in ~/.ros/log, and the Fast DDS
    files they held are removed."""
    rec = json.loads((r.logs / 'supervisor.json').read_text()) if r.logs and (r.logs / 'supervisor.json').exists() \
        else {}
    pids = list(rec.get('pids', {}).values())
    deadline = time.monotonic() + 60
    while (group_alive(r.group) or any(map(alive, pids))) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not group_alive(r.group) and not any(map(alive, pids))
    if rec.get('group'):
        assert not group_alive(rec['group'])
    assert not [f for pid in pids for f in ROS_LOG.glob(f'*_{pid}_*') if f.stat().st_mtime >= r.t0]
    assert not leftovers(set(rec.get('shm_removed', ())) | set(rec.get('shm_kept', ())) | r.held, shm_before)


@pytest.mark.parametrize('case', CASES, ids=[c.id for c in CASES])
def test_fault(tmp_path, shared, case):
    if case.needs_mount and (why := can_mount_privately()):
        pytest.skip(why)
    ctx = Ctx(tmp_path, shared)
    (tmp_path / 'cwd').mkdir()
    before, shm_before = snapshot(tmp_path), fastdds_shm.names()
    r = case.act(ctx)
    inputs = snapshot(tmp_path / 'in')
    assert r.code == case.status, r.out
    assert case.message in r.out, r.out
    assert 'Traceback' not in r.out, r.out
    assert_nothing_left(r, shm_before)
    assert shared.unchanged(), 'the earlier run was touched'
    outside = {k: v for k, v in snapshot(tmp_path).items() if not k.startswith(('run', 'in'))}
    assert outside == {k: v for k, v in before.items() if not k.startswith(('run', 'in'))}
    assert not list((tmp_path / 'cwd').iterdir()), 'written in the working directory'
    assert inputs == snapshot(tmp_path / 'in'), 'an input file was changed'
    if case.writes is None:
        assert not made_by_the_run(tmp_path / 'run'), 'written although refused'
    else:
        case.writes(ctx, r)


def made_by_the_run(run: Path) -> list[str]:
    """What is in a refused case's run folder besides what the case put there (files holding OLD, the directories
    it made, the lock of a live run naming this test process)."""
    old = hashlib.sha256(OLD).hexdigest()
    placed_dirs = {'dir', 'x', '.x.lock', 'disk'}
    return [k for k, v in snapshot(run).items()
            if not (v == old or (v == 'dir' and k in placed_dirs) or k == '.x.lock/pid')]
