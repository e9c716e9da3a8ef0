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

"""The default TAPMP experiment (000 Section 5.2), one law, as ``scripts/main_job.sh`` runs each of its two.

Usage: ``ros2 launch parasync_plant tapmp.launch.py law:=sc_dc [config:='tapmp_experiment.yaml /abs/mine.yaml']
[bag:=/tmp/sc_dc] [namespace:=/cab1]``
"""
from parasync_plant.launching import experiment

CONFIGS = 'tapmp_sim.yaml laws/{law}.yaml'
ARGUMENTS = {'law': ('sc_dc', 'the control law: config/laws/<law>.yaml')}


def generate_launch_description():
    return experiment(CONFIGS, ARGUMENTS)
