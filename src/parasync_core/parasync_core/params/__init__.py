"""Parameters declared as data and the reader that validates ROS 2 parameter files against them."""
