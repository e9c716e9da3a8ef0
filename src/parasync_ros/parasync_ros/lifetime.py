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

"""A node never outlives the process that started it.

When a run script is killed outright (SIGKILL: it cannot stop its children), the nodes it started would run on,
orphaned, holding their DDS domain and bag. :func:`stop_with_parent` asks the Linux kernel to send the node
SIGINT when its parent dies (``prctl(PR_SET_PDEATHSIG)``), so it stops as after Ctrl-C: the loop ends, the
recorder closes its bag. Elsewhere (or if the call is unavailable) it does nothing.
"""
from __future__ import annotations

import ctypes
import os
import signal
import sys

PR_SET_PDEATHSIG = 1


def stop_with_parent(sig: int = signal.SIGINT) -> bool:
    """Have ``sig`` delivered to this process when its parent dies; True if the kernel accepted it."""
    if not sys.platform.startswith('linux'):
        return False
    parent = os.getppid()
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(PR_SET_PDEATHSIG, int(sig), 0, 0, 0) != 0:
            return False
    except (OSError, AttributeError):
        return False
    if os.getppid() != parent:          # the parent died before the request took effect
        os.kill(os.getpid(), sig)
    return True
