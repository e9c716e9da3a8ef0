#!/usr/bin/env bash
# Run one ParaSync experiment through the ROS 2 node graph and record it to MCAP.
#
#   scripts/run_experiment.sh [--bag PATH.mcap] [--overwrite] [--no-analysis] [--keep-going] CONFIG.yaml [...]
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
# (a trip or an e-stop; the first is printed); 2 refused before anything started; 130 interrupted; any other:
# the status of the node that died.
set -uo pipefail
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST  # DDS discovery never leaves this machine (also in ros_env.sh)
root=$(cd "$(dirname "$0")/.." && pwd)
venv=${PARASYNC_VENV:-$root/.venv}
usage() { echo "usage: $0 [--bag PATH.mcap] [--overwrite] [--no-analysis] [--keep-going] CONFIG.yaml ..." >&2; exit 2; }

bag="" overwrite=0 analysis=1 keep_going=0 configs=()
while [ $# -gt 0 ]; do
  case $1 in
    --bag) [ $# -ge 2 ] && [ -n "$2" ] || { echo "[run] --bag needs a path" >&2; usage; }; bag=$2; shift 2 ;;
    --overwrite) overwrite=1; shift ;;
    --no-analysis) analysis=0; shift ;;
    --keep-going) keep_going=1; shift ;;
    -h|--help) sed -n 2,16p "$0"; exit 0 ;;
    -*) echo "[run] unknown option $1" >&2; usage ;;
    *) configs+=("$(realpath -m -- "$1")"); shift ;;
  esac
