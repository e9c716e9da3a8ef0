#!/usr/bin/env bash
# Every controller on both platforms: every law of the registry (parasync_core.control.laws) on the TAPMP
# (its default experiment) and on the Par4 (case studies 1–3), one bag per cell, then the comparison matrix.
#
#   scripts/matrix_job.sh [--in-process] [CONFIG.yaml ...]
#
# Cells are recorded through the node graph (24 runs of the full length: ≈ 20 min here); --in-process runs the
# in-process runner and writes the same bags (parasync-sim --bag; bit-for-bit the graph's numbers, ≈ 5 min).
# Extra configs are appended to every run (e.g. a /** duration overlay). Leaves bags/matrix-<date-time>/ with
# <platform>_<case>_<law>.mcap and matrix/ (matrix.md, matrix.json, matrix.csv).
set -euo pipefail
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST  # DDS discovery never leaves this machine (also in ros_env.sh)
root=$(cd "$(dirname "$0")/.." && pwd)
inprocess=0
if [ "${1:-}" = "--in-process" ]; then inprocess=1; shift; fi
bash "$root/scripts/setup_venv.sh"
run="$root/bags/matrix-$(date +%Y%m%d-%H%M%S)"
mkdir -p "$run"
bags=()
cell() { # cell NAME CONFIG...
  local name=$1; shift
  echo "=== $name ==="
  if [ $inprocess -eq 1 ]; then
    "$root/.venv/bin/parasync-sim" --engine numba "$@" --bag "$run/$name.mcap" >/dev/null
  else
    "$root/scripts/run_experiment.sh" --no-analysis --bag "$run/$name.mcap" "$@"
  fi
  bags+=("$run/$name.mcap")
}
laws=$("$root/.venv/bin/python" -c "from parasync_core.control.laws import LAWS; print(*LAWS)")   # every registered law
for law in $laws; do
  cell "tapmp_default_$law" "$root/config/tapmp_sim.yaml" "$root/config/laws/$law.yaml" "$@"
done
for case in case1 case2 case3; do
  for law in $laws; do
    cell "par4_${case}_$law" "$root/config/par4_sim.yaml" "$root/config/par4/$case.yaml" "$root/config/laws/$law.yaml" "$@"
  done
done
echo "=== matrix ==="
"$root/.venv/bin/python" -m parasync_record.matrix "${bags[@]}" -o "$run/matrix"
echo "matrix job done: bags and matrix in $run"
