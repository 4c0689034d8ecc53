"""The node's input checks over real DDS on loopback: they see the message
header (frames, stamps, layout reasons) and `operating` WARNs on a compressive setting."""

from __future__ import annotations

import pytest

from drillriser_ros.assessments.limits import OK, WARN

pytestmark = pytest.mark.ros


def test_frames_stamps_and_the_breaking_wave_over_dds(harness_factory):
    from geometry_msgs.msg import PointStamped
    from rclpy.parameter import Parameter
    from std_msgs.msg import Float64MultiArray, MultiArrayDimension

    h = harness_factory(overrides=[Parameter("inputs.frames",
                                             value=["vessel_ref 10.0 0.0 0.0"])])
    h.advance(0.8)
    def offset(frame: str, x: float, ahead_s: int = 0) -> None:
        msg = PointStamped()
        msg.header.frame_id = frame
        msg.header.stamp = h.node.get_clock().now().to_msg()
        msg.header.stamp.sec += ahead_s
        msg.point.x = x
        h.pub["vessel_offset"].publish(msg)

    offset("map", 5.0)
    h.wait_input("vessel_offset", rejected=1)
    assert "'map' is not accepted" in h.node.inputs.slots["vessel_offset"].last_reject_reason
    offset("well", 5.0, ahead_s=3600)  # an hour ahead of the node clock
    h.wait_input("vessel_offset", rejected=2)
    assert "ahead" in h.node.inputs.slots["vessel_offset"].last_reject_reason
    offset("vessel_ref", 2.0)  # 10 m east of the well + 2 m
    h.wait_input("vessel_offset", accepted=1)
    h.advance(0.4)
    assert h.node.twin.offset_target.tolist() == pytest.approx([12.0, 0.0])

    h.publish("wave", 30.0, 1e-6, 0.0)  # the probe's wave: below the minimum period
    h.wait_input("wave", rejected=1)
    h.publish("wave", 30.0, 9.0, 0.0)   # steeper than breaking in 500 m of water
    h.wait_input("wave", rejected=2)
    assert "breaking limit" in h.node.inputs.slots["wave"].last_reject_reason

    bad = Float64MultiArray()
    bad.layout.dim = [MultiArrayDimension(size=2, stride=8), MultiArrayDimension(size=4,
                                                                                 stride=4)]
    bad.data = [0.0] * 8
    h.pub["current_profile"].publish(bad)
    h.wait_input("current_profile", rejected=1)
    reason = h.node.inputs.slots["current_profile"].last_reject_reason
    assert "dim[1].size = 4, expected 3" in reason


def test_operating_warns_on_compression_at_the_wellhead(harness_factory):
    from rclpy.parameter import Parameter

    h = harness_factory()
    h.advance(1.2)
    assert h.level("operating") == OK
    result = h.node.set_parameters([Parameter("operating.riser_top_tension_ratio", value=0.8)])
    assert result[0].successful  # the operator may be wrong: accepted, the twin keeps running
    h.advance(1.2)
    assert h.level("operating") == WARN
    assert "compression at the wellhead" in h.status("operating").message
    n = len(h.joints)
    h.advance(0.8)
    assert len(h.joints) > n
