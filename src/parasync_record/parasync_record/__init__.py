"""ParaSync recording: rosbag2-compatible MCAP bags (ROS-free I/O modules) and the rclpy recorder node."""
