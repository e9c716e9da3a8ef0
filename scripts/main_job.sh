#!/usr/bin/env bash
# The main job: set up the venv (idempotent), run the default TAPMP experiment (000 Section 5.2: circle + sine,
# 10 kHz lock-step) through the node graph once with APD–DC and once with SC–DC, and write one comparison report.
#
#   scripts/main_job.sh [CONFIG.yaml ...]     extra configs are appended to config/tapmp_sim.yaml
#
# Leaves bags/<date-time>/{apd_dc,sc_dc}.mcap and bags/<date-time>/report/ (report.md, summary.json/csv, figures).
set -euo pipefail
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST  # DDS discovery never leaves this machine (also in ros_env.sh)
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/setup_venv.sh"
run="$root/bags/$(date +%Y%m%d-%H%M%S)"
mkdir -p "$run"
for law in apd_dc sc_dc; do
  echo "=== $law ==="
  "$root/scripts/run_experiment.sh" --no-analysis --bag "$run/$law.mcap" \
    "$root/config/tapmp_sim.yaml" "$root/config/laws/$law.yaml" "$@"
done
echo "=== report ==="
"$root/.venv/bin/parasync-analyze" "$run/apd_dc.mcap" "$run/sc_dc.mcap" -o "$run/report"
echo "main job done: bags and report in $run"
