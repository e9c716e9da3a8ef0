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

"""A Par4 case study (001 Section 4.2), one law, as ``scripts/par4_job.sh`` runs each of its nine.

Usage: ``ros2 launch parasync_plant par4.launch.py case:=case3 law:=spd_tde [config:=...] [bag:=...]``
"""
from parasync_plant.launching import experiment

CONFIGS = 'par4_sim.yaml par4/{case}.yaml laws/{law}.yaml'
ARGUMENTS = {'case': ('case1', 'the case study: config/par4/<case>.yaml'),
             'law': ('spd_tde', 'the control law: config/laws/<law>.yaml')}


def generate_launch_description():
    return experiment(CONFIGS, ARGUMENTS)
