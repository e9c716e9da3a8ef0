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
# Run one ParaSync experiment through the ROS 2 node graph and record it to MCAP.
#
#   scripts/run_experiment.sh [--bag DIR] [--namespace /NS] [--overwrite] [--no-analysis] [--keep-going] CONFIG.yaml ...
#
# --namespace puts every node of the cabinet below /NS (its topics, services and /clock: parasync_core/topics.py).
#
# Every node gets the same parameter files (later ones override earlier ones). Nodes are started with
# `ros2 run <pkg> <exe> --ros-args --params-file …` where a ros2 CLI exists, else with the console scripts of
# the project venv (graph.deployment: composed puts plant, controller and recorder in one cabinet_node process).
# The recorder starts first, the plant last (it waits for every peer's `ready`). When the
# plant finishes, the others stop by themselves; if any node dies, the rest are stopped, the partial bag is
# kept, and the script exits non-zero naming the node (--keep-going: the others run on, to rehearse how the
# cabinet reacts — watchdog, braking — and the script still exits non-zero). Ctrl-C stops every node cleanly.
# A run never overwrites: an existing bag (or its logs or report) is refused before anything starts, unless
# --overwrite asks to remove them first; a bag path another run is writing is refused while that run lives.
# Exit status: 0 completed with the amplifiers enabled throughout; 4 completed, but the cabinet disabled them
# (a trip or an e-stop; the first is printed); 5 completed, but the recorder could not write (disk full: the bag
# ends after its last complete chunk); 2 refused before anything started; 130 interrupted (SIGINT, SIGTERM,
# SIGHUP); any other: the status of the node that died.
# After the checks the script becomes `parasync-run` (parasync_record/supervisor.py, same pid): it starts and
# watches the nodes, honours SIGINT however the script was started, and cleans up after every kind of end.
set -euo pipefail
# A background job of a non-interactive shell starts with SIGINT ignored, and bash can neither trap nor reset a
# signal ignored on entry: so that SIGINT works during the checks too, the script starts itself again once with
# SIGINT at its default (coreutils env --default-signal; the supervisor it becomes handles it from then on).
if [ -z "${PARASYNC_SIGINT_RESET:-}" ] && [ "$(trap -p INT)" = "trap -- '' SIGINT" ] &&
   env --default-signal=INT true 2>/dev/null; then
  export PARASYNC_SIGINT_RESET=1
  exec env --default-signal=INT bash "$0" "$@"
fi
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST  # DDS discovery never leaves this machine (also in ros_env.sh)
root=$(cd "$(dirname "$0")/.." && pwd)
venv=${PARASYNC_VENV:-$root/.venv}
usage() {
  echo "usage: $0 [--bag DIR] [--namespace /NS] [--overwrite] [--no-analysis] [--keep-going] CONFIG.yaml ..." >&2
  exit 2
}

bag="" namespace="" overwrite=0 analysis=1 keep_going=0 configs=()
while [ $# -gt 0 ]; do
  case $1 in
    --bag) [ $# -ge 2 ] && [ -n "$2" ] || { echo "[run] --bag needs a path" >&2; usage; }; bag=$2; shift 2 ;;
    --namespace) [ $# -ge 2 ] || { echo "[run] --namespace needs a value" >&2; usage; }; namespace=$2; shift 2 ;;
    --overwrite) overwrite=1; shift ;;
    --no-analysis) analysis=0; shift ;;
    --keep-going) keep_going=1; shift ;;
    -h|--help) sed -n "/^# Run one ParaSync/,/^set /{/^#/p}" "$0"; exit 0 ;;
    -*) echo "[run] unknown option $1" >&2; usage ;;
    *) configs+=("$(realpath -m -- "$1")"); shift ;;
  esac
