"""The exit status says how a run ended: 0 only when it completed with the amplifiers enabled throughout, 4 when
it completed but the cabinet disabled them (the first stop printed: tick, time, reason, motor), in-process and
through the graph alike; a job counts such a run as a result, not a failure. A run script killed outright leaves no
process behind."""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import graph_runs as gr
from conftest import CONFIG, ROOT, venv_bin
from parasync_core.sim.cabinet import EXIT_CABINET_STOPPED, first_stop
from parasync_record import bag_reader

TRIPS = [str(CONFIG / 'tapmp_sim.yaml'), str(CONFIG / 'laws' / 'pd.yaml')]   # no gravity compensation: it sags
# the flying start (differentiator on the motion, the delay line holding PD's first command) reaches the fatal
# following error one tick later than empty histories did (tick 240)
STOP = 'amplifiers disabled at tick 241 (t = 0.0241 s): fatal_following_error, motor 3'


def test_the_first_stop_is_described_in_one_line():
    events = [{'event': 'fault_injected', 'tick': 3, 't': 3e-4},
              {'event': 'amplifiers_disabled', 'tick': 7, 't': 7e-4, 'reason': 'soft_limit', 'motors': [1, 3]},
              {'event': 'amplifiers_disabled', 'tick': 9, 't': 9e-4, 'reason': 'estop'}]
    assert first_stop(events) == 'amplifiers disabled at tick 7 (t = 0.0007 s): soft_limit, motors 1, 3'
    assert first_stop(events[:1]) is None and first_stop([]) is None


def test_parasync_sim_exits_4_naming_the_first_trip(tmp_path):
    short = gr.short_config(tmp_path, 0.05)
    done = subprocess.run([venv_bin('parasync-sim'), '--engine', 'numba', *TRIPS, str(short)], capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == EXIT_CABINET_STOPPED, done.stderr
    assert f'parasync-sim: cabinet: {STOP}' in done.stderr
    clean = subprocess.run([venv_bin('parasync-sim'), '--engine', 'numba', str(CONFIG / 'tapmp_sim.yaml'),
                            str(short)], capture_output=True, text=True, timeout=300)
    assert clean.returncode == 0, clean.stderr


def test_a_graph_run_whose_cabinet_tripped_exits_4_with_its_bag_and_report(tmp_path):
    bag = tmp_path / 'pd.mcap'
    done = gr.run(bag, [*TRIPS, str(gr.short_config(tmp_path, 0.05))], timeout=180)
    assert done.returncode == EXIT_CABINET_STOPPED, done.stdout
    assert f'[run] cabinet: {STOP}' in done.stdout
    assert bag.exists() and (tmp_path / 'pd.report' / 'report.md').exists()


def test_a_job_counts_a_tripped_run_as_a_result(tmp_path):
    script = (f'set -euo pipefail; root={ROOT}; jobs=1; . "$root/scripts/jobs.sh"\n'
              'job tripped x bash -c "exit 4"; job fine x true; jobs_wait; echo "ended $?"\n'
              'job broken x bash -c "exit 1"; jobs_wait || echo "failed $?"\n')
    done = subprocess.run(['bash', '-c', script], capture_output=True, text=True, timeout=60)
    assert 'the cabinet disabled the amplifiers in: tripped' in done.stdout and 'ended 0' in done.stdout
    assert 'failed 1' in done.stdout and 'broken (status 1)' in done.stderr


def processes_naming(text: str) -> list[str]:
    """Command lines of the live processes that mention ``text`` (a run's own temporary folder)."""
    out = []
    for d in Path('/proc').iterdir():
        if d.name.isdigit():
            try:
                cmd = (d / 'cmdline').read_bytes().replace(b'\0', b' ').decode(errors='replace')
            except OSError:
                continue
            if text in cmd and (d / 'stat').read_text().split(') ')[-1][0] != 'Z':
                out.append(cmd)
    return out


@pytest.mark.skipif(not sys.platform.startswith('linux'), reason='prctl(PR_SET_PDEATHSIG) is Linux')
@pytest.mark.parametrize('deployment', ['composed', 'separate'])
def test_a_killed_run_script_leaves_no_process_behind_and_a_closed_bag(tmp_path, deployment):
    bag = tmp_path / 'killed.mcap'
    p = gr.start(bag, gr.configs('sc_dc', gr.short_config(tmp_path, 20.0, **{'graph.progress_every': 0.2,
                                                                             'graph.deployment': deployment})),
                 '--no-analysis')
    gr.wait_for_progress(tmp_path / 'killed.logs' / 'plant.log')
    os.kill(p.pid, signal.SIGKILL)                     # the script alone: it cannot stop its children itself
    p.wait(timeout=60)                                 # reaped at once, as a shell does (its progress display
    p.communicate(timeout=120)                         # follows the log while the script's pid exists)
    deadline = time.monotonic() + 60
    while processes_naming(str(tmp_path)) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not processes_naming(str(tmp_path))
    info = bag_reader.inspect(bag)
    assert not info.truncated and info.counts.get('/joint_states', 0) > 0
