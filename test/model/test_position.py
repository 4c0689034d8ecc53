"""The riser top's offset from a GNSS fix and a heading, and the rig inputs' checks
(monitors/position.py, monitors/inputs.py, monitors/operating.py; no ROS)."""

from __future__ import annotations

import math

import pytest

from drillriser_ros.monitors import position
from drillriser_ros.monitors.inputs import Fix, InputBounds, InputSet
from drillriser_ros.monitors.operating import OperatingFollower

#: A Gulf of Mexico well (any datum away from the poles would do).
WELL = (27.195, -90.027)


def _quaternion(yaw: float) -> tuple[float, float, float, float]:
    return 0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)


def test_one_km_north_east_matches_the_karney_direct_geodesic():
    """A point 1000 m from the well along the 45 deg geodesic (Karney's direct solution on
    WGS-84, geographiclib: independent of pymap3d) lands within 1 cm of the offset computed.

    Over 1 km the tangent plane and the geodesic differ by d^3 / (24 R^2), about 1e-6 m, so
    1 cm is the required accuracy, not the method's."""
    from geographiclib.geodesic import Geodesic  # test dependency (setup.py TEST_REQUIRES)

    geodesic = Geodesic.WGS84
    for height in (0.0, 35.0):
        p = geodesic.Direct(WELL[0], WELL[1], 45.0, 1000.0)
        e, n = position.geodetic_offset(p["lat2"], p["lon2"], height, *WELL)
        d = 1000.0 / math.sqrt(2.0)
        assert e == pytest.approx(d, abs=0.01)
        assert n == pytest.approx(d, abs=0.01)


@pytest.mark.parametrize("heading,expected", [
    (0.0, (-5.0, 20.0)),     # bow north: forward is north, port is west
    (90.0, (20.0, 5.0)),     # bow east: forward east, port north
    (180.0, (5.0, -20.0)),   # bow south: forward south, port east
    (270.0, (-20.0, -5.0)),  # bow west: forward west, port south
])
def test_lever_arm_at_four_headings(heading, expected):
    """Riser top 20 m forward and 5 m to port of the antenna (z ignored), antenna at the
    well: the offset turns with the true heading (ENU yaw = 90 deg - heading)."""
    yaw = position.yaw_from_heading(heading)
    e, n = position.riser_offset(*WELL, 10.0, yaw, *WELL, (20.0, 5.0, -30.0))
    assert (e, n) == pytest.approx(expected, abs=1e-6)
    assert position.heading_from_yaw(yaw) == pytest.approx(heading % 360.0, abs=1e-9)


def test_yaw_from_quaternion_ignores_roll_and_pitch():
    for yaw in (-3.0, -1.0, 0.0, 0.5, 2.0, math.pi):
        assert position.yaw_from_quaternion(*_quaternion(yaw)) == pytest.approx(
            math.remainder(yaw, 2 * math.pi), abs=1e-12)
    # 5 deg roll about x applied after a 30 deg yaw: the yaw stays 30 deg
    r, y = math.radians(5.0) / 2, math.radians(30.0) / 2
    qx, qy, qz, qw = (math.sin(r) * math.cos(y), math.sin(r) * math.sin(y),
                      math.cos(r) * math.sin(y), math.cos(r) * math.cos(y))
    assert position.yaw_from_quaternion(qx, qy, qz, qw) == pytest.approx(math.radians(30.0))
    with pytest.raises(ValueError, match="norm"):
        position.yaw_from_quaternion(0.0, 0.0, 0.0, 0.0)


def _inputs(**kw) -> InputSet:
    b = InputBounds(water_depth=2000.0, position_source="fix", well_latitude=WELL[0],
                    well_longitude=WELL[1], **kw)
    s = InputSet(b)
    s.started = 0.0
    return s


def _fix(status: int = 0, sigma: float = 0.5, cov_type: int = 2) -> Fix:
    v = sigma * sigma
    return Fix(WELL[0] + 1e-4, WELL[1], 20.0, status, cov_type,
               (v, 0.0, 0.0, 0.0, v, 0.0, 0.0, 0.0, 4 * v))


def test_fix_accepted_with_a_heading_and_taken_as_the_offset():
    s = _inputs()
    assert s.offer("vessel_imu", position.yaw_from_heading(0.0), 0.0)
    assert s.offer("vessel_fix", _fix(), 0.1)
    out = s.take(0.2)
    e, n = out["vessel_offset"]
    # 1e-4 deg of latitude north of the well
    assert e == pytest.approx(0.0, abs=1e-6) and n == pytest.approx(11.08, abs=0.01)
    level, msg, kv = s.status(0.2)
    assert dict(kv)["position_source"] == "fix (vessel/fix)"


