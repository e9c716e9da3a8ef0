"""rclpy glue shared by the ParaSync nodes (the numerics live in parasync_core)."""
