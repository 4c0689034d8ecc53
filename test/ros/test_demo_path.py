"""The demo's real path end to end on loopback, as on a rig: ``drillriser feed`` writes NMEA
0183 (UDP) and serves WITS 0 (TCP) -> ``nmea-bridge`` and ``wits-bridge`` -> the twin node
(``inputs.position_source = fix``, wall clock) -> ``riser/profile`` and ``/diagnostics``.

The riser top lands where the feed put it (antenna position around the well, lever arm
turned by the heading), and the WITS hook load is the one in use on ``drillriser:
operating``. Own domain (``DRILLRISER_TEST_DEMO_DOMAIN_ID``, default 83), loopback discovery
and the loopback-only DDS profile from the top-level conftest; every socket on 127.0.0.1,
ephemeral ports.
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.ros

DOMAIN_ID = int(os.environ.get("DRILLRISER_TEST_DEMO_DOMAIN_ID", "83"))
COARSE_CASE = Path(__file__).resolve().parent / "cases" / "coarse_500m.yaml"
WELL = (27.195, -90.027)
#: The riser top, the vessel's heading and the antenna's lever arm of the test.
OFFSET = (30.0, -12.0)
HEADING_DEG = 300.0
ARM = (20.0, -5.0, -25.0)
#: Wall-clock bound of the whole exchange (a safety net; it takes a few seconds).
WAIT_S = 40.0


def _kv(status) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


def test_feed_bridges_node_on_loopback(make_ros_context, tmp_path):
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from sensor_msgs.msg import PointCloud2

    from drillriser_ros.io import links
    from drillriser_ros.io.case_file import dump_case, load_case
    from drillriser_ros.io.mcap.log import twin_logger
    from drillriser_ros.messages.conversions import cloud_to_arrays
    from drillriser_ros.replay.statuses import arrival_lines, last_statuses
    from drillriser_ros.ros.bridges import NmeaBridgeNode, WitsBridgeNode
    from drillriser_ros.ros.feed import (
        FeedNode,
        FeedScenario,
        NmeaUdpSender,
        RigSetting,
        WitsTcpServer,
    )
    from drillriser_ros.ros.node import TwinNode
    from drillriser_ros.ros.qos import STATE_QOS

    context = make_ros_context(DOMAIN_ID)
    sets = {"well.latitude": WELL[0], "well.longitude": WELL[1],
            "vessel.offset_x": OFFSET[0], "vessel.offset_y": OFFSET[1],
            **{f"vessel.antenna_to_riser.{k}": v for k, v in zip("xyz", ARM, strict=True)}}
    case = load_case(COARSE_CASE, sets)
    # a vessel holding station (no drift, no surge, steady heading) in the case's sea
    scenario = dataclasses.replace(FeedScenario.for_case(case, heading=HEADING_DEG),
                                   surge_amplitude=0.0, heading=(HEADING_DEG, 0.0))
    rig = RigSetting.for_case(case)
    hook_load = round(1.25 * rig.hook_load, -2)  # not the case's: it must come over WITS
    rig = dataclasses.replace(rig, hook_load=hook_load)

    twin = TwinNode(context=context, parameter_overrides=[
        Parameter("case_file", value=str(COARSE_CASE)),
        Parameter("case_overrides", value=[f"{k}={v}" for k, v in sets.items()]),
        Parameter("inputs.position_source", value="fix"),
        Parameter("operability.enabled", value=False)])
    mcap = tmp_path / "live.mcap"
    twin.add_sink(twin_logger(mcap, dump_case(twin.case), namespace=twin.get_namespace()))
    nmea_source = links.UdpSource("127.0.0.1", 0)
    wits_server = WitsTcpServer("127.0.0.1", 0)
    nmea_bridge = NmeaBridgeNode(nmea_source, context=context)
    wits_bridge = WitsBridgeNode(links.TcpClientSource(*wits_server.address), context=context)
    feed = FeedNode(scenario, rig=rig, nmea=NmeaUdpSender(*nmea_source.address),
                    wits=wits_server, context=context, wait_for_subscriber=True,
                    parameter_overrides=[Parameter("nmea_rate", value=10.0),
                                         Parameter("wits_rate", value=5.0)])
    probe = rclpy.create_node("drillriser_demo_probe", context=context)
    clouds: list = []
    diagnostics: list = []
    probe.create_subscription(PointCloud2, "riser/profile", clouds.append, STATE_QOS)
    probe.create_subscription(DiagnosticArray, "/diagnostics", diagnostics.append, STATE_QOS)
    nodes = [twin, nmea_bridge, wits_bridge, feed, probe]
    executor = SingleThreadedExecutor(context=context)
    for n in nodes:
        executor.add_node(n)

    def operating():
        for arr in reversed(diagnostics):
            for s in arr.status:
                if s.name == "drillriser: operating":
                    return _kv(s)
        return None

    def top():
        if not clouds:
            return None
        c = cloud_to_arrays(clouds[-1])
        return float(c["x"][-1]), float(c["y"][-1])

    def arrived() -> bool:
        kv, p = operating(), top()
        # the source turns to "topic" when the WITS value is accepted; the value in use
        # follows once the engine has rebuilt at it (a step or two later)
        return (kv is not None and kv.get("hook_load.source") == "topic" and p is not None
                and math.dist(p, OFFSET) < 0.1
                and float(kv["hook_load_N"]) == pytest.approx(hook_load, rel=1e-5))

    try:
        nmea_bridge.start()
        wits_bridge.start()
        deadline = time.monotonic() + WAIT_S
        while not arrived():
            assert time.monotonic() < deadline, (
                f"riser top {top()}, operating {operating()}, fixes accepted "
                f"{twin.inputs.slots['vessel_fix'].accepted} (last rejection: "
                f"{twin.inputs.slots['vessel_fix'].last_reject_reason})")
            executor.spin_once(timeout_sec=0.05)
        # the riser top at the offset the feed sent, through GNSS antenna + lever arm
        assert top() == pytest.approx(OFFSET, abs=0.05)  # NMEA: 1e-5 arc minutes (1.9 cm)
        kv = operating()
        assert float(kv["hook_load_N"]) == pytest.approx(hook_load, rel=1e-5)
        for name in ("weight_on_bit", "rotary_speed", "mud_density", "tensioner_load"):
            assert kv[f"{name}.source"] == "topic", name
        assert float(kv["tensioner_load_N"]) == pytest.approx(rig.tensioner_load, rel=1e-5)
        assert twin.inputs.slots["vessel_offset"].accepted == 0  # the position came as NMEA
        assert feed.nmea.sent > 0 and wits_server.frames > 0
    finally:
        executor.shutdown()
        for n in nodes:
            n.destroy_node()  # the twin closes its recording
    # what make demo prints at the end, from the recording
    lines = arrival_lines(last_statuses(mcap))
    assert "position source: fix (vessel/fix)" in lines[0]
    assert f"hook load {hook_load * 1e-3:.1f} kN (topic)" in lines[-1], lines
