"""ParaSync numerical core: plain numpy, no ROS.

Everything here works in SI units (m, rad, kg, N, N·m, s). The rclpy nodes of ParaSync are thin adapters
around these functions and classes; the in-process runner (:mod:`parasync_core.runner`) uses the very same
objects, so both paths give the same numbers for the same configuration.
"""
__version__ = '0.1.0'
