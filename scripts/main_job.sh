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
# The main job: set up the venv (idempotent), run the default TAPMP experiment (000 Section 5.2: circle + sine,
# 10 kHz lock-step) through the node graph once with APD–DC and once with SC–DC, and write one comparison report.
#
#   scripts/main_job.sh [--jobs N] [CONFIG.yaml ...]   extra configs are appended to config/tapmp_sim.yaml;
#                                                      N runs at a time (default: one per usable CPU)
#
# Leaves bags/<date-time>/{apd_dc,sc_dc}/ (rosbag2 bag folders) and bags/<date-time>/report/ (report.md,
# summary.json/csv, figures).
set -euo pipefail
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST  # DDS discovery never leaves this machine (also in ros_env.sh)
root=$(cd "$(dirname "$0")/.." && pwd)
. "$root/scripts/jobs.sh"
jobs=""
if [ "${1:-}" = "--jobs" ]; then jobs=$2; shift 2; fi
bash "$root/scripts/setup_venv.sh"
jobs=${jobs:-$(jobs_default)}
run="$root/bags/$(date +%Y%m%d-%H%M%S)"
mkdir -p "$run"
extra=("$@")
overlay=$(jobs_overlay "$run")
[ -n "$overlay" ] && extra+=("$overlay")
sep() { local IFS='|'; echo "$*"; }
"$root/.venv/bin/python" -m parasync_record.check_runs \
  "$(sep apd_dc "$root/config/tapmp_sim.yaml" "$root/config/laws/apd_dc.yaml" "${extra[@]}")" \
  "$(sep sc_dc "$root/config/tapmp_sim.yaml" "$root/config/laws/sc_dc.yaml" "${extra[@]}")"
progress_start 2
for law in apd_dc sc_dc; do
  job "$law" "$run/$law.log" "$root/scripts/run_experiment.sh" --no-analysis --bag "$run/$law" \
    "$root/config/tapmp_sim.yaml" "$root/config/laws/$law.yaml" "${extra[@]}"
done
jobs_wait
echo "=== report ==="
"$root/.venv/bin/parasync-analyze" "$run/apd_dc" "$run/sc_dc" -o "$run/report"
echo "main job done: bags and report in $run"
