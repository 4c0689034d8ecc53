"""Physical plausibility, frames and stamps of the live inputs (pure: messages are stand-ins
with the fields the node reads, no rclpy)."""

from __future__ import annotations

import math
from types import SimpleNamespace as Ns

import numpy as np
import pytest

from drillriser_ros.messages import conversions as conv
from drillriser_ros.monitors.inputs import (
    FrameOffset,
    InputBounds,
    InputSet,
    parse_frames,
    profile_layout_problem,
)

NOW = 1_800_000_000.0  # node clock [s]


def _stamp(t: float) -> Ns:
    sec = math.floor(t)
    return Ns(sec=int(sec), nanosec=int(round((t - sec) * 1e9)))


def _point(x: float, y: float, frame: str = "well", t: float = NOW) -> Ns:
    return Ns(header=Ns(frame_id=frame, stamp=_stamp(t)), point=Ns(x=x, y=y, z=0.0))


def _vec(x: float, y: float, z: float = 0.0, frame: str = "well", t: float = NOW) -> Ns:
    return Ns(header=Ns(frame_id=frame, stamp=_stamp(t)), vector=Ns(x=x, y=y, z=z))


@pytest.fixture
def inputs():
    frames = parse_frames(["", "vessel_ref 10.0 -5.0 90.0"])
    return InputSet(InputBounds(water_depth=2000.0, frames=frames))


def test_the_issue_wave_is_rejected_live_with_the_rule(inputs):
    assert not inputs.offer_message("wave", _vec(30.0, 1e-6), conv.wave_from_msg, NOW)
    assert "period" in inputs.slots["wave"].last_reject_reason
    assert not inputs.offer_message("wave", _vec(30.0, 9.0), conv.wave_from_msg, NOW)
    reason = inputs.slots["wave"].last_reject_reason
    assert "breaking limit" in reason and "18.07 m" in reason  # 126.47 m / 7
    assert inputs.offer_message("wave", _vec(18.0, 9.0), conv.wave_from_msg, NOW)


@pytest.mark.parametrize("frame, words", [
    ("map", "frame_id 'map' is not accepted"),
    ("", "empty frame_id"),
    ("x" * 10_000, "frame_id of 10000 characters"),
])
def test_frames_other_than_well_are_rejected_and_counted(inputs, frame, words):
    assert not inputs.offer_message("vessel_offset", _point(5.0, 0.0, frame),
                                    conv.offset_from_msg, NOW)
    slot = inputs.slots["vessel_offset"]
    assert slot.rejected == 1 and words in slot.last_reject_reason
    assert len(slot.last_reject_reason) < 200


def test_a_listed_frame_is_transformed_to_well(inputs):
    # vessel_ref: origin (10, -5) m in well, axes turned +90 deg: its x is well's y
    assert inputs.offer_message("vessel_offset", _point(3.0, 0.0, "vessel_ref"),
                                conv.offset_from_msg, NOW)
    x, y = inputs.slots["vessel_offset"].value
    assert (x, y) == pytest.approx((10.0, -2.0), abs=1e-12)
    assert inputs.offer_message("current", _vec(1.0, 0.0, frame="vessel_ref"),
                                conv.velocity_from_msg, NOW)
    assert inputs.slots["current"].value == pytest.approx((0.0, 1.0), abs=1e-12)
    assert inputs.offer_message("wave", _vec(3.0, 9.0, 10.0, frame="vessel_ref"),
                                conv.wave_from_msg, NOW)
    assert inputs.slots["wave"].value[2] == pytest.approx(100.0)


def test_frame_offset_rotation_is_orthonormal():
    f = FrameOffset(0.0, 0.0, math.radians(37.0))
    vx, vy = f.vector(3.0, 4.0)
    assert math.hypot(vx, vy) == pytest.approx(5.0, rel=1e-15)


@pytest.mark.parametrize("entries, words", [
    (["vessel_ref 1 2"], "expected 'NAME X_M Y_M YAW_DEG'"),
    (["vessel_ref a b c"], "must be numbers"),
    (["vessel_ref nan 0 0"], "finite"),
    (["a 0 0 0", "a 1 1 1"], "listed twice"),
])
def test_bad_frame_entries_refused(entries, words):
    with pytest.raises(ValueError, match=words):
        parse_frames(entries)


