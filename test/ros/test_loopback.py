"""The ROS 2 install works: a PointStamped goes through DDS on loopback in one process."""

import os
import time

import pytest

pytestmark = pytest.mark.ros


def test_discovery_is_pinned_to_loopback():
    """Discovery on this host (LOCALHOST) and the loopback-only profile selected
    (test/conftest.py); test/ros/test_dds_sockets.py shows where the sockets end up."""
    from drillriser_ros.ros.dds_profile import LOOPBACK_PROFILE, PROFILE_VARIABLES

    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    for var in PROFILE_VARIABLES:
        assert os.environ[var] == str(LOOPBACK_PROFILE)
    assert "ROS_STATIC_PEERS" not in os.environ
    assert 0 <= int(os.environ["ROS_DOMAIN_ID"]) <= 101


def test_point_stamped_round_trip_on_loopback(ros_context):
    import rclpy
    from geometry_msgs.msg import PointStamped
    from rclpy.executors import SingleThreadedExecutor

    assert ros_context.get_domain_id() == int(os.environ["ROS_DOMAIN_ID"])
    node = rclpy.create_node("drillriser_loopback_test", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    received = []
    try:
        node.create_subscription(PointStamped, "drillriser_test/point", received.append, 10)
        pub = node.create_publisher(PointStamped, "drillriser_test/point", 10)

        msg = PointStamped()
        msg.header.frame_id = "riser_top"
        msg.header.stamp = node.get_clock().now().to_msg()
        msg.point.x, msg.point.y, msg.point.z = 1.0, -2.5, -2000.0

        deadline = time.monotonic() + 20.0
        while not received and time.monotonic() < deadline:
            pub.publish(msg)
            executor.spin_once(timeout_sec=0.05)
    finally:
        executor.shutdown()
        node.destroy_node()

    assert received, "no PointStamped received on loopback within 20 s"
    got = received[0]
    assert got.header.frame_id == "riser_top"
    assert (got.point.x, got.point.y, got.point.z) == (1.0, -2.5, -2000.0)


def test_serialize_message_round_trip():
    from geometry_msgs.msg import PointStamped
    from rclpy.serialization import deserialize_message, serialize_message

    msg = PointStamped()
    msg.header.frame_id = "riser_top"
    msg.point.z = -2000.0
    data = serialize_message(msg)
    assert isinstance(data, bytes) and len(data) > 0
    assert deserialize_message(data, PointStamped) == msg


def test_package_visible_in_ament_index():
    from ament_index_python.packages import get_package_share_directory

    share = get_package_share_directory("drillriser_ros")
    assert os.path.isfile(os.path.join(share, "package.xml"))
    geometry_share = get_package_share_directory("geometry_msgs")
    assert os.path.isfile(os.path.join(geometry_share, "msg", "PointStamped.msg"))
