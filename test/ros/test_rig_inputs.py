"""The rig's inputs through the live node on loopback: a GNSS fix and a heading place the riser
top; the hook load sets the drillstring's top tension, and held when it goes quiet."""

from __future__ import annotations

import math
import time
from pathlib import Path

import pymap3d
import pytest
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data

from drillriser_ros.messages.conversions import cloud_to_arrays, header

pytestmark = pytest.mark.ros

WELL = (27.195, -90.027)


def _kv(status) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


def _publisher(h, msg_type, topic):
    pub = h.probe.create_publisher(msg_type, topic, qos_profile_sensor_data)
    deadline = time.monotonic() + 20.0
    while pub.get_subscription_count() == 0:
        assert time.monotonic() < deadline, f"{topic}: no subscriber"
        h.spin(1, 0.02)
    return pub


def test_fix_and_heading_put_the_riser_top_at_the_lever_arm(harness_factory):
    """Antenna 5 m west and 10 m north of the well, bow east (true heading 90 deg), riser top
    20 m forward of the antenna: the riser/profile top point is at (15, 10) m in well."""
    from sensor_msgs.msg import Imu, NavSatFix

    h = harness_factory(overrides=[
        Parameter("case_overrides", value=[f"well.latitude={WELL[0]}",
                                           f"well.longitude={WELL[1]}",
                                           "vessel.antenna_to_riser.x=20.0",
                                           "vessel.antenna_to_riser.z=-25.0"]),
        Parameter("inputs.position_source", value="fix")])
    fix_pub = _publisher(h, NavSatFix, "vessel/fix")
    imu_pub = _publisher(h, Imu, "vessel/imu")
    lat, lon, _ = pymap3d.enu2geodetic(-5.0, 10.0, 0.0, *WELL, 0.0)
    yaw = math.radians(90.0 - 90.0)

    def publish() -> None:
        stamp = h.node.get_clock().now().to_msg()
        imu = Imu()
        imu.header = header(stamp, "imu_link")
        imu.orientation.z, imu.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
        imu_pub.publish(imu)
        fix = NavSatFix()
        fix.header = header(stamp, "gnss_antenna")
        fix.status.status = 0
        fix.latitude, fix.longitude, fix.altitude = float(lat), float(lon), 0.0
        fix.position_covariance = [0.25, 0.0, 0.0, 0.0, 0.25, 0.0, 0.0, 0.0, 1.0]
        fix.position_covariance_type = NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN
        fix_pub.publish(fix)

    h.publish_clock()
    h.advance(40.0, each=publish)
    slot = h.node.inputs.slots["vessel_fix"]
    # the first fix may arrive before the first heading (two topics): rejected, "no heading"
    assert slot.accepted > 0 and slot.rejected <= 1, slot.last_reject_reason
    assert slot.rejected == 0 or "no heading" in slot.last_reject_reason
    cloud = cloud_to_arrays(h.clouds[-1])
    assert cloud["x"][-1] == pytest.approx(15.0, abs=0.05)
    assert cloud["y"][-1] == pytest.approx(10.0, abs=0.05)
    kv = _kv(h.status("inputs"))
    assert kv["position_source"] == "fix (vessel/fix)"
    assert h.node.engine.counters.resyncs["first_sample"] == 1

    # back to vessel/offset at run time: the first offset resynchronises, no integration
    res = h.node.set_parameters([Parameter("inputs.position_source", value="offset")])
    assert res[0].successful, res[0].reason
    h.advance(2.0, each=lambda: h.publish("vessel_offset", -20.0, 0.0))
    assert h.node.engine.counters.resyncs["first_sample"] == 2
    assert h.node.engine.counters.jumps == 0
    cloud = cloud_to_arrays(h.clouds[-1])
    assert cloud["x"][-1] == pytest.approx(-20.0, abs=0.05)


def test_fix_source_refuses_to_start_without_the_well(twin_context):
    from drillriser_ros.ros.node import TwinNode

    with pytest.raises(ValueError, match="well.latitude"):
        TwinNode(context=twin_context, start_engine=False, parameter_overrides=[
            Parameter("case_file", value=str(Path(__file__).parent / "cases" /
                                              "coarse_500m.yaml")),
            Parameter("inputs.position_source", value="fix")])


def test_hook_load_sets_the_drillstring_top_tension_and_is_held_when_stale(harness_factory):
    from std_msgs.msg import Float64

    h = harness_factory(overrides=[Parameter("inputs.hook_load.timeout", value=3.0)])
    pub = _publisher(h, Float64, "drilling/hook_load")
    before = h.node.snapshot.drillstring.effective_tension[-1]
    hook = round(before * 1.3)
    h.advance(4.0, each=lambda: (h.publish("vessel_offset", 5.0, 0.0),
                                 pub.publish(Float64(data=float(hook)))))
    assert h.node.snapshot.drillstring.effective_tension[-1] == pytest.approx(hook, rel=1e-9)
    kv = _kv(h.status("operating"))
    assert float(kv["hook_load_N"]) == pytest.approx(hook, rel=1e-6)
    assert kv["hook_load.source"] == "topic"
    assert kv["weight_on_bit.source"] == "parameter"
    assert set(kv) >= {"weight_on_bit_N", "rotary_speed_rpm", "mud_density_kg_m3",
                       "tensioner_load_N"}

    # out of range: rejected, the value in use does not move
    h.advance(0.8, each=lambda: (h.publish("vessel_offset", 5.0, 0.0),
                                 pub.publish(Float64(data=-1.0))))
    assert h.node.inputs.slots["hook_load"].rejected >= 1
    # quiet: stale, the last good value held and said so
    h.advance(6.0, each=lambda: h.publish("vessel_offset", 5.0, 0.0))
    assert h.node.snapshot.drillstring.effective_tension[-1] == pytest.approx(hook, rel=1e-9)
    kv = _kv(h.status("operating"))
    assert kv["hook_load.source"] == "stale"
    assert float(kv["hook_load_N"]) == pytest.approx(hook, rel=1e-6)
    status = h.status("inputs")
    assert "stale (holding last value): hook_load" in status.message
