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

"""The bag's ros2msg schemas carry every nested definition; the job scripts' pre-check refuses a bad run."""
from parasync_record import check_runs
from parasync_record.msgdefs import DELIMITER, full_definition, split_type


def test_joint_state_schema_nests_header_and_time_once():
    text = full_definition('sensor_msgs/msg/JointState')
    assert text.startswith('# This is a message that holds data')
    assert text.count(DELIMITER) == 2
    assert text.index('MSG: std_msgs/Header') < text.index('MSG: builtin_interfaces/Time')
    assert split_type('sensor_msgs/JointState') == split_type('sensor_msgs/msg/JointState')


def test_check_runs_names_the_refused_run(tmp_path, capsys):
    assert check_runs.main([f'missing|{tmp_path / "nowhere.yaml"}']) == 2
    err = capsys.readouterr().err
    assert err.startswith('[check] run missing: configuration error:') and 'nowhere.yaml' in err
