"""The ROS-facing part of avalon_common (these import rclpy and messages; core/ does not)."""
