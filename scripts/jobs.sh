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
# Sourced by the job scripts: run experiments up to $jobs at a time and report each one's end.
#
#   . scripts/jobs.sh; jobs=2          (the job scripts take --jobs N; default: the CPUs this process may use)
#   job NAME LOG CMD ...               start CMD (its output to LOG when several run at once)
#   jobs_wait                          wait for all; non-zero when any failed (each failure is named;
#                                      a run ending with status 4, cabinet stopped, is a result, not a failure)
#   progress_start N                   N runs follow: each start says "run i of N", each end how many are done,
#                                      the elapsed time and the estimated finish (job does both itself;
#   progress_run / progress_done       a script running its steps without job calls these around each)
#
# Lock-step runs give the same numbers bit for bit however many run at once (nothing in the loop reads a clock);
# only their wall time changes. With more than one at a time nothing is pinned (the job scripts add an overlay
# graph.cpu_affinity: none, recorded in each bag's run_info): pinning every lock-step process to the first CPU
# would make them take turns on it.
jobs_default() { "$root/.venv/bin/python" -c 'import os; print(len(os.sched_getaffinity(0)))'; }
declare -A _job_names=()
_jobs_failed=() _jobs_stopped=()
_progress_total=0 _progress_started=0 _progress_done=0 _progress_t0=$SECONDS

_duration() { # _duration S: "1 h 2 min", "3 min 4 s" or "5 s"
  local s=$1
  if [ "$s" -ge 3600 ]; then echo "$((s / 3600)) h $((s % 3600 / 60)) min"
  elif [ "$s" -ge 60 ]; then echo "$((s / 60)) min $((s % 60)) s"
  else echo "$s s"; fi
}

progress_start() { _progress_total=$1 _progress_started=0 _progress_done=0 _progress_t0=$SECONDS; }

progress_run() { # a run starts: progress_label becomes " (run i of N)" (empty when no total was given)
  _progress_started=$((_progress_started + 1)) progress_label=""
  [ "$_progress_total" -gt 0 ] && progress_label=" (run $_progress_started of $_progress_total)"
  return 0
}

progress_done() { # one run ended: how many are done, elapsed, and the finish estimated from the mean so far
  [ "$_progress_total" -gt 0 ] || return 0
  _progress_done=$((_progress_done + 1))
  local elapsed=$((SECONDS - _progress_t0)) left=$((_progress_total - _progress_done)) eta now
  eta=$((elapsed * left / _progress_done)) && printf -v now '%(%s)T' -1
  printf '[progress] %d of %d done, %s elapsed' "$_progress_done" "$_progress_total" "$(_duration $elapsed)"
  if [ $left -gt 0 ]; then
    printf ', estimated finish %(%H:%M:%S)T (in %s)\n' "$((now + eta))" "$(_duration $eta)"
  else
    printf '\n'
  fi
}

_job_end() { # _job_end NAME STATUS: record how a run ended (4: complete, the cabinet stopped the amplifiers)
  case $2 in
    0) [ "$jobs" -gt 1 ] && echo "=== $1 done ===" ;;
    4) _jobs_stopped+=("$1"); echo "=== $1 done: the cabinet disabled the amplifiers (see its report) ===" ;;
    *) _jobs_failed+=("$1 (status $2)"); echo "=== $1 FAILED (status $2) ===" >&2 ;;
  esac
  progress_done
}

_job_reap() { # wait for one job, record its end
  local pid="" rc=0
  wait -n -p pid || rc=$?
  if [ -z "${pid:-}" ]; then   # wait -n named none (bash had collected the job already): take the first one gone
    for pid in "${!_job_names[@]}"; do kill -0 "$pid" 2>/dev/null || break; done
    rc=0; wait "$pid" || rc=$?
  fi
  local name=${_job_names[$pid]}
  unset "_job_names[$pid]"
  _job_end "$name" $rc
}

job() { # job NAME LOG CMD...
  local name=$1 log=$2 rc=0; shift 2
  if [ "$jobs" -le 1 ]; then    # in the foreground: Ctrl-C reaches it as in a terminal
    progress_run; echo "=== $name$progress_label ==="
    "$@" || rc=$?
    _job_end "$name" $rc
    return 0
  fi
  while [ ${#_job_names[@]} -ge "$jobs" ]; do _job_reap; done
  progress_run; echo "=== $name started$progress_label ==="
  set -m                        # its own process group, SIGINT not ignored: the trap below forwards Ctrl-C
  "$@" >"$log" 2>&1 &
  set +m
  _job_names[$!]=$name
  trap '_jobs_interrupt' INT TERM
}

_jobs_interrupt() { # Ctrl-C: every running experiment stops its nodes and keeps its bag (run_experiment.sh)
  echo "[job] interrupted: stopping ${#_job_names[@]} running experiment(s)" >&2
  for pid in "${!_job_names[@]}"; do kill -INT "$pid" 2>/dev/null; done
  while [ ${#_job_names[@]} -gt 0 ]; do _job_reap; done
  exit 130
}

jobs_wait() { # 0 when every run completed (those whose cabinet stopped the amplifiers are named: a result)
  while [ ${#_job_names[@]} -gt 0 ]; do _job_reap; done
  [ ${#_jobs_stopped[@]} -eq 0 ] || echo "[job] the cabinet disabled the amplifiers in: ${_jobs_stopped[*]}"
  if [ ${#_jobs_failed[@]} -gt 0 ]; then
    printf '[job] failed: %s\n' "${_jobs_failed[@]}" >&2
    return 1
  fi
}

jobs_overlay() { # jobs_overlay DIR: the overlay a run gets when several run at once (echoes its path, or nothing)
  [ "$jobs" -gt 1 ] || return 0
  printf '/**:\n  ros__parameters:\n    graph: {cpu_affinity: none}   # %s runs at a time (scripts/jobs.sh)\n' \
    "$jobs" > "$1/parallel.yaml"
  echo "$1/parallel.yaml"
}
