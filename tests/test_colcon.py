"""The packages are real ament_python packages: colcon builds them and the installed executables run."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import ROOT

colcon = Path(sys.executable).parent / 'colcon'


@pytest.mark.skipif(not colcon.exists(), reason='colcon-common-extensions not installed')
def test_colcon_build_and_run_installed_executables(tmp_path):
    shutil.copytree(ROOT / 'src', tmp_path / 'src', symlinks=False,
                    ignore=shutil.ignore_patterns('build', '*.egg-info', '__pycache__'))
    env = {**os.environ, 'PATH': f'{colcon.parent}:{os.environ["PATH"]}'}
    build = subprocess.run([str(colcon), 'build', '--base-paths', 'src'], cwd=tmp_path, env=env,
                           capture_output=True, text=True, timeout=300)
    assert build.returncode == 0, build.stdout + build.stderr
    install = tmp_path / 'install'
    pkgs = sorted(p.name for p in (ROOT / 'src').iterdir() if (p / 'package.xml').exists())
    for pkg in pkgs:
        assert (install / pkg / 'share' / 'ament_index' / 'resource_index' / 'packages' / pkg).exists()
        assert (install / pkg / 'share' / pkg / 'package.xml').exists()
    run_env = {**env, 'PYTHONPATH': os.pathsep.join(str(next((install / p / 'lib').glob('python*/site-packages')))
                                                   for p in pkgs)}
    config = install / 'parasync_plant' / 'share' / 'parasync_plant' / 'config'
    check = subprocess.run([str(install / 'parasync_record' / 'lib' / 'parasync_record' / 'parasync-sim'), '--check',
                            str(config / 'tapmp_sim.yaml'), str(config / 'laws' / 'apd_dc.yaml')],
                           env=run_env, capture_output=True, text=True, timeout=60)
    assert check.returncode == 0 and 'law apd_dc, 25000 ticks' in check.stdout, check.stderr
    bad = tmp_path / 'bad.yaml'
    bad.write_text('plant:\n  ros__parameters:\n    viscous: [1.0, 2.0]\n')
    node = subprocess.run([str(install / 'parasync_plant' / 'lib' / 'parasync_plant' / 'plant_node'), '--ros-args',
                           '--params-file', str(config / 'tapmp_sim.yaml'), '--params-file', str(bad)],
                          env=run_env, capture_output=True, text=True, timeout=60)
    assert node.returncode == 2
    assert 'bad.yaml: plant.viscous: expected 3 finite numbers ≥ 0 [N·s/m] (one per joint), got [1.0, 2.0]' in \
        node.stderr
