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

"""ParaSync benchmark: every speed figure with its ratio to a baseline measured in the same run.

    scripts/bench [--ticks N] [--skip graph,variants,core,sweep,recorder,analysis]

1. baseline   a bare lock-step ping-pong between two rclpy processes (`rclpy.spin_once`, JointState, RELIABLE)
2. graph      the default TAPMP experiment (SC–DC, 2.5 s = 25,000 ticks at 10 kHz, recorder on) through the node
              graph as configured (composed cabinet, pinned), then separate processes and unpinned: ticks/s,
              real-time factor, ratio to the baseline, CPU cores used, whether the bag holds every message
3. core       in-process µs/tick and real-time factor of both platforms, reference numpy path and compiled
              (`parasync-bench`), and a batch of 16 runs
4. sweep      runs/s of a 64-run Monte-Carlo sweep of the default experiment (config/sweeps/tapmp_mass_friction.yaml)
              on a Dask LocalCluster of 1 and of 2 worker processes, and their ratio (cluster start-up and the
              workers' first kernel load not counted)
5. recorder   messages/s the recorder takes from an unpaced publisher, nothing dropped
6. analysis   seconds to analyse a bag of ≈ 1,000,000 messages

A benchmark, not a test: it asserts nothing about speed. DDS stays on localhost, each part in a domain of its own,
claimed machine-wide as the scripts and tests claim theirs (tests/domains.py, scripts/ros_env.sh): a bench beside a
test suite or a run never shares a domain with them.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
sys.path.insert(0, str(ROOT / 'tests'))
import domains  # noqa: E402  - the machine-wide domain claim (ros_env.sh's, in Python)
PINGPONG = r'''
import sys, time, rclpy
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState
role, n = sys.argv[1], int(sys.argv[2])
rclpy.init()
node = rclpy.create_node('pp_' + role)
q = QoSProfile(depth=10)
out, inp = ('/pp_ping', '/pp_pong') if role == 'ping' else ('/pp_pong', '/pp_ping')
pub = node.create_publisher(JointState, out, q)
got = []
node.create_subscription(JointState, inp, lambda m: got.append(m), q)
while pub.get_subscription_count() < 1 or node.count_publishers(inp) < 1:
    rclpy.spin_once(node, timeout_sec=0.05)
time.sleep(0.5)
msg = JointState(name=['q1', 'q2', 'q3'], position=[0.0] * 3, velocity=[0.0] * 3, effort=[0.0] * 3)
if role == 'ping':
    t0 = time.perf_counter()
    for k in range(n):
        msg.header.stamp.nanosec = k
        pub.publish(msg)
        while not got:
            rclpy.spin_once(node, timeout_sec=1.0)
        got.clear()
    print(n / (time.perf_counter() - t0))
else:
    for k in range(n):
        while not got:
            rclpy.spin_once(node, timeout_sec=1.0)
        got.clear()
        pub.publish(msg)
    time.sleep(0.5)
'''


def env() -> dict:
    """Localhost-only DDS on a newly claimed domain (held until this process exits)."""
    return {**os.environ, 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST', 'ROS_DOMAIN_ID': str(domains.claim())}


def baseline(n: int) -> float:
    """Round trips per second of the plain spin_once ping-pong."""
    e = env()
    pong = subprocess.Popen([sys.executable, '-c', PINGPONG, 'pong', str(n)], env=e)
    ping = subprocess.run([sys.executable, '-c', PINGPONG, 'ping', str(n)], env=e, capture_output=True,
                          text=True, timeout=300)
    pong.wait(timeout=60)
    return float(ping.stdout.strip())


#: graph variants measured: name → /** graph.* overrides (the first is the default experiment as configured)
VARIANTS = {
    'composed': {},
    'separate': {'deployment': 'separate'},
    'composed-unpinned': {'cpu_affinity': 'none'},
    'composed-no-truth': {'truth': 'false'},      # what /parasync/truth costs the lock-step loop
}


def graph(ticks: int | None, tmp: Path, name: str, overrides: dict) -> dict:
    """The default experiment (SC–DC, recorder on) through the graph with ``overrides`` of graph.*; ticks/s of
    the plant's loop, CPU cores the graph's processes used over the run, and whether the bag is complete."""
    import resource
    from parasync_core import topics
    from parasync_record import bag_reader
    lines = ['/**:', '  ros__parameters:'] + ([f'    duration: {ticks * 1e-4!r}'] if ticks else [])
    lines += ['    graph:'] + [f'      {k}: {v}' for k, v in overrides.items()] if overrides else []
    over = tmp / f'{name}.yaml'
    over.write_text('\n'.join(lines) + '\n' if len(lines) > 2 else '{}\n')
    bag = tmp / name                  # the run's bag folder
    before, t0 = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter()
    out = subprocess.run(['bash', str(ROOT / 'scripts' / 'run_experiment.sh'), '--no-analysis', '--bag', str(bag),
                          str(ROOT / 'config' / 'tapmp_sim.yaml'), str(ROOT / 'config' / 'laws' / 'sc_dc.yaml'),
                          str(over)], capture_output=True, text=True, timeout=3600)
    wall, after = time.perf_counter() - t0, resource.getrusage(resource.RUSAGE_CHILDREN)
    m = re.search(r'run complete: (\d+) ticks in ([\d.]+) s', (tmp / f'{name}.logs' / 'plant.log').read_text())
    if out.returncode or not m:
        raise RuntimeError(f'graph run {name} failed ({out.returncode}):\n{out.stdout[-2000:]}{out.stderr[-2000:]}')
    published: dict[str, int] = {}
    for _, _, _, msg in bag_reader.read_messages(bag, topics=[topics.EVENTS]):
        ev = json.loads(msg)
        if ev['event'] == 'published':
            for t, c in ev['counts'].items():
                published[t] = published.get(t, 0) + c
    counts = bag_reader.topic_counts(bag)
    cpu = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    return {'ticks': int(m.group(1)), 'ticks_per_s': int(m.group(1)) / float(m.group(2)), 'wall': wall,
            'cores': cpu / wall, 'complete': bool(published) and all(counts.get(t) == c for t, c in published.items())}


CORE = {  # config, laws, simulated seconds of the numpy run, of each compiled run
    'tapmp_sim.yaml': (('apd_dc', 'sc_dc'), 0.2, 2.5),
    'par4_sim.yaml': (('pd', 'spd_tde'), 1.0, 40.0),
}


def core() -> dict:
    """Per configuration and law: reference numpy path, compiled engine (same numbers bit for bit), batch of 16."""
    from parasync_core.bench import measure, measure_batch
    out = {}
    for name, (laws, seconds, fast) in CORE.items():
        paths = [str(ROOT / 'config' / name)]
        for law in laws:
            out[f'{name.split("_")[0]} {law}'] = {
                'numpy': measure(paths, law, seconds), 'numba': measure(paths, law, fast, engine='numba'),
                'batch': measure_batch(paths, law, fast)}
    return out


def recorder(count: int, tmp: Path) -> float:
    """Messages per second the recorder (its own process, reliable readers) takes from an unpaced publisher
    (count ticks × 2 messages), and how many of them are in the bag."""
    e = env()
    bag = tmp / 'rec'
    rec = subprocess.Popen([str(BIN / 'recorder_node'), '--ros-args', '-p', f'output:={bag}',
                            '-p', 'expect_nodes:=[fake]', '-p', 'timeout:=20.0'], env=e,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, str(ROOT / 'tests' / 'fake_publisher.py'), '--count', str(count)], env=e,
                   check=True, timeout=600, stdout=subprocess.DEVNULL)
    rec.wait(timeout=600)
    wall = time.perf_counter() - t0
    from parasync_core import topics
    from parasync_record import bag_reader
    counts = bag_reader.topic_counts(bag)
    streams = counts.get(topics.JOINT_STATES, 0) + counts.get(topics.CLOCK, 0)
    return sum(counts.values()) / wall, streams


def analysis(ticks: int, tmp: Path) -> tuple[float, int]:
    """Seconds to analyse an exported bag of ≈ 3 messages per tick (+ references)."""
    from parasync_core.timeseries import TimeSeries
    from parasync_record import analysis as an
    from parasync_record.export import write_timeseries_bag
    from parasync_record import bag_reader
    import dataclasses
    from parasync_core.setups import load_run
    from parasync_core.sim.reference import reference_arrays
    cfg = load_run([str(ROOT / 'config' / 'tapmp_sim.yaml'), str(ROOT / 'config' / 'laws' / 'sc_dc.yaml')])
    r = reference_arrays(dataclasses.replace(cfg.reference, ticks=ticks), 'numba')
    ts = TimeSeries(r.t, r.q + 1e-6, r.q, r.qd, r.qdd, r.x, r.xd, r.xdd, r.q * 0, r.q * 0, r.x,
                    {'rig': {'L1': 0.09}, 'platform': cfg.plant.platform.name, 'servo_period': 1e-4})
    bag = tmp / 'big'
    write_timeseries_bag(ts, bag, 'sc_dc', chunk_size=500)
    n = sum(bag_reader.topic_counts(bag).values())
    t0 = time.perf_counter()
    an.analyse(bag)
    return time.perf_counter() - t0, n


def sweeps(tmp: Path, workers=(1, 2)) -> dict[int, float]:
    """Runs per second of the mass/friction sweep with each number of local workers."""
    from parasync_tune import spec, sweep
    from parasync_tune.cluster import client
    from parasync_tune.table import ResultDir
    sw = spec.load(ROOT / 'config' / 'sweeps' / 'tapmp_mass_friction.yaml')
    pts = sweep.check(sw)
    out = {}
    for w in workers:
        with client(workers=w) as c:
            c.run(sweep.evaluate, sw, [0], pts)           # every worker loads the compiled kernels once
            done = sweep.run(sw, ResultDir(tmp / f'sweep{w}', spec.dump(sw), sw.digest), c, progress=lambda s: None)
        out[w] = done.rate
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--ticks', type=int, default=None,
                    help='graph run length in 10 kHz ticks (default: the experiment\'s own 2.5 s, 25,000 ticks)')
    ap.add_argument('--skip', default='', help='comma-separated parts to skip: graph, variants (the non-default '
                                               'graph variants), core, sweep, recorder, analysis')
    a = ap.parse_args()
    skip = set(filter(None, a.skip.split(',')))
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        base = baseline(3000)
        print(f'baseline  spin_once ping-pong, 2 processes:      {base:8.0f} round trips/s')
        if 'graph' not in skip:
            for name, overrides in VARIANTS.items():
                if name != 'composed' and 'variants' in skip:
                    continue
                g = graph(a.ticks, tmp, name, overrides)
                print(f'graph     {name:18s} recorder on:        {g["ticks_per_s"]:8.0f} ticks/s '
                      f'(real-time factor {g["ticks_per_s"] / 1e4:.3f}, {g["ticks_per_s"] / base:.2f}× baseline, '
                      f'{g["ticks"]} ticks, bag {"complete" if g["complete"] else "INCOMPLETE"}, '
                      f'{g["cores"]:.2f} cores over the {g["wall"]:.1f} s run incl. start-up)')
        if 'core' not in skip:
            for run, r in core().items():
                (us, rtf), (fus, frtf), (agg, threads) = r['numpy'], r['numba'], r['batch']
                print(f'core      {run:13s} numpy:               {us:8.1f} µs/tick ({rtf:.3f}× real time)')
                print(f'core      {run:13s} numba:               {fus:8.2f} µs/tick ({frtf:.1f}× real time, '
                      f'{us / fus:.0f}× numpy)')
                print(f'core      {run:13s} batch of 16 ({threads} threads): {agg:8.1f} simulated s per wall s '
                      f'({agg / frtf:.2f}× one compiled run)')
        if 'sweep' not in skip:
            r = sweeps(tmp)
            print(f'sweep     64 runs of 2.5 s, LocalCluster:        {r[1]:8.1f} runs/s with 1 worker, '
                  f'{r[2]:.1f} with 2 ({r[2] / r[1]:.2f}×)')
        if 'recorder' not in skip:
            rate, streams = recorder(50000, tmp)
            print(f'recorder  unpaced publisher, own process:        {rate:8.0f} messages/s ({streams} of {2 * 50000} '
                  f'stream messages recorded, {rate / base:.2f}× baseline rate)')
        if 'analysis' not in skip:
            secs, n = analysis(333_000, tmp)
            print(f'analysis  bag of {n} messages:               {secs:8.2f} s ({n / secs:,.0f} messages/s)')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
