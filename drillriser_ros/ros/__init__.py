"""ROS 2 layer of the twin: the live node, its feed, message conversions and diagnostics.

Importing this package does not import rclpy; :mod:`.node`, :mod:`.feed` and
:mod:`.conversions` do.
"""
