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

"""How a completed graph run ended, from its bag: ``python -m parasync_record.outcome BAG``.

Prints the cabinet's first stop (a trip or an e-stop: tick, time, reason, motors) and exits with
``EXIT_CABINET_STOPPED`` (4) if the amplifiers were disabled at any time, 0 if they stayed enabled throughout;
1 with one line if the bag cannot be read. ``scripts/run_experiment.sh`` calls it after every completed run.
"""
from __future__ import annotations

import sys

from parasync_core.sim.cabinet import EXIT_CABINET_STOPPED, first_stop

from .analysis import AnalysisError, load_run


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        print('usage: python -m parasync_record.outcome BAG', file=sys.stderr)
        return 2
    try:
        events = load_run(args[0]).meta.get('cabinet_events', [])
    except (AnalysisError, OSError) as exc:
        print(f'[run] cannot read {args[0]}: {exc}', file=sys.stderr)
        return 1
    line = first_stop(events)
    if line is None:
        return 0
    print(f'[run] cabinet: {line} (exit status {EXIT_CABINET_STOPPED}; events in the report)', file=sys.stderr)
    return EXIT_CABINET_STOPPED


if __name__ == '__main__':
    raise SystemExit(main())
