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
# The fair comparison: tune every given law of a platform with the same budget, plants and constraints
# (parasync-tune on a Dask LocalCluster, or --scheduler), run the paper and the tuned gains of each law through
# the node graph (the bags are the evidence), and write one report.
#
#   scripts/fair_job.sh [--trials N] [--constraint KEY=VALUE] [--scheduler tcp://host:8786] TUNING.yaml LAW [LAW ...]
#   e.g. scripts/fair_job.sh config/tuning/tapmp.yaml apd_dc sc_dc
#        scripts/fair_job.sh config/tuning/par4.yaml pd spd spd_tde
#
# Leaves bags/fair-<date-time>/: tune_<law>/ (tuned.yaml, report.md, trials), <law>_{paper,tuned}/ (bag folders),
# report/ (parasync-analyze of every bag) and fair.md. Exit status: non-zero if a step failed (named).
set -euo pipefail
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST  # DDS discovery never leaves this machine (also in ros_env.sh)
root=$(cd "$(dirname "$0")/.." && pwd)
. "$root/scripts/jobs.sh"   # progress_start / progress_run / progress_done
usage() { echo "usage: $0 [--trials N] [--constraint KEY=VALUE] [--scheduler ADDRESS] TUNING.yaml LAW [LAW ...]" >&2
          exit 2; }
tune_args=()
while [ $# -gt 0 ]; do
  case $1 in
    --trials|--scheduler|--constraint) [ $# -ge 2 ] || usage; tune_args+=("$1" "$2"); shift 2 ;;
    -h|--help) sed -n "/^# The fair comparison/,/^set /{/^#/p}" "$0"; exit 0 ;;
    -*) echo "[fair] unknown option $1" >&2; usage ;;
    *) break ;;
  esac
done
[ $# -ge 2 ] || usage
tuning=$(realpath -- "$1"); shift
laws=("$@")
bash "$root/scripts/setup_venv.sh"
py="$root/.venv/bin/python"
for law in "${laws[@]}"; do                       # every law's description checked before any work
  "$root/.venv/bin/parasync-tune" "$tuning" --law "$law" "${tune_args[@]}" --check >/dev/null
done
run="$root/bags/fair-$(date +%Y%m%d-%H%M%S)"
mkdir -p "$run"
bags=()
graph() {   # one graph run; a cabinet stop (exit 4) is a result, kept in the report; any other failure ends the job
  local bag=$1 status=0; shift
  bash "$root/scripts/run_experiment.sh" --no-analysis --bag "$bag" "$@" || status=$?
  [ $status -eq 0 ] || [ $status -eq 4 ] || { echo "[fair] graph run $bag failed (exit $status)" >&2; exit $status; }
  bags+=("$bag")
}
progress_start ${#laws[@]}                          # one step per law: its tuning and its graph runs
for law in "${laws[@]}"; do
  progress_run; echo "=== tune $law$progress_label ==="
  status=0
  "$root/.venv/bin/parasync-tune" "$tuning" --law "$law" -o "$run/tune_$law" "${tune_args[@]}" || status=$?
  [ $status -eq 0 ] || [ $status -eq 3 ] || { echo "[fair] tuning $law failed (exit $status)" >&2; exit $status; }
  mapfile -t files < <("$py" -m parasync_tune.fair files "$tuning" "$law" "$run/$law.yaml")
  echo "=== graph runs of $law: paper gains, tuned gains ==="
  graph "$run/${law}_paper" "${files[@]}"
  if [ -f "$run/tune_$law/tuned.yaml" ]; then           # exit 3: no candidate met the constraints
    graph "$run/${law}_tuned" "${files[@]}" "$run/tune_$law/tuned.yaml"
  fi
  progress_done
done
"$root/.venv/bin/parasync-analyze" "${bags[@]}" -o "$run/report"
"$py" -m parasync_tune.fair report "$run" "${laws[@]}"
echo "fair comparison done: $run"
