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
# Create (or refresh) the project venv at .venv from the project's own requirement files and install the
# ParaSync packages into it. Idempotent: requirements are reinstalled only when the files change; the local
# packages are reinstalled every time (pure Python, a few seconds) so the venv always matches the work tree.
set -euo pipefail
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST  # DDS discovery never leaves this machine (also in ros_env.sh)
root=$(cd "$(dirname "$0")/.." && pwd)
venv=${PARASYNC_VENV:-$root/.venv}
py=${PYTHON:-python3}

if [ ! -x "$venv/bin/python" ]; then
  echo "[setup] creating venv $venv"
  "$py" -m venv "$venv"
  "$venv/bin/python" -m pip install -q --upgrade pip
fi
stamp="$venv/.parasync-requirements.sha"
want=$(cat "$root/requirements.txt" "$root/requirements-ros.txt" | sha256sum | cut -d' ' -f1)
if [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  echo "[setup] installing requirements into $venv"
  log=$(mktemp)
  if ! "$venv/bin/python" -m pip install -q -r "$root/requirements.txt" -r "$root/requirements-ros.txt" >"$log" 2>&1; then
    grep -v 'is ignored: it is neither a file nor a directory' "$log"; rm -f "$log"
    echo "[setup] installing the requirements failed" >&2; exit 1
  fi
  rm -f "$log"
  "$venv/bin/python" -c "import numpy, yaml, mcap, rosbags, rclpy" # fail loudly if the install did not take
  echo "$want" > "$stamp"
fi
# Installed from a fresh copy of each package (its sources, no build products): an in-tree build would leave
# build/lib behind, and its copy of a module deleted since would be installed again with every later build.
# Skipped when neither the copies nor the requirements changed since the last install (a stamp in the venv).
stage=$(mktemp -d)
trap 'rm -rf "$stage"' EXIT
pkgs=()
for p in parasync_core parasync_ros parasync_plant parasync_control parasync_traj parasync_record parasync_tune; do
  [ -f "$root/src/$p/setup.py" ] || continue
  (cd "$root/src/$p" && tar -h --exclude=build --exclude='*.egg-info' --exclude=__pycache__ -cf - .) |
    (mkdir -p "$stage/$p" && tar -C "$stage/$p" -xf -)
  pkgs+=("$stage/$p")
done
pstamp="$venv/.parasync-packages.sha"
have=$( (echo "$want"; cd "$stage" && find . -type f -print0 | LC_ALL=C sort -z | xargs -0 sha256sum) |
        sha256sum | cut -d' ' -f1)
if [ ${#pkgs[@]} -gt 0 ] && [ "$(cat "$pstamp" 2>/dev/null)" != "$have" ]; then
  rm -f "$pstamp"
  echo "[setup] installing ${#pkgs[@]} ParaSync packages"
  log=$(mktemp)
  if ! "$venv/bin/python" -m pip install -q --no-deps --force-reinstall --no-build-isolation "${pkgs[@]}" >"$log" 2>&1; then
    cat "$log"; rm -f "$log"; echo "[setup] installing the ParaSync packages failed" >&2; exit 1
  fi
  rm -f "$log"
  # Compile the kernels of the default experiments now (numba caches them next to the installed modules, and the
  # cache survives a reinstall), so that no node compiles during the graph's start-up.
  "$venv/bin/python" -m parasync_core.precompile "$root/config/tapmp_sim.yaml:apd_dc,sc_dc" \
    "$root/config/par4_sim.yaml:pd,spd,spd_tde"
  echo "$have" > "$pstamp"
fi
