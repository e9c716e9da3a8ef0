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

"""The packages are real, self-contained ament_python packages: colcon builds them from a copy of ``src/`` alone,
the install space holds every shipped configuration and launch file, its executables run them, and ``colcon test``
runs the packages' own tests."""
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from conftest import ROOT

colcon = Path(sys.executable).parent / 'colcon'
SRC = ROOT / 'src'
PKGS = sorted(p.name for p in SRC.iterdir() if (p / 'package.xml').exists())
BUILD_PRODUCTS = shutil.ignore_patterns('build', '*.egg-info', '__pycache__')


def files_under(root: Path) -> set[str]:
    """Every file below ``root``, as paths relative to it."""
    return {str(p.relative_to(root)) for p in root.rglob('*') if p.is_file() and '__pycache__' not in p.parts}


def test_no_package_points_outside_itself():
    links = [(p, p.resolve()) for p in SRC.rglob('*') if p.is_symlink()]
    outside = [f'{p} -> {t}' for p, t in links if SRC / p.relative_to(SRC).parts[0] not in t.parents]
    assert outside == []
    # the repository's config/ is the plant package's, not a second copy that could drift
    assert (ROOT / 'config').resolve() == SRC / 'parasync_plant' / 'config'


def test_pip_leaves_no_build_products_in_the_sources(tmp_path):
    shutil.copytree(SRC, tmp_path / 'src', ignore=BUILD_PRODUCTS)
    before = files_under(tmp_path / 'src')
    wheel = subprocess.run([sys.executable, '-m', 'pip', 'wheel', '-q', '--no-deps', '--no-build-isolation',
                            '-w', str(tmp_path / 'wheels'), *(str(tmp_path / 'src' / p) for p in PKGS)],
                           capture_output=True, text=True, timeout=300)
    assert wheel.returncode == 0, wheel.stderr
    assert len(list((tmp_path / 'wheels').glob('*.whl'))) == len(PKGS)
    assert sorted(files_under(tmp_path / 'src') - before) == []
    assert sorted(str(p) for p in (tmp_path / 'src').glob('*/*') if p.name == 'build' or p.suffix == '.egg-info') == []


@pytest.mark.skipif(not colcon.exists(), reason='colcon-common-extensions not installed')
def test_colcon_build_and_run_installed_executables(tmp_path):
    shutil.copytree(SRC, tmp_path / 'src', symlinks=True, ignore=BUILD_PRODUCTS)   # src/ alone, links kept
    env = {**os.environ, 'PATH': f'{colcon.parent}:{os.environ["PATH"]}'}
    build = subprocess.run([str(colcon), 'build', '--base-paths', 'src'], cwd=tmp_path, env=env,
                           capture_output=True, text=True, timeout=300)
    assert build.returncode == 0, build.stdout + build.stderr
    install = tmp_path / 'install'
    for pkg in PKGS:
        assert (install / pkg / 'share' / 'ament_index' / 'resource_index' / 'packages' / pkg).exists()
        assert (install / pkg / 'share' / pkg / 'package.xml').exists()
    share = install / 'parasync_plant' / 'share' / 'parasync_plant'
    config = share / 'config'
    # every shipped file is installed: par4 cases, fastdds.xml, sweeps, tuning, laws, the launch files
    for tree in ('config', 'launch'):
        assert files_under(share / tree) == files_under(SRC / 'parasync_plant' / tree)
    assert {'fastdds.xml', 'par4/case3.yaml', 'sweeps/tapmp_mass_friction.yaml', 'tuning/par4.yaml'} <= \
        files_under(config)
    assert not any(p.is_symlink() for p in config.rglob('*'))
    run_env = {**env, 'PYTHONPATH': os.pathsep.join(str(next((install / p / 'lib').glob('python*/site-packages')))
                                                   for p in PKGS)}

    def installed(pkg: str, exe: str, *args: str, env: dict = run_env) -> subprocess.CompletedProcess:
        return subprocess.run([str(install / pkg / 'lib' / pkg / exe), *args], env=env, capture_output=True,
                              text=True, timeout=120)

    check = installed('parasync_record', 'parasync-sim', '--check', str(config / 'tapmp_sim.yaml'),
                      str(config / 'laws' / 'apd_dc.yaml'))
    assert check.returncode == 0 and 'law apd_dc, 25000 ticks' in check.stdout, check.stderr
    # a Par4 case run from the install space gives the numbers the repository's files give
    short = tmp_path / 'short.yaml'
    short.write_text('/**:\n  ros__parameters:\n    duration: 2.0\n')
    case = ['par4_sim.yaml', 'par4/case3.yaml', 'laws/spd_tde.yaml']
    ran = installed('parasync_record', 'parasync-sim', '--engine', 'numpy', *(str(config / c) for c in case),
                    str(short))
    here = subprocess.run([str(Path(sys.executable).parent / 'parasync-sim'), '--engine', 'numpy',
                           *(str(ROOT / 'config' / c) for c in case), str(short)], capture_output=True, text=True,
                          timeout=120)
    assert ran.returncode == 0 and here.returncode == 0, ran.stderr + here.stderr
    assert 'spd_tde: 400 ticks' in ran.stdout
    assert ran.stdout.splitlines()[1:] == here.stdout.splitlines()[1:]      # the error lines, bit for bit
    # a tuning description's relative bases resolve inside the install space
    tune = installed('parasync_tune', 'parasync-tune', str(config / 'tuning' / 'par4.yaml'), '--law', 'pd',
                     '--check')
    assert tune.returncode == 0, tune.stderr
    # colcon test runs a package's own test/ (its unit tests and the ament lint tests) with pytest
    tested = subprocess.run([str(colcon), 'test', '--base-paths', 'src', '--packages-select', 'parasync_traj',
                             'parasync_ros'], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert tested.returncode == 0, tested.stdout + tested.stderr
    for pkg in ('parasync_traj', 'parasync_ros'):
        suite = ET.parse(tmp_path / 'build' / pkg / 'pytest.xml').getroot()
        suite = suite if suite.tag == 'testsuite' else suite.find('testsuite')
        names = {c.get('name') for c in suite.iter('testcase')}
        assert {'test_flake8', 'test_pep257'} <= names and len(names) >= 4, names
        # test_copyright: run where ament_copyright is importable, else its module is reported skipped
        assert names & {'test_copyright', 'test.test_copyright'}, names
        assert (suite.get('failures'), suite.get('errors')) == ('0', '0')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('plant:\n  ros__parameters:\n    viscous: [1.0, 2.0]\n')
    node = installed('parasync_plant', 'plant_node', '--ros-args', '--params-file', str(config / 'tapmp_sim.yaml'),
                     '--params-file', str(bad))
    assert node.returncode == 2
    assert 'bad.yaml: plant.viscous: expected 3 finite numbers ≥ 0 [N·s/m] (one per joint), got [1.0, 2.0]' in \
        node.stderr
