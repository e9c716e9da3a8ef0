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
# The Par4 job (001): set up the venv (idempotent), run the three case studies with PD, SPD and SPD–TDE through
# the node graph (40 s at 200 Hz each, the paper's runs), and write one report in the layout of Tables 3–8 and
# Figures 7–14 with a health table (divergence, saturation, cabinet trips).
#
#   scripts/par4_job.sh [--jobs N] [CONFIG.yaml ...]   extra configs are appended to every run (e.g. a shorter
#                                                      duration); N runs at a time (default: one per usable CPU)
#
# Leaves bags/par4-<date-time>/{case1,case2,case3}_{pd,spd,spd_tde}/ (bag folders, + .logs) and
# bags/par4-<date-time>/report/.
# Every run's configuration is validated before the first starts.
set -euo pipefail
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST  # DDS discovery never leaves this machine (also in ros_env.sh)
root=$(cd "$(dirname "$0")/.." && pwd)
. "$root/scripts/jobs.sh"
jobs=""
if [ "${1:-}" = "--jobs" ]; then jobs=$2; shift 2; fi
bash "$root/scripts/setup_venv.sh"
jobs=${jobs:-$(jobs_default)}
run="$root/bags/par4-$(date +%Y%m%d-%H%M%S)"
mkdir -p "$run"
extra=("$@")
overlay=$(jobs_overlay "$run")
[ -n "$overlay" ] && extra+=("$overlay")
runs=() bags=()
sep() { local IFS='|'; echo "$*"; }
for case in case1 case2 case3; do
  for law in pd spd spd_tde; do
    runs+=("$(sep "${case}_$law" "$root/config/par4_sim.yaml" "$root/config/par4/$case.yaml" \
                  "$root/config/laws/$law.yaml" "${extra[@]}")")
  done
done
"$root/.venv/bin/python" -m parasync_record.check_runs "${runs[@]}"
progress_start ${#runs[@]}
for r in "${runs[@]}"; do
  IFS='|' read -r -a f <<< "$r"
  job "${f[0]}" "$run/${f[0]}.log" "$root/scripts/run_experiment.sh" --no-analysis --bag "$run/${f[0]}" "${f[@]:1}"
  bags+=("$run/${f[0]}")
done
jobs_wait
echo "=== report ==="
"$root/.venv/bin/parasync-analyze" "${bags[@]}" -o "$run/report"
echo "par4 job done: bags and report in $run"
