"""ParaSync numerical core: no ROS.

Everything here works in SI units (m, rad, kg, N, N·m, s). The per-tick equations are kernels
(:mod:`parasync_core.kernels`) that CPython runs and numba compiles with the same numbers; the rclpy nodes of
ParaSync are thin adapters around the same kernels the in-process runner (:mod:`parasync_core.sim.runner`)
runs, so both paths give the same numbers for the same configuration. ``import parasync_core`` loads no numba.
"""
__version__ = '0.1.0'
