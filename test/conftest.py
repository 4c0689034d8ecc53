"""Shared pytest setup: keep ROS 2 / DDS traffic on loopback before rclpy is imported.

Nothing here imports the model (drillriser_ros.ros.dds_profile is stdlib only). rclpy is
imported lazily, inside the fixture.
"""

import os
import sys
import tempfile
import warnings

import pytest

# DDS must never leave the machine: ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST always, and the
# shipped loopback-only Fast DDS profile (config/dds/loopback_only.xml) is selected whatever
# the caller set (a user's profile or static peers are dropped; see docs/deployment.md).
from drillriser_ros.ros.dds_profile import loopback_environment  # noqa: E402 - stdlib only

_caller_range = os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE")
_range = loopback_environment(os.environ)
if _caller_range not in (None, "LOCALHOST"):
    warnings.warn(f"ROS_AUTOMATIC_DISCOVERY_RANGE={_caller_range!r} overridden to {_range}",
                  stacklevel=1)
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
