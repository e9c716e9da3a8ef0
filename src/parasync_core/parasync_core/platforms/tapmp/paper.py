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

"""000's printed experiment tables (Section 6.2, Tables 4–6) and the reference they were measured on: one source,
read by the TAPMP report (printed beside a run's values) and by ``parasync-calibrate --targets`` (a targets file
saying ``published: tapmp.tables_4_6``).

:data:`TABLES_4_6` has the layout of a targets file (``parasync_tune.calibrate_targets``): STD and MAE per law,
error group and axis in µm (B in µrad), measured with the encoders; :data:`REDUCTIONS_4_6` the printed
"Reduction (%) (proposed compared with APD-DC)" rows. :func:`is_experiment` says whether a run's reference is the
one of Section 6.2 (centre (0, −0.01) m, radius 0.01 m, B amplitude 5°, circle and sine at 0.18 Hz).
"""
from __future__ import annotations

import math
from collections.abc import Mapping

#: the reference of 000 Section 6.2, as fields of :class:`~.trajectory.CircleSine` (phases not stated)
EXPERIMENT_REFERENCE = {'center_x': 0.0, 'center_z': -0.01, 'radius': 0.01, 'frequency': 0.18,
                        'b_amplitude': math.radians(5.0), 'b_frequency': 0.18}

#: (group, table, cite suffix) → law → stat → the printed values [µm, B in µrad] of 000 Tables 4–6
PRINTED_4_6 = {
    ('tracking', 'Table 4', ''): {'apd_dc': {'std': [4.93, 5.98, 4.27], 'mae': [4.16, 5.00, 3.62]},
                                  'sc_dc': {'std': [1.59, 2.02, 1.54], 'mae': [1.17, 1.43, 1.21]}},
    ('synchronization', 'Table 5', ''): {'apd_dc': {'std': [2.17, 1.86, 2.16], 'mae': [1.89, 1.47, 1.89]},
                                         'sc_dc': {'std': [0.65, 0.88, 0.46], 'mae': [0.51, 0.62, 0.37]}},
    ('task', 'Table 6', ' (X µm, Z µm, B µrad)'): {'apd_dc': {'std': [5.98, 1.87, 33.01], 'mae': [5.00, 1.63, 26.55]},
                                                   'sc_dc': {'std': [2.02, 0.39, 14.21], 'mae': [1.43, 0.32, 10.17]}},
}
#: the paper's row label of each law in Tables 4–6
ROW = {'apd_dc': 'APD–DC', 'sc_dc': 'Proposed'}
TABLES_4_6 = {
    'source': '000 Section 6.2, Tables 4–6 (experiment, encoders)',
    'basis': 'encoders',
    'scale': 1.0e-6,
    'targets': [{'law': law, 'group': group, 'stat': stat, 'values': values,
                 'cite': f'{table}, {ROW[law]}, {stat.upper()}{suffix}'}
                for (group, table, suffix), laws in PRINTED_4_6.items() for law, stats in laws.items()
                for stat, values in stats.items()],
}
#: group → stat → the printed reduction [%] of the proposed law against APD–DC (Tables 4–6, last row)
REDUCTIONS_4_6 = {'tracking': {'std': [67.75, 66.22, 63.93], 'mae': [71.88, 71.4, 66.57]},
                  'synchronization': {'std': [70.01, 52.69, 78.7], 'mae': [73.02, 57.82, 80.42]},
                  'task': {'std': [66.22, 79.14, 56.95], 'mae': [71.4, 80.37, 61.69]}}
#: what a targets file may name with ``published: tapmp.<name>``
PUBLISHED = {'tables_4_6': TABLES_4_6}


def printed(law: str, group: str, stat: str) -> list[float] | None:
    """The printed values [display units: µm, B in µrad] of one row of Tables 4–6, None if the paper has none."""
    return next((laws.get(law, {}).get(stat) for (g, _, _), laws in PRINTED_4_6.items() if g == group), None)


def is_experiment(reference: Mapping | None) -> bool:
    """Whether a run's reference (the fields of its CircleSine) is Section 6.2's (:data:`EXPERIMENT_REFERENCE`)."""
    return bool(reference) and all(math.isclose(float(reference.get(k, math.nan)), v, rel_tol=1e-9, abs_tol=1e-12)
                                   for k, v in EXPERIMENT_REFERENCE.items())
