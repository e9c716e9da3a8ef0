"""A run never overwrites or deletes what it did not create, and an unusable output path stops it before any work:
the run script, parasync-sim and the recorder, each with exit status 2 and one line naming the path."""
import os
import subprocess

import pytest

import graph_runs as gr
from conftest import CONFIG, ROOT, venv_bin
from parasync_record import analysis, outputs
from parasync_record.bag_writer import BagWriter

BASE = [str(CONFIG / 'tapmp_sim.yaml')]
SCRIPT = ROOT / 'scripts' / 'run_experiment.sh'
OLD = b'the bag of an earlier run\n'


def script(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(['bash', str(SCRIPT), *args], capture_output=True, text=True, timeout=120)


def files_under(path) -> set:
    return {p.relative_to(path) for p in path.rglob('*')}


@pytest.fixture
def short(tmp_path):
    return str(gr.short_config(tmp_path, 0.02))


@pytest.mark.parametrize('name', ['run.mcap', 'run.logs', 'run.report', 'run.recorder.yaml'])
def test_an_existing_bag_or_what_belongs_to_it_is_refused_and_left_as_it_was(tmp_path, short, name):
    runs = tmp_path / 'runs'
    runs.mkdir()
    (runs / name).write_bytes(OLD)
    before = files_under(runs)
    done = gr.run(runs / 'run.mcap', [*BASE, short], timeout=120)
    assert done.returncode == 2, done.stdout
    assert f'{runs / name} exists' in done.stdout and 'nothing started' in done.stdout
    assert (runs / name).read_bytes() == OLD and files_under(runs) == before


def test_overwrite_replaces_the_old_run_bag_logs_and_report(tmp_path, short):
    runs = tmp_path / 'runs'
    (runs / 'run.report').mkdir(parents=True)
    (runs / 'run.report' / 'stale.md').write_text('from the old run')
    (runs / 'run.mcap').write_bytes(OLD)
    done = gr.run(runs / 'run.mcap', [*BASE, short], '--overwrite', timeout=180)
    assert done.returncode == 0, done.stdout
    assert analysis.load_run(runs / 'run.mcap').t.size == 200
    assert analysis.analyse(runs / 'run.mcap')['ended'] == 'complete'      # the recorder's own record
    assert not (runs / 'run.report' / 'stale.md').exists() and (runs / 'run.report' / 'report.md').exists()
    assert not (runs / '.run.lock').exists()


def test_a_bag_path_another_live_run_holds_is_refused(tmp_path, short):
    lock = tmp_path / '.run.lock'
    lock.mkdir()
    (lock / 'pid').write_text(str(os.getpid()))        # this test process: alive
    done = gr.run(tmp_path / 'run.mcap', [*BASE, short], timeout=120)
    assert done.returncode == 2, done.stdout
    assert f'is being written by another run (pid {os.getpid()})' in done.stdout
    assert lock.exists() and not (tmp_path / 'run.mcap').exists()


def test_the_lock_of_a_run_that_is_gone_is_taken_over_and_released(tmp_path, short):
    dead = subprocess.Popen(['true'])
    dead.wait()                                         # its pid names no process any more
    lock = tmp_path / '.run.lock'
    lock.mkdir()
    (lock / 'pid').write_text(str(dead.pid))
    done = gr.run(tmp_path / 'run.mcap', [*BASE, short], '--no-analysis', timeout=180)
    assert done.returncode == 0, done.stdout
    assert (tmp_path / 'run.mcap').exists() and not lock.exists()
    assert list((tmp_path / 'run.logs' / 'ros').iterdir()), 'rcl logs belong to the run'


@pytest.mark.parametrize('args,message', [
    (['--frobnicate', *BASE], '[run] unknown option --frobnicate'),
    (['--bag'], '[run] --bag needs a path'),
    (['--bag', '', *BASE], '[run] --bag needs a path'),
    ([], 'usage:'),
])
def test_bad_command_lines_print_the_usage_and_create_nothing(args, message):
    bags = ROOT / 'bags'
    before = set(bags.iterdir()) if bags.exists() else set()
    done = script(*args)
    assert done.returncode == 2
    assert message in done.stderr and 'usage:' in done.stderr and 'Traceback' not in done.stderr
    assert (set(bags.iterdir()) if bags.exists() else set()) == before


def test_an_unusable_bag_directory_stops_the_run_before_any_node(tmp_path, short):
    (tmp_path / 'afile').write_text('not a directory')
    done = gr.run(tmp_path / 'afile' / 'sub' / 'run.mcap', [*BASE, short], timeout=120)
    assert done.returncode == 2, done.stdout
    assert f"cannot write the bag's directory {tmp_path / 'afile' / 'sub'}" in done.stdout
    (tmp_path / 'dir.mcap').mkdir()
    done = gr.run(tmp_path / 'dir.mcap', [*BASE, short], timeout=120)
    assert done.returncode == 2 and 'is a directory' in done.stdout, done.stdout


@pytest.mark.parametrize('option,name', [('--save', 'run.npz'), ('--save', 'run'), ('--bag', 'run.mcap')])
def test_parasync_sim_refuses_an_existing_output_before_simulating(tmp_path, short, option, name):
    target = tmp_path / (name if name.endswith(('.npz', '.mcap')) else name + '.npz')
    target.write_bytes(OLD)
    done = subprocess.run([venv_bin('parasync-sim'), option, str(tmp_path / name), *BASE, short],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    assert f'{option} {target}: exists' in done.stderr and 'ticks' not in done.stdout
    assert target.read_bytes() == OLD


def test_parasync_sim_refuses_an_output_under_a_file(tmp_path, short):
    (tmp_path / 'afile').write_text('x')
    done = subprocess.run([venv_bin('parasync-sim'), '--bag', str(tmp_path / 'afile' / 'run.mcap'), *BASE, short],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and f"{tmp_path / 'afile'} is not a directory" in done.stderr


def test_the_bag_writer_never_opens_an_existing_file(tmp_path):
    path = tmp_path / 'run.mcap'
    path.write_bytes(OLD)
    with pytest.raises(FileExistsError):
        BagWriter(path)
    assert path.read_bytes() == OLD


def test_the_recorder_refuses_an_existing_output_with_status_2(tmp_path):
    path = tmp_path / 'run.mcap'
    path.write_bytes(OLD)
    env = {**os.environ, 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
    done = subprocess.run([venv_bin('recorder_node'), '--ros-args', '-p', f'output:={path}'], capture_output=True,
                          text=True, timeout=120, env=env)
    assert done.returncode == 2, done.stderr
    assert f'output: {path}: File exists' in done.stderr and path.read_bytes() == OLD


def test_new_file_names_what_is_wrong():
    with pytest.raises(outputs.OutputError, match='is a directory'):
        outputs.new_file(ROOT, '--bag')
    with pytest.raises(outputs.OutputError, match='exists'):
        outputs.new_file(ROOT / 'README.md', '--save')
    assert outputs.new_file(ROOT / 'no' / 'such' / 'dir' / 'x.npz', '--save') == ROOT / 'no/such/dir/x.npz'


def test_parasync_analyze_refuses_an_unusable_report_directory_before_reading(tmp_path):
    (tmp_path / 'afile').write_text('x')
    for out, message in ((tmp_path / 'afile', 'exists and is not a directory'),
                         (tmp_path / 'afile' / 'report', f"{tmp_path / 'afile'} is not a directory")):
        done = subprocess.run([venv_bin('parasync-analyze'), str(tmp_path / 'missing.mcap'), '-o', str(out)],
                              capture_output=True, text=True, timeout=60)
        assert done.returncode == 2 and message in done.stderr and 'missing.mcap' not in done.stderr