@pytest.mark.parametrize("t, words", [
    (NOW + 60.0, "ahead of the node clock"),
    (2**31 - 1, "ahead of the node clock"),            # 2038
    (0.0, "old, older than its timeout"),              # 1970
    (-(2**31), "old, older than its timeout"),         # 1901
    (NOW - 3.0, "older than its timeout 2 s"),         # vessel_offset timeout 2 s
])
def test_stamps_far_from_the_node_clock_are_rejected(inputs, t, words):
    assert not inputs.offer_message("vessel_offset", _point(5.0, 0.0, t=t),
                                    conv.offset_from_msg, NOW)
    assert words in inputs.slots["vessel_offset"].last_reject_reason


def test_stamp_age_feeds_staleness(inputs):
    # stamped 1.5 s ago: accepted, but its age counts from the stamp, so it is stale 0.5 s
    # after arrival, not 2 s after
    assert inputs.offer_message("vessel_offset", _point(5.0, 0.0, t=NOW - 1.5),
                                conv.offset_from_msg, NOW)
    slot = inputs.slots["vessel_offset"]
    assert slot.age(NOW) == pytest.approx(1.5)
    assert not slot.stale(NOW + 0.4) and slot.stale(NOW + 0.6)
    # a stamp slightly ahead (within max_stamp_future) counts from arrival
    assert inputs.offer_message("vessel_offset", _point(5.0, 0.0, t=NOW + 0.5),
                                conv.offset_from_msg, NOW)
    assert slot.age(NOW) == 0.0


def test_rejected_huge_offset_is_printed_compactly(inputs):
    assert not inputs.offer_message("vessel_offset", _point(1e308, 0.0), conv.offset_from_msg,
                                    NOW)
    reason = inputs.slots["vessel_offset"].last_reject_reason
    assert "1e+308 m exceeds" in reason and len(reason) < 100


def _profile(data, dims=(), offset=0):
    return Ns(data=list(data), layout=Ns(data_offset=offset,
                                         dim=[Ns(size=s, stride=st) for s, st in dims]))


@pytest.mark.parametrize("msg, words", [
    (_profile([0.0] * 6, [(2, 6), (3, 3), (1, 1)]), "layout has 3 dims"),
    (_profile([0.0] * 8, [(2, 8), (4, 4)]), "dim[1].size = 4, expected 3"),
    (_profile([0.0] * 6, [(2, 6), (3, 5)]), "dim[1].stride = 5"),
    (_profile([0.0] * 6, [(3, 9), (3, 3)]), "layout says 3 rows (9 values) but only 6"),
    (_profile([0.0] * 5), "5 values after data_offset 0"),
    (_profile([0.0] * 3, offset=7), "data_offset = 7 beyond the 3"),
])
def test_malformed_profile_layout_says_what_is_wrong(inputs, msg, words):
    assert words in profile_layout_problem(msg)
    assert not inputs.offer_message("current_profile", msg, conv.profile_from_msg, NOW)
    assert words in inputs.slots["current_profile"].last_reject_reason


def test_good_profile_layouts_pass():
    rows = np.array([[0.0, 1.0, 0.0], [100.0, 0.5, 0.0]])
    assert profile_layout_problem(conv.profile_to_msg(rows)) is None
    assert profile_layout_problem(_profile(rows.ravel())) is None


def test_live_time_step_obeys_the_offline_minimum():
    from drillriser_ros.monitors import params as prm

    p = prm.defaults()
    p["time_step"] = 1e-9
    assert "at least" in prm.validate(p)
    p["time_step"] = 0.05
    assert prm.validate(p) is None
    p["inputs.frames"] = ["vessel_ref 1 2"]
    assert "NAME X_M Y_M YAW_DEG" in prm.validate(p)


def test_the_level_alone_is_the_level_of_the_full_status(inputs):
    """The replay asks for InputSet.level at every publication and the full status only
    when /diagnostics is due: both give one level in every state (never received, fresh,
    rejected recently, stale, never received past the timeout)."""
    seen = set()

    def check(now: float) -> None:
        level = inputs.level(now)
        assert level == inputs.status(now)[0], now
        seen.add(level)

    check(NOW)  # nothing received yet
    inputs.started = NOW
    check(NOW + 1.0)
    for name, value in (("vessel_offset", (3.0, -1.0)), ("wave", (2.0, 9.0, 30.0)),
                        ("current", (0.5, 0.1)), ("wind", (5.0, 1.0))):
        assert inputs.offer(name, value, NOW + 1.0)
    check(NOW + 1.5)
    assert not inputs.offer("wave", (30.0, 1e-6, 0.0), NOW + 2.0)  # rejected
    check(NOW + 2.1)
    for dt in (5.0, 30.0, 120.0, 1e4):  # offsets go stale before the sea state
        check(NOW + dt)
    assert seen == {0, 1, 3}