done
[ ${#configs[@]} -gt 0 ] || usage
[ -n "$bag" ] || bag="$root/bags/$(date +%Y%m%d-%H%M%S)/run"
bag=$(realpath -m -- "$bag"); bag=${bag%.mcap}   # the bag is a rosbag2 folder: <dir>/<name>/<name>_0.mcap
rundir=$(dirname "$bag"); name=$(basename "$bag")
logs="$rundir/$name.logs" report="$rundir/$name.report" rec_params="$rundir/$name.recorder.yaml"
lock="$rundir/.$name.lock"
. "$root/scripts/ros_env.sh"

# 1. Validate every configuration before starting any node, exactly as `parasync-sim --check` and the nodes do,
#    and read how to start the graph (graph.deployment, graph.cpu_affinity; README "Speed"); then the bag path.
deployment="" affinity="" servo_cpus="" other_cpus=""
read -r deployment affinity servo_cpus other_cpus < <(PARASYNC_NS=$namespace "$venv/bin/python" -c 'import os, sys
from parasync_core.params.reader import ConfigError, load_param_files
from parasync_core.topics import check_namespace
try:
    check_namespace(os.environ["PARASYNC_NS"])
except ValueError as exc:
    sys.exit(f"[run] --namespace: {exc}")
from parasync_record.recorder_params import check_run
from parasync_ros.graph import GraphOptions
try:
    cfg = check_run(sys.argv[1:])
    g = GraphOptions.read(load_param_files(sys.argv[1:])["plant"])
except (ConfigError, OSError) as exc:
    sys.exit(f"[run] configuration error: {exc}")
print(f"[run] {len(sys.argv) - 1} file(s) OK: {cfg.plant.platform.name}, law {cfg.controller.law.name}, "
      f"{cfg.plant.ticks} ticks", file=sys.stderr)
cpus = sorted(os.sched_getaffinity(0))
print(g.deployment, g.cpu_affinity, cpus[0], ",".join(map(str, cpus[1:])) or "-")' "${configs[@]}") || true
[ -n "$deployment" ] || { echo "[run] configuration refused, nothing started" >&2; exit 2; }
refuse() { echo "[run] $*; nothing started" >&2; exit 2; }
mkdir -p -- "$rundir" 2>/dev/null && [ -w "$rundir" ] || refuse "cannot write the bag's directory $rundir"
# a bag folder a run wrote holds its storage file and metadata.yaml only: nothing else is ever removed
run_bag() {
  [ -d "$1" ] && [ -z "$(find "$1" -mindepth 1 -maxdepth 1 ! -name metadata.yaml ! -name "${name}_0.mcap")" ]
}
room=$("$venv/bin/python" -c 'import sys
from parasync_record.outputs import OutputError, writable_below
try:
    writable_below(sys.argv[1], sys.argv[2], "--bag")
except OutputError as exc:
    print(exc)' "$rundir" "$bag") || room="cannot check the room for $bag"
[ -z "$room" ] || refuse "$room"
if ! mkdir -- "$lock" 2>/dev/null; then
  holder=$(cat "$lock/pid" 2>/dev/null) || holder=
  [ -n "$holder" ] || refuse "$bag is being claimed by another run (lock $lock)"
  if kill -0 "$holder" 2>/dev/null; then refuse "$bag is being written by another run (pid $holder)"; fi
  # the run that held it is gone: rename the stale lock away (atomic: one of two runs wins) and claim afresh
  if mv -T -- "$lock" "$lock.stale.$$" 2>/dev/null; then rm -rf -- "$lock.stale.$$"; fi
  mkdir -- "$lock" 2>/dev/null || refuse "$bag is being claimed by another run"
fi
echo $$ > "$lock/pid"
trap 'rm -rf -- "$lock"' EXIT
for f in "$bag" "$logs" "$report" "$rec_params"; do
  [ -e "$f" ] || continue
  [ $overwrite -eq 1 ] || refuse "$f exists (a run never overwrites; --overwrite removes the old run's bag, logs and report)"
  [ "$f" != "$bag" ] || run_bag "$f" || refuse "$f is not a run's bag folder (--overwrite removes only those)"
  rm -rf -- "$f"
done
[ "$affinity" = split ] || other_cpus=-   # split: the lock-step process(es) on one core, the rest elsewhere

parasync_claim_domain || exit 1
trap 'parasync_release_domain; rm -rf -- "$lock"' EXIT
printf 'recorder:\n  ros__parameters:\n    output: %s\n' "$bag" > "$rec_params"
mkdir -p -- "$logs"
cpus="any | any"; [ "$other_cpus" = - ] || cpus="$servo_cpus | $other_cpus"
echo "[run] domain $ROS_DOMAIN_ID, $deployment deployment, CPUs $cpus, bag $bag"

# 2. Start, supervise and end the run (the supervisor keeps this pid: the lock and the domain claim name it and
#    are released by it). It runs the analysis after a completed run unless --no-analysis.
args=(--bag "$bag" --logs "$logs" --rec-params "$rec_params" --lock "$lock" --deployment "$deployment"
      --servo-cpus "$servo_cpus" --other-cpus "$other_cpus" --namespace "$namespace")
[ $analysis -eq 1 ] && args+=(--report "$report")
[ $keep_going -eq 1 ] && args+=(--keep-going)
trap - EXIT
exec "$venv/bin/parasync-run" "${args[@]}" -- "${configs[@]}"
