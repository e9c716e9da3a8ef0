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

"""Every file has a copyright and license: ``reuse lint`` (REUSE 3.3: SPDX tags, LICENSES/, REUSE.toml for the files
that cannot carry a header) over the repository, in one header format that ament_copyright accepts as well (its
Apache 2.0 template; the packages' test/test_copyright.py run it where it is installed)."""
import shutil
import subprocess
from pathlib import Path

from conftest import ROOT, venv_bin

#: the header every source file starts with (after a shebang): this file's own first 14 lines
HEADER = ''.join(Path(__file__).read_text(encoding='utf-8').splitlines(keepends=True)[:14])


def reuse_lint(root: Path) -> subprocess.CompletedProcess:
    return subprocess.run([venv_bin('reuse'), '--root', str(root), 'lint'], capture_output=True, text=True,
                          timeout=300)


def sources() -> list[Path]:
    """The repository's Python and shell sources (git's view: what a clone holds)."""
    names = subprocess.run(['git', 'ls-files'], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    return [ROOT / n for n in names if n.endswith(('.py', '.sh')) or n in ('scripts/bench', '.ci/run')]


def test_the_repository_is_reuse_compliant():
    done = reuse_lint(ROOT)
    assert done.returncode == 0, done.stdout + done.stderr
    assert 'Apache-2.0' in done.stdout and (ROOT / 'LICENSES' / 'Apache-2.0.txt').is_file()


def test_every_source_starts_with_the_one_header():
    assert 'License-Identifier: Apache-2.0\n' in HEADER and 'limitations under the License.' in HEADER
    for path in sources():
        text = path.read_text(encoding='utf-8')
        body = text.split('\n', 1)[1] if text.startswith('#!') else text
        assert body.startswith(HEADER), path


def test_a_file_without_the_header_fails_the_lint(tmp_path):
    for name in ('LICENSES', 'REUSE.toml'):
        (shutil.copytree if (ROOT / name).is_dir() else shutil.copy)(ROOT / name, tmp_path / name)
    (tmp_path / 'good.py').write_text(HEADER + '\nx = 1\n')
    assert reuse_lint(tmp_path).returncode == 0
    (tmp_path / 'bad.py').write_text('x = 1\n')
    done = reuse_lint(tmp_path)
    assert done.returncode == 1 and 'bad.py' in done.stdout and 'good.py' not in done.stdout.split('# SUMMARY')[0]
