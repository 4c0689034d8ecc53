"""The rclpy layer: the live node, its hooks, QoS profiles, the demo feed, playback of
recordings onto live topics and the loopback DDS profile. Everything it runs is in
:mod:`drillriser_ros.monitors` and :mod:`drillriser_ros.messages`."""
