"""Engine data to and from standard ROS 2 messages (common_interfaces): pure conversions and
the drafts a recorder encodes, shared by the node and the replay. Imports message packages,
never rclpy."""
