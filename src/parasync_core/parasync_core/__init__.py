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

"""ParaSync numerical core: no ROS.

Everything here works in SI units (m, rad, kg, N, N·m, s). The per-tick equations are kernels
(:mod:`parasync_core.kernels`) that CPython runs and numba compiles with the same numbers; the rclpy nodes of
ParaSync are thin adapters around the same kernels the in-process runner (:mod:`parasync_core.sim.runner`)
runs, so both paths give the same numbers for the same configuration. ``import parasync_core`` loads no numba.
"""
__version__ = '0.1.0'