done
[ ${#configs[@]} -gt 0 ] || usage
[ -n "$bag" ] || bag="$root/bags/$(date +%Y%m%d-%H%M%S)/run.mcap"
bag=$(realpath -m -- "$bag")
rundir=$(dirname "$bag"); name=$(basename "$bag" .mcap)
logs="$rundir/$name.logs" report="$rundir/$name.report" rec_params="$rundir/$name.recorder.yaml"
lock="$rundir/.$name.lock"
. "$root/scripts/ros_env.sh"

# 1. Validate every configuration before starting any node, exactly as `parasync-sim --check` and the nodes do,
#    and read how to start the graph (graph.deployment, graph.cpu_affinity; README "Speed"); then the bag path.
read -r deployment affinity servo_cpus other_cpus < <("$venv/bin/python" -c 'import os, sys
from parasync_core.params.reader import ConfigError, load_param_files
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
print(g.deployment, g.cpu_affinity, cpus[0], ",".join(map(str, cpus[1:])) or "-")' "${configs[@]}")
[ -n "${deployment:-}" ] || { echo "[run] configuration refused, nothing started" >&2; exit 2; }
refuse() { echo "[run] $*; nothing started" >&2; exit 2; }
mkdir -p -- "$rundir" 2>/dev/null && [ -w "$rundir" ] || refuse "cannot write the bag's directory $rundir"
[ -d "$bag" ] && refuse "--bag $bag is a directory"
if ! mkdir -- "$lock" 2>/dev/null; then
  holder=$(cat "$lock/pid" 2>/dev/null)
  [ -n "$holder" ] || refuse "$bag is being claimed by another run (lock $lock)"
  if kill -0 "$holder" 2>/dev/null; then refuse "$bag is being written by another run (pid $holder)"; fi
  # the run that held it is gone: rename the stale lock away (atomic: one of two runs wins) and claim afresh
  mv -T -- "$lock" "$lock.stale.$$" 2>/dev/null && rm -rf -- "$lock.stale.$$"
  mkdir -- "$lock" 2>/dev/null || refuse "$bag is being claimed by another run"
fi
echo $$ > "$lock/pid"
trap 'rm -rf -- "$lock"' EXIT
for f in "$bag" "$logs" "$report" "$rec_params"; do
  [ -e "$f" ] || continue
  [ $overwrite -eq 1 ] || refuse "$f exists (a run never overwrites; --overwrite removes the old run's bag, logs and report)"
  rm -rf -- "$f"
done
pin_servo=() pin_other=()
if [ "$affinity" = split ] && [ "$other_cpus" != - ]; then   # the lock-step pair on one core, the rest elsewhere
  pin_servo=(taskset -c "$servo_cpus") pin_other=(taskset -c "$other_cpus")
fi

parasync_claim_domain || exit 1
trap 'parasync_release_domain; rm -rf -- "$lock"' EXIT
params=(); for c in "${configs[@]}"; do params+=(--params-file "$c"); done
rec_params="$rundir/$name.recorder.yaml"
printf 'recorder:\n  ros__parameters:\n    output: %s\n' "$bag" > "$rec_params"

start() { # start servo|other PKG EXE LOG [extra ros args...]
  local role=$1 pkg=$2 exe=$3 log=$4; shift 4
  local pin=("${pin_other[@]}"); [ "$role" = servo ] && pin=("${pin_servo[@]}")
  if command -v ros2 >/dev/null 2>&1 && ros2 pkg prefix "$pkg" >/dev/null 2>&1; then
    "${pin[@]}" ros2 run "$pkg" "$exe" --ros-args "${params[@]}" "$@" >"$log" 2>&1 &
  else
    "${pin[@]}" "$venv/bin/$exe" --ros-args "${params[@]}" "$@" >"$log" 2>&1 &
  fi
  pids[$exe]=$!
}
declare -A pids
mkdir -p "$logs"
export ROS_LOG_DIR="$logs/ros"           # rcl's own log files belong to the run too, not to ~/.ros/log
echo "[run] domain $ROS_DOMAIN_ID, $deployment deployment, CPUs ${pin_servo[*]:-any} | ${pin_other[*]:-any}, bag $bag"
if [ "$deployment" = composed ]; then   # plant + controller + recorder in one process, one loop
  start other parasync_traj trajectory_node "$logs/trajectory.log"
  start servo parasync_plant cabinet_node "$logs/cabinet.log" --params-file "$rec_params"
  for n in plant controller recorder; do ln -s cabinet.log "$logs/$n.log"; done
else
  start other parasync_record recorder_node "$logs/recorder.log" --params-file "$rec_params"
  start other parasync_traj trajectory_node "$logs/trajectory.log"
  start servo parasync_control controller_node "$logs/controller.log"
  start servo parasync_plant plant_node "$logs/plant.log"
fi

stop_all() { for n in "${!pids[@]}"; do kill -INT "${pids[$n]}" 2>/dev/null; done; }
interrupted=0
trap 'interrupted=1; echo "[run] interrupted: stopping every node (the bag is kept)"; stop_all' INT TERM

# 3. Supervise: show the plant's progress; the first node to die with an error stops the run.
tail --pid=$$ -n +1 -F "$logs/plant.log" 2>/dev/null | grep --line-buffered -E 'tick|complete|error' &
tailer=$!
status=0 failed=""
while [ ${#pids[@]} -gt 0 ]; do
  for n in "${!pids[@]}"; do
    if ! kill -0 "${pids[$n]}" 2>/dev/null; then
      wait "${pids[$n]}"; rc=$?
      unset "pids[$n]"
      if [ $rc -ne 0 ] && [ $interrupted -eq 0 ] && [ -z "$failed" ]; then
        failed=$n status=$rc
        if [ $keep_going -eq 1 ]; then
          echo "[run] $n exited with status $rc — the other nodes run on (--keep-going)" >&2
        else
          echo "[run] $n exited with status $rc — stopping the other nodes; last lines of its log:" >&2
          tail -n 5 "$logs/${n%_node}.log" >&2
          stop_all
        fi
      fi
    fi
  done
  sleep 0.2
done
kill $tailer 2>/dev/null; wait $tailer 2>/dev/null
[ $interrupted -eq 1 ] && status=130
echo "[run] bag: $bag"
if [ $status -ne 0 ]; then
  [ -n "$failed" ] && echo "[run] FAILED: $failed died (status $status); partial bag kept, logs in $logs" >&2
  exit $status
fi
"$venv/bin/python" -m parasync_record.outcome "$bag" || status=$?   # 4: the cabinet stopped the amplifiers
if [ $analysis -eq 1 ]; then
  "$venv/bin/parasync-analyze" "$bag" -o "$report" || exit $?
fi
exit $status
