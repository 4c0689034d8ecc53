"""``drillriser replay`` of a recording with measured flex-joint angles and inclinometers:
the residuals, the current estimate and its statuses, the same bytes on every run, and the
estimate right.

The recording is a twin experiment: the engine's own static angles at a known current
(1.0 m/s travelling at 30 deg) with the vessel held at one offset, replayed on a case that
says 0.5 m/s at 0 deg. The fits run in process at model time (no worker process).
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from drillriser_ros.assessments.current_estimate import ANGLE_NAMES, StaticAngles
from drillriser_ros.io.mcap import read as mcap_read
from drillriser_ros.replay import ReplaySettings, load_recording, payloads, replay

pytestmark = pytest.mark.io

CASE = Path(__file__).resolve().parents[1] / "ros" / "cases" / "coarse_500m.yaml"
TRUE = (math.cos(math.radians(30.0)), math.sin(math.radians(30.0)))  # [m/s]
OFFSET = (5.0, -3.0)  # [m]
T0_NS = 1_700_000_000_000_000_000
TOPICS = ["/riser/measured/residuals", "/sea_state/current_estimate",
          "/sea_state/current_profile_estimate", "/diagnostics"]


def _case():
    from drillriser_ros.io.case_file import load_case

    return load_case(CASE, {"environment.current.surface_speed": 0.5,
                            "environment.current.direction": 0.0,
                            "environment.wave.height": 0.5})


def _record(path: Path, case, duration: float) -> None:
    from builtin_interfaces.msg import Time
    from geometry_msgs.msg import PointStamped
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    from drillriser_ros.io.case_file import dump_case
    from drillriser_ros.io.mcap.log import twin_logger
    from drillriser_ros.messages.conversions import header
    from drillriser_ros.monitors import params as prm

    model = StaticAngles(case)
    ops = prm.operating_defaults(case)
    model.set_operating(riser_top_tension_ratio=ops["operating.riser_top_tension_ratio"],
                        drillstring_top_tension_ratio=ops[
                            "operating.drillstring_top_tension_ratio"],
                        weight_on_bit=ops["operating.weight_on_bit"])
    truth = model(TRUE, OFFSET)
    log = twin_logger(path, dump_case(case), profile="inputs", threaded=False)
    for j in range(int(duration) + 1):
        t_ns = T0_NS + j * 1_000_000_000
        stamp = Time(sec=t_ns // 1_000_000_000, nanosec=t_ns % 1_000_000_000)
        off = PointStamped(header=header(stamp))
        off.point.x, off.point.y = OFFSET
        log.log("vessel/offset", off, t_ns)
        log.log("riser/measured/inclinations",
                Float64MultiArray(data=[100.0, 0.01, 0.0, 300.0, 0.02, 0.005]), t_ns)
        log.log("riser/measured/joint_states",
                JointState(header=header(stamp), name=list(ANGLE_NAMES),
                           position=[float(a) for a in truth]), t_ns)
    log.close()


def test_replay_reproduces_the_current_estimate_byte_for_byte(tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import Vector3Stamped
    from rclpy.serialization import deserialize_message

    case = _case()
    feed = tmp_path / "feed.mcap"
    _record(feed, case, 80.0)
    rec = load_recording(feed)
    assert len(rec.measured_events) == 2 * 81  # flex-joint angles and inclinometers
    settings = ReplaySettings(publish_rate=1.0, markers=False, engine_process=False,
                              parameters={"assimilation.period": 10.0,
                                          "assimilation.min_span": 20.0})
    outs = []
    for name in ("a.mcap", "b.mcap"):
        out = tmp_path / name
        replay(rec, case, out, settings)
        outs.append(out)
    a, b = payloads(outs[0], TOPICS), payloads(outs[1], TOPICS)
    assert a == b
    counts = mcap_read.scan(outs[0]).topics()
    assert counts["/riser/measured/residuals"]["count"] >= 70  # one per sample taken in
    estimates = [deserialize_message(p, Vector3Stamped) for t, _, p in a
                 if t == "/sea_state/current_estimate"]
    assert len(estimates) >= 4  # a fit every 10 s once 20 s of samples are in
    v = estimates[-1].vector
    assert math.hypot(v.x, v.y) == pytest.approx(1.0, rel=0.05)
    assert abs(math.degrees(math.atan2(v.y, v.x)) - 30.0) <= 3.0
    last = [p for t, _, p in a if t == "/diagnostics"][-1]
    names = {s.name: s for s in deserialize_message(last, DiagnosticArray).status}
    st = names["drillriser: current_estimate"]
    keys = {kv.key for kv in st.values}
    assert {"speed_m_s", "direction_deg", "speed_std_m_s", "fit_rms_deg"} <= keys
    assert "compute_time_s" not in keys  # wall-clock time would break the byte equality
    assert "drillriser: model_vs_measured" in names
    res = {kv.key: kv.value for kv in names["drillriser: model_vs_measured"].values}
    assert "inclinometer_z100m.mean_residual_x_deg" in res  # the inclinometers along it
    assert int(res["inclinometer_z300m.samples"]) >= 55
    # what `make demo` prints: the estimate against the hidden truth
    from drillriser_ros.replay.statuses import estimate_lines, last_statuses

    lines = estimate_lines(last_statuses(outs[0]), (1.0, 30.0))
    assert lines[0].startswith("measured ") and lines[1].startswith("estimate   OK:")
    assert "hidden truth 1 m/s towards 30 deg: speed " in lines[1], lines