@pytest.mark.parametrize("fix,words", [
    (_fix(status=-1), "no fix (status -1)"),
    (_fix(sigma=12.0), "horizontal sigma 12 m above inputs.max_position_sigma = 5 m"),
])
def test_fix_rejected_at_no_fix_and_at_a_large_covariance(fix, words):
    s = _inputs()
    s.offer("vessel_imu", 0.0, 0.0)
    assert not s.offer("vessel_fix", fix, 0.1)
    slot = s.slots["vessel_fix"]
    assert slot.rejected == 1 and words in slot.last_reject_reason
    level, msg, kv = s.status(0.2)
    assert level == 1 and "rejected recently: vessel_fix" in msg
    assert dict(kv)["vessel_fix.rejected"] == "1"


def test_unknown_covariance_accepted_with_a_note():
    s = _inputs()
    s.offer("vessel_imu", 0.0, 0.0)
    assert s.offer("vessel_fix", _fix(sigma=100.0, cov_type=0), 0.1)
    assert "covariance unknown" in dict(s.status(0.2)[2])["vessel_fix.note"]


def test_fix_without_heading_or_with_a_stale_one_rejected():
    s = _inputs()
    assert not s.offer("vessel_fix", _fix(), 0.0)
    assert "no heading (no vessel/imu received)" in s.slots["vessel_fix"].last_reject_reason
    s.offer("vessel_imu", 0.0, 0.0)
    assert not s.offer("vessel_fix", _fix(), 5.0)  # imu timeout 2 s
    assert "no heading (vessel/imu 5 s old" in s.slots["vessel_fix"].last_reject_reason


def test_well_not_set_rejects_the_fix():
    s = InputSet(InputBounds(water_depth=2000.0, position_source="fix"))
    s.offer("vessel_imu", 0.0, 0.0)
    assert not s.offer("vessel_fix", _fix(), 0.1)
    assert "well's position is not set" in s.slots["vessel_fix"].last_reject_reason


def test_default_source_leaves_the_status_as_before():
    """With vessel/offset as the source and no rig input received, the status lists the
    twin's five inputs only (the same key/values as without the rig inputs)."""
    s = InputSet(InputBounds(water_depth=2000.0))
    keys = [k for k, _ in s.status(0.0)[2]]
    assert {k.split(".")[0] for k in keys} == {"vessel_offset", "wave", "current",
                                               "current_profile", "wind", "rejected_total"}
    # a fix on a node that does not use it: listed, but it does not raise the level
    s.offer("vessel_fix", _fix(status=-1), 0.0)
    assert "vessel_fix.rejected" in dict(s.status(0.0)[2])


def test_drilling_value_bounds_and_stale_keeps_the_last_good_value():
    s = InputSet(InputBounds(water_depth=2000.0))
    s.started = 0.0
    assert not s.offer("mud_density", 5000.0, 0.0)
    assert "outside [800, 2700] kg/m^3" in s.slots["mud_density"].last_reject_reason
    assert s.offer("hook_load", 1.5e6, 0.0)
    assert s.take_operating(0.0) == {"hook_load": 1.5e6}
    assert "hook_load" not in s.take(0.0)  # the model inputs never carry drilling values
    assert s.source("hook_load", 5.0) == "topic"
    assert s.source("weight_on_bit", 5.0) == "parameter"
    level, msg, _ = s.status(20.0)  # 10 s timeout
    assert s.source("hook_load", 20.0) == "stale"
    assert level == 3 and "stale (holding last value): " in msg and "hook_load" in msg


def test_follower_hook_load_rate_bound_and_rotary_speed_step():
    f = OperatingFollower({"riser_top_tension_ratio": 1.2, "drillstring_top_tension_ratio": 1.0,
                           "weight_on_bit": 1e5}, interval=1.0, rpm_step=5.0, rpm_interval=30.0)
    assert f.due(0.0, 60.0) is None  # nothing live: the parameters alone
    f.offer({"hook_load": 1.0e6})
    want = f.due(0.0, 60.0)
    assert want["drillstring_top_tension"] == pytest.approx(1.1e6)  # off bottom = H + WOB
    assert "drillstring_top_tension_ratio" not in want and "rotary_speed" not in want
    f.offer({"hook_load": 1.2e6})
    assert f.due(0.5, 60.0) is None  # within the interval
    assert f.due(1.0, 60.0)["drillstring_top_tension"] == pytest.approx(1.3e6)
    f.offer({"rotary_speed": 62.0})
    assert f.due(3.0, 60.0) is None  # below the 5 rev/min step
    f.offer({"rotary_speed": 90.0})
    assert f.due(4.0, 60.0)["rotary_speed"] == 90.0
    f.offer({"rotary_speed": 120.0})
    assert f.due(10.0, 60.0) is None  # a resync at most every 30 s
    assert f.due(34.0, 60.0)["rotary_speed"] == 120.0
