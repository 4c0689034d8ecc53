"""The slot of riser/measured/joint_states: validated like every input, never fed to the
model (monitors/inputs.py; the decoder in messages/conversions.py)."""

from __future__ import annotations

import math

import pytest

from drillriser_ros.messages import conversions as conv
from drillriser_ros.monitors.inputs import InputBounds, InputSet

DEG = math.radians(1.0)


@pytest.fixture
def inputs():
    s = InputSet(InputBounds(water_depth=500.0), reject_hold=5.0)
    s.started = 0.0
    return s


def _pairs(**angles):
    return list(angles.items())


def test_a_good_sample_is_kept_and_taken_apart(inputs):
    assert inputs.offer("measured_joints", _pairs(upper_flex_joint_x=1 * DEG,
                                                  upper_flex_joint_y=-0.5 * DEG,
                                                  upper_flex_joint=9.0), 1.0)
    slot = inputs.slots["measured_joints"]
    # only the projected angles are kept; the total inclination is not a measured axis
    assert slot.value == {"upper_flex_joint_x": 1 * DEG, "upper_flex_joint_y": -0.5 * DEG}
    assert "measured_joints" not in inputs.take(1.0)  # never fed to the model
    assert inputs.take_measured() == (1.0, slot.value)
    assert inputs.take_measured() is None  # once
    level, _, kv = inputs.status(1.5)
    assert dict(kv)["measured_joints.accepted"] == "1"


@pytest.mark.parametrize("pairs,words", [
    (_pairs(upper_flex_joint_x=math.nan), "non-finite"),
    (_pairs(lower_flex_joint_y=math.inf), "non-finite"),
    (_pairs(lower_flex_joint_x=25 * DEG), "beyond +/-20 deg"),
    ([("upper_flex_joint_x", 0.0), ("upper_flex_joint_x", 0.01)], "given twice"),
    (_pairs(upper_flex_joint=0.01), "no flex-joint angle"),
    ([], "no flex-joint angle"),
])
def test_bad_samples_are_rejected_with_a_reason(inputs, pairs, words):
    assert not inputs.offer("measured_joints", pairs, 1.0)
    slot = inputs.slots["measured_joints"]
    assert (slot.accepted, slot.rejected, slot.value) == (0, 1, None)
    assert slot.last_reject_reason.startswith("measured_joints") and words in \
        slot.last_reject_reason
    level, message, kv = inputs.status(2.0)
    assert level == 1 and "measured_joints" in message
    assert dict(kv)["rejected_total"] == "1"


def test_never_received_is_not_reported_and_stale_after_its_timeout(inputs):
    for n in ("vessel_offset", "wave", "current", "wind"):  # the required inputs, fresh
        inputs.slots[n].timeout = 1e9
        inputs.offer(n, (0.0, 0.0) if n != "wave" else (1.0, 9.0, 0.0), 0.5)
    level, message, kv = inputs.status(100.0)
    assert level == 0 and "measured_joints.age_s" not in dict(kv)  # optional: not listed
    inputs.offer("measured_joints", _pairs(lower_flex_joint_x=0.0), 100.0)
    assert inputs.status(104.0)[0] == 0
    level, message, _ = inputs.status(105.5)  # 5 s timeout
    assert level == 3 and "measured_joints" in message


def test_the_message_path_checks_the_stamp_and_the_lengths(inputs):
    from builtin_interfaces.msg import Time
    from sensor_msgs.msg import JointState

    msg = JointState()
    msg.header.stamp = Time(sec=10, nanosec=0)
    msg.header.frame_id = "inclinometer_rack"  # a sensor's own frame: not checked
    msg.name = ["upper_flex_joint_x", "upper_flex_joint_y"]
    msg.position = [0.01, -0.02]
    decode = conv.measured_joints_from_msg
    assert inputs.offer_message("measured_joints", msg, decode, 10.2)
    assert inputs.slots["measured_joints"].received == pytest.approx(10.0)
    msg.position = [0.01]
    assert not inputs.offer_message("measured_joints", msg, decode, 10.3)
    assert "1 positions" in inputs.slots["measured_joints"].last_reject_reason
    msg.position = [0.01, 0.0]
    msg.header.stamp = Time(sec=1, nanosec=0)  # 9 s old, timeout 5 s
    assert not inputs.offer_message("measured_joints", msg, decode, 10.3)
    assert "stale on arrival" in inputs.slots["measured_joints"].last_reject_reason


# ---------------------------------------------------------------- inclinometers along the riser
def test_inclinometer_rows_are_kept_and_taken_apart(inputs):
    import numpy as np
    from std_msgs.msg import Float64MultiArray

    rows = [(100.0, 0.5 * DEG, -0.2 * DEG), (250.0, 1.0 * DEG, 0.0)]
    msg = Float64MultiArray(data=[v for r in rows for v in r])
    assert inputs.offer_message("measured_inclinations", msg, conv.inclinations_from_msg, 3.0)
    assert "measured_inclinations" not in inputs.take(3.0)  # never fed to the model
    t, value = inputs.take_measured("measured_inclinations")
    assert t == 3.0 and np.array_equal(value, np.array(rows))
    assert inputs.take_measured("measured_inclinations") is None


@pytest.mark.parametrize("rows,words", [
    ([], "no inclinometer row"),
    ([(100.0, math.nan, 0.0)], "non-finite"),
    ([(-1.0, 0.0, 0.0)], "heights must lie in [0, 500] m"),
    ([(600.0, 0.0, 0.0)], "heights must lie in [0, 500] m"),
    ([(200.0, 0.0, 0.0), (100.0, 0.0, 0.0)], "strictly increasing"),
    ([(200.0, 0.0, 0.0), (200.0, 0.0, 0.0)], "strictly increasing"),
    ([(200.0, 0.0, 21 * DEG)], "beyond +/-20 deg"),
])
def test_bad_inclinometer_rows_are_rejected_with_a_reason(inputs, rows, words):
    from std_msgs.msg import Float64MultiArray

    msg = Float64MultiArray(data=[v for r in rows for v in r])
    assert not inputs.offer_message("measured_inclinations", msg, conv.inclinations_from_msg,
                                    1.0)
    reason = inputs.slots["measured_inclinations"].last_reject_reason
    assert reason.startswith("measured_inclinations") and words in reason
