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

"""One run in the separate deployment (one process per node: recorder, trajectory, controller, plant), as
``scripts/run_experiment.sh`` starts it for ``graph.deployment: separate`` (config/separate.yaml).

Usage: ``ros2 launch parasync_plant separate.launch.py base:=par4_sim.yaml law:=pd [config:=par4/case2.yaml]
[bag:=...]``
"""
from parasync_plant.launching import experiment

CONFIGS = '{base} laws/{law}.yaml separate.yaml'
ARGUMENTS = {'base': ('tapmp_sim.yaml', 'the platform\'s configuration: tapmp_sim.yaml or par4_sim.yaml'),
             'law': ('sc_dc', 'the control law: config/laws/<law>.yaml')}


def generate_launch_description():
    return experiment(CONFIGS, ARGUMENTS)
