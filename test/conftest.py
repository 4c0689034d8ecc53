"""Shared pytest setup: keep ROS 2 / DDS traffic on loopback before rclpy is imported.

Nothing here imports the model. rclpy is imported lazily, inside the fixture.
"""

import os
import sys
import tempfile
import warnings

import pytest

# DDS must never leave the machine: force loopback discovery whatever the caller set.
if os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE") != "LOCALHOST":
    if "ROS_AUTOMATIC_DISCOVERY_RANGE" in os.environ:
        warnings.warn(
            "ROS_AUTOMATIC_DISCOVERY_RANGE="
            f"{os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE']!r} overridden to LOCALHOST",
            stacklevel=1,
        )
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
# Static peers or a custom Fast DDS profile could point traffic elsewhere.
for _var in ("ROS_STATIC_PEERS", "FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE"):
    os.environ.pop(_var, None)
os.environ.setdefault("ROS_DOMAIN_ID", "42")
# ament_index_python needs the prefix the ros-jazzy-* wheels install into (the venv).
os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)
# Keep rcl's log files out of ~/.ros.
os.environ.setdefault("ROS_LOG_DIR", os.path.join(tempfile.gettempdir(), "drillriser_ros_log"))


@pytest.fixture
def make_ros_context():
    """Factory of private, initialised rclpy Contexts on a given domain, all shut down after
    the test: ``context = make_ros_context(domain_id)``."""
    import rclpy
    from rclpy.context import Context

    made = []

    def make(domain_id: int):
        context = Context()
        rclpy.init(context=context, domain_id=int(domain_id))
        made.append(context)
        return context

    try:
        yield make
    finally:
        for context in made:
            if context.ok():
                rclpy.shutdown(context=context)


@pytest.fixture
def ros_context(make_ros_context):
    """A private, initialised rclpy Context on ROS_DOMAIN_ID, shut down after the test."""
    return make_ros_context(int(os.environ["ROS_DOMAIN_ID"]))
