"""Replay of a recording with the rig's inputs: GNSS fix + heading as the position source and
a hook load step, applied at the same step boundaries in process and in an engine process."""

from __future__ import annotations

import math

import pymap3d
import pytest

from drillriser_ros.io.case_file import dump_case, load_case
from drillriser_ros.io.mcap import read as mcap_read
from drillriser_ros.replay import ReplaySettings, load_recording, payloads, replay

pytestmark = pytest.mark.io

T0 = 1_700_000_000_000_000_000
WELL = (27.195, -90.027)
HOOK = 3.0e5  # N, from t = 1 s


def _case():
    return load_case(None, {"water_depth": 500.0, "mesh.element_length": 25.0,
                            "well.latitude": WELL[0], "well.longitude": WELL[1],
                            "vessel.antenna_to_riser.x": 10.0})


def _write(path, case, duration=3.0):
    from geometry_msgs.msg import PointStamped
    from sensor_msgs.msg import Imu, NavSatFix
    from std_msgs.msg import Float64

    from drillriser_ros.io.mcap.log import McapLogger
    from drillriser_ros.messages.conversions import header

    lat, lon, _ = pymap3d.enu2geodetic(2.0, 0.0, 0.0, *WELL, 0.0)
    with McapLogger(path, case_yaml=dump_case(case), handle_signals=False,
                    threaded=False) as log:
        for k in range(int(duration * 10) + 1):
            t = T0 + k * 100_000_000
            off = PointStamped()
            off.point.x = 3.0
            log.log("vessel/offset", off, t)
            imu = Imu()  # bow north: the riser top 10 m north of the antenna
            imu.orientation.z, imu.orientation.w = math.sin(math.pi / 4), math.cos(math.pi / 4)
            log.log("vessel/imu", imu, t)
            fix = NavSatFix()
            fix.header = header(None, "gnss")
            fix.status.status = NavSatFix().status.STATUS_FIX  # the default is UNKNOWN (-2)
            fix.latitude, fix.longitude = float(lat), float(lon)
            fix.position_covariance_type = NavSatFix.COVARIANCE_TYPE_UNKNOWN
            log.log("vessel/fix", fix, t)
            if k >= 10:
                log.log("drilling/hook_load", Float64(data=HOOK), t)


def test_rig_inputs_replayed_the_same_in_process_and_in_an_engine_process(tmp_path):
    case = _case()
    src = tmp_path / "rig.mcap"
    _write(src, case)
    rec = load_recording(src)
    params = {"inputs.position_source": "fix"}
    outs = {}
    for flag in (False, True):
        outs[flag] = tmp_path / f"out_{flag}.mcap"
        res = replay(rec, case, outs[flag], ReplaySettings(engine_process=flag,
                                                             parameters=params))
        assert res.failures == 0 and res.inputs_rejected == 0
    a, b = payloads(outs[False]), payloads(outs[True])
    assert len(a) == len(b) > 0 and a == b
    topics = mcap_read.scan(outs[False]).topics()
    assert topics["/vessel/fix"]["count"] == 31 and topics["/drilling/hook_load"]["count"] == 21

    # the riser top at the antenna + lever arm (2, 10) m; the hook load is the top tension
    from drillriser_ros.messages.conversions import cloud_to_arrays

    cloud = [m for m in mcap_read.scan(outs[False], topics=["/riser/profile"]).messages][-1]
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import PointCloud2

    arrays = cloud_to_arrays(deserialize_message(cloud.data, PointCloud2))
    assert arrays["x"][-1] == pytest.approx(2.0, abs=0.05)
    assert arrays["y"][-1] == pytest.approx(10.0, abs=0.05)
    from diagnostic_msgs.msg import DiagnosticArray

    diag = [m for m in mcap_read.scan(outs[False], topics=["/diagnostics"]).messages][-1]
    solver = next(st for st in deserialize_message(diag.data, DiagnosticArray).status
                  if st.name == "drillriser: solver")
    kv = {v.key: v.value for v in solver.values}
    assert float(kv["drillstring_top_tension_N"]) == pytest.approx(HOOK, rel=1e-5)
    # the node's `operating` status: the hook load in use, from the topic
    statuses = deserialize_message(diag.data, DiagnosticArray).status
    operating = next(st for st in statuses if st.name == "drillriser: operating")
    okv = {v.key: v.value for v in operating.values}
    assert float(okv["hook_load_N"]) == pytest.approx(HOOK, rel=1e-5)
    assert okv["hook_load.source"] == "topic"
    assert okv["tensioner_load.source"] == "parameter"
    assert operating.level == b"\x00" and "in tension at the wellhead" in operating.message

    # the same recording with the default source: the offset topic drives, as before
    plain = tmp_path / "plain.mcap"
    replay(rec, case, plain, ReplaySettings(engine_process=False))
    cloud = [m for m in mcap_read.scan(plain, topics=["/riser/profile"]).messages][-1]
    arrays = cloud_to_arrays(deserialize_message(cloud.data, PointCloud2))
    assert arrays["x"][-1] == pytest.approx(3.0, abs=0.05)
