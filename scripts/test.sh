#!/usr/bin/env bash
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
#
# Set up the venv (idempotent) and run the whole test suite: the README's test command and what CI runs.
set -euo pipefail
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST  # DDS discovery never leaves this machine (also in ros_env.sh)
root=$(cd "$(dirname "$0")/.." && pwd)
. "$root/scripts/ros_env.sh"
bash "$root/scripts/setup_venv.sh"
cd "$root"
exec "$root/.venv/bin/python" -m pytest -q "$@"
