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

"""Validate the configurations of many runs before the first of them starts (the job scripts).

    python -m parasync_record.check_runs NAME|A.yaml|B.yaml ... [NAME|...]

Each argument is a run: its name and its parameter files, separated by ``|``. Every run is checked as
``parasync-sim --check`` and the nodes check it (:func:`~.recorder_params.check_run`); exit status 2 names the
first run refused, with the file, node and key.
"""
from __future__ import annotations

import sys

from parasync_core.params.reader import ConfigError

from .recorder_params import check_run


def main(argv: list[str] | None = None) -> int:
    runs = [a.split('|') for a in (sys.argv[1:] if argv is None else argv)]
    for name, *files in runs:
        try:
            check_run([f for f in files if f])
        except (ConfigError, OSError) as exc:
            print(f'[check] run {name}: configuration error: {exc}; nothing started', file=sys.stderr)
            return 2
    print(f'[check] {len(runs)} run configurations OK')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
