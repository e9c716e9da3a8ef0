#!/usr/bin/env bash
# Set up the venv (idempotent) and run the whole test suite: the README's test command and what CI runs.
set -euo pipefail
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST  # DDS discovery never leaves this machine (also in ros_env.sh)
root=$(cd "$(dirname "$0")/.." && pwd)
. "$root/scripts/ros_env.sh"
bash "$root/scripts/setup_venv.sh"
cd "$root"
exec "$root/.venv/bin/python" -m pytest -q "$@"
