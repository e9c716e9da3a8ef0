#!/usr/bin/env bash
# The Par4 job (001): set up the venv (idempotent), run the three case studies with PD, SPD and SPD–TDE through
# the node graph (40 s at 200 Hz each, the paper's runs), and write one report in the layout of Tables 3–8 and
# Figures 7–14 with a health table (divergence, saturation, cabinet trips).
#
#   scripts/par4_job.sh [CONFIG.yaml ...]     extra configs are appended to every run (e.g. a shorter duration)
#
# Leaves bags/par4-<date-time>/{case1,case2,case3}_{pd,spd,spd_tde}.mcap and bags/par4-<date-time>/report/.
set -euo pipefail
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST  # DDS discovery never leaves this machine (also in ros_env.sh)
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/setup_venv.sh"
run="$root/bags/par4-$(date +%Y%m%d-%H%M%S)"
mkdir -p "$run"
bags=()
for case in case1 case2 case3; do
  for law in pd spd spd_tde; do
    echo "=== $case $law ==="
    "$root/scripts/run_experiment.sh" --no-analysis --bag "$run/${case}_$law.mcap" \
      "$root/config/par4_sim.yaml" "$root/config/par4/$case.yaml" "$root/config/laws/$law.yaml" "$@"
    bags+=("$run/${case}_$law.mcap")
  done
done
echo "=== report ==="
"$root/.venv/bin/parasync-analyze" "${bags[@]}" -o "$run/report"
echo "par4 job done: bags and report in $run"
