"""End to end: the live node records every input and output topic through the MCAP sink,
and the recording replays through the twin with the case stored in it."""

import os
import time
from pathlib import Path

import pytest

from drillriser_ros.io.case_file import dump_case
from drillriser_ros.io.mcap import read as mcap_read

pytestmark = [pytest.mark.io, pytest.mark.ros]


#: Private DDS domain of this module's live test (the MCAP/replay tests use 73-75).
DOMAIN_ID = int(os.environ.get("DRILLRISER_MCAP_TEST_DOMAIN_ID", "75"))


@pytest.fixture
def private_context(make_ros_context):
    """An initialised rclpy Context on :data:`DOMAIN_ID` (loopback, see the top conftest)."""
    return make_ros_context(DOMAIN_ID)

COARSE_CASE = Path(__file__).resolve().parents[1] / "ros" / "cases" / "coarse_500m.yaml"


def test_node_records_and_the_recording_replays(private_context, tmp_path):
    import rclpy
    from geometry_msgs.msg import PointStamped, Vector3Stamped
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from rclpy.qos import qos_profile_sensor_data

    from drillriser_ros.cli import main
    from drillriser_ros.io.mcap.log import twin_logger
    from drillriser_ros.ros.node import TwinNode

    node = TwinNode(context=private_context,
                    parameter_overrides=[Parameter("case_file", value=str(COARSE_CASE))])
    path = tmp_path / "live.mcap"
    logger = twin_logger(path, dump_case(node.case), namespace=node.get_namespace())
    node.add_sink(logger)
    probe = rclpy.create_node("probe", context=private_context)
    pub_off = probe.create_publisher(PointStamped, "vessel/offset", qos_profile_sensor_data)
    pub_wave = probe.create_publisher(Vector3Stamped, "sea_state/wave", qos_profile_sensor_data)
    ex = SingleThreadedExecutor(context=private_context)
    ex.add_node(node)
    ex.add_node(probe)
    end = time.monotonic() + 30.0  # safety net only
    sent = 0
    try:
        while time.monotonic() < end:
            m = PointStamped()
            m.header.stamp = probe.get_clock().now().to_msg()
            m.point.x = 6.0
            pub_off.publish(m)
            w = Vector3Stamped()
            w.vector.x, w.vector.y = 2.0, 8.0
            pub_wave.publish(w)
            sent += 1
            for _ in range(4):
                ex.spin_once(timeout_sec=0.025)
            if sent >= 20 and logger.stats()["written"] > 60:
                break
    finally:
        ex.shutdown()
        probe.destroy_node()
        node.destroy_node()  # closes the sink: summary and footer
    st = logger.stats()
    assert st["closed"] and st["dropped"] == 0 and st["errors"] == 0, st
    s = mcap_read.scan(path)
    assert s.complete
    topics = s.topics()
    for t in ("/vessel/offset", "/sea_state/wave", "/riser/joint_states", "/riser/profile",
              "/drillstring/profile", "/riser/markers", "/diagnostics"):
        assert topics.get(t, {}).get("count", 0) > 0, (t, sorted(topics))
    assert "best_effort" in topics["/vessel/offset"]["qos"]
    assert "reliable" in topics["/riser/joint_states"]["qos"]
    assert "depth: 5" in topics["/riser/joint_states"]["qos"]  # the node's STATE_QOS
    # publish time = header stamp of the offset message, log time = receive time (later)
    offs = [m for m in s.messages if m.topic == "/vessel/offset"]
    assert all(m.publish_time <= m.log_time for m in offs)
    # the recording explains itself and replays with the case stored in it
    out = tmp_path / "replayed.mcap"
    assert main(["replay", str(path), "--out", str(out), "--no-markers"]) == 0
    o = mcap_read.scan(out)
    assert o.metadata_dict("case")["yaml"] == s.metadata_dict("case")["yaml"]
    assert o.topics()["/vessel/offset"]["count"] == len(offs)
