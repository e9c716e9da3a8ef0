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
# Sourced by every ParaSync script: the network rule and a DDS domain of this run's own.
# DDS discovery never leaves this machine, and a run claims a domain id no other ParaSync run on this machine
# holds (an atomic mkdir under /tmp), so parallel experiments cannot cross-talk. Released on exit by the caller.
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
unset ROS_STATIC_PEERS
# Fast DDS writer defaults (a 50 ms heartbeat: see the file); a caller's own profile file wins
export FASTRTPS_DEFAULT_PROFILES_FILE=${FASTRTPS_DEFAULT_PROFILES_FILE:-$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/config/fastdds.xml}
parasync_claim_domain() {  # claims live in ${PARASYNC_DOMAIN_ROOT:-/tmp}/parasync-domain-<id> (tests/domains.py too)
  local id root_lock=${PARASYNC_DOMAIN_ROOT:-/tmp}
  if [ -n "${PARASYNC_DOMAIN_ID:-}" ]; then export ROS_DOMAIN_ID=$PARASYNC_DOMAIN_ID; return; fi
  for _ in $(seq 200); do
    id=$(( 1 + RANDOM % 100 ))
    if mkdir "$root_lock/parasync-domain-$id" 2>/dev/null; then
      echo $$ > "$root_lock/parasync-domain-$id/pid"
      export ROS_DOMAIN_ID=$id PARASYNC_DOMAIN_LOCK=$root_lock/parasync-domain-$id
      return
    fi
    # a stale claim (its process is gone) is removed by renaming it first: of two runs seeing it stale at once
    # only one rename succeeds, and the mkdir above decides again who gets the domain
    if ! kill -0 "$(cat "$root_lock/parasync-domain-$id/pid" 2>/dev/null || echo 0)" 2>/dev/null &&
       mv -T "$root_lock/parasync-domain-$id" "$root_lock/parasync-domain-$id.stale.$$" 2>/dev/null; then
      rm -rf "$root_lock/parasync-domain-$id.stale.$$"
    fi
  done
  echo "no free ROS_DOMAIN_ID found" >&2; return 1
}
parasync_release_domain() { [ -n "${PARASYNC_DOMAIN_LOCK:-}" ] && rm -rf "$PARASYNC_DOMAIN_LOCK"; true; }
