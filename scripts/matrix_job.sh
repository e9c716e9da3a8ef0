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
# Every controller on both platforms: every law of the registry (parasync_core.control.laws) on the TAPMP
# (its default experiment) and on the Par4 (case studies 1–3), one bag per cell, then the comparison matrix.
#
#   scripts/matrix_job.sh [--in-process] [--jobs N] [CONFIG.yaml ...]
#
# Cells are recorded through the node graph (24 runs of the full length); --in-process runs the in-process runner
# and writes the same bags (parasync-sim --bag; bit-for-bit the graph's numbers). N cells at a time (default: one
# per usable CPU). Extra configs are appended to every run (e.g. a /** duration overlay). Every cell's
# configuration is validated before the first starts. Leaves bags/matrix-<date-time>/ with
# <platform>_<case>_<law>/ (bag folders, + .log) and matrix/ (matrix.md, matrix.json, matrix.csv).
set -euo pipefail
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST  # DDS discovery never leaves this machine (also in ros_env.sh)
root=$(cd "$(dirname "$0")/.." && pwd)
. "$root/scripts/jobs.sh"
inprocess=0 jobs=""
while [ $# -gt 0 ]; do
  case $1 in
    --in-process) inprocess=1; shift ;;
    --jobs) jobs=$2; shift 2 ;;
    *) break ;;
  esac
done
bash "$root/scripts/setup_venv.sh"
jobs=${jobs:-$(jobs_default)}
run="$root/bags/matrix-$(date +%Y%m%d-%H%M%S)"
mkdir -p "$run"
extra=("$@")
overlay=$([ $inprocess -eq 1 ] || jobs_overlay "$run")
[ -n "$overlay" ] && extra+=("$overlay")
sep() { local IFS='|'; echo "$*"; }
cells=() bags=()
laws=$("$root/.venv/bin/python" -c "from parasync_core.control.laws import LAWS; print(*LAWS)")   # every registered law
for law in $laws; do
  cells+=("$(sep "tapmp_default_$law" "$root/config/tapmp_sim.yaml" "$root/config/laws/$law.yaml" "${extra[@]}")")
done
for case in case1 case2 case3; do
  for law in $laws; do
    cells+=("$(sep "par4_${case}_$law" "$root/config/par4_sim.yaml" "$root/config/par4/$case.yaml" \
                   "$root/config/laws/$law.yaml" "${extra[@]}")")
  done
done
"$root/.venv/bin/python" -m parasync_record.check_runs "${cells[@]}"
progress_start ${#cells[@]}
for c in "${cells[@]}"; do
  IFS='|' read -r -a f <<< "$c"
  if [ $inprocess -eq 1 ]; then
    job "${f[0]}" "$run/${f[0]}.log" "$root/.venv/bin/parasync-sim" --engine numba "${f[@]:1}" --bag "$run/${f[0]}"
  else
    job "${f[0]}" "$run/${f[0]}.log" "$root/scripts/run_experiment.sh" --no-analysis --bag "$run/${f[0]}" \
      "${f[@]:1}"
  fi
  bags+=("$run/${f[0]}")
done
jobs_wait
echo "=== matrix ==="
"$root/.venv/bin/python" -m parasync_record.matrix "${bags[@]}" -o "$run/matrix"
echo "matrix job done: bags and matrix in $run"
