"""Input validation, latest-sample slots and staleness (pure, no ROS)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drillriser_ros.monitors.inputs import InputBounds, InputSet


@pytest.fixture
def inputs():
    return InputSet(InputBounds(water_depth=500.0), reject_hold=5.0)


@pytest.mark.parametrize("name,raw", [
    ("vessel_offset", (math.nan, 0.0)),
    ("vessel_offset", (0.0, math.inf)),
    ("vessel_offset", (80.0, 70.0)),          # 106 m > 20 % of 500 m
    ("wave", (2.0, -9.0, 0.0)),               # negative period
    ("wave", (31.0, 9.0, 0.0)),               # H > 30 m
    ("wave", (-1.0, 9.0, 0.0)),
    ("wave", (2.0, 9.0, math.nan)),
    ("current", (6.0, 0.0)),
    ("wind", (0.0, 81.0)),
    ("current_profile", np.array([[0.0, 1.0, 0.0], [-5.0, 1.0, 0.0]])),
    ("current_profile", np.array([[10.0, 1.0, 0.0], [5.0, 1.0, 0.0]])),  # not increasing
    ("current_profile", np.array([[0.0, 9.0, 0.0]])),
    ("current_profile", np.array([[0.0, 1.0]])),
    ("vessel_offset", None),                  # undecodable message
])
def test_bad_samples_rejected_and_counted(inputs, name, raw):
    assert not inputs.offer(name, raw, 1.0)
    slot = inputs.slots[name]
    assert (slot.accepted, slot.rejected, slot.value) == (0, 1, None)
    assert slot.last_reject_reason.startswith(name)
    assert inputs.take(1.0) == {}
    level, message, kv = inputs.status(2.0)
    assert level == 1 and name in message
    assert dict(kv)["rejected_total"] == "1"


def test_good_samples_latest_only_and_taken_once(inputs):
    for i in range(1000):
        assert inputs.offer("vessel_offset", (0.01 * i, 1.0), 1.0 + 0.001 * i)
    assert inputs.offer("wave", (3.0, 9.0, 370.0), 2.0)
    taken = inputs.take(2.0)
    assert taken["vessel_offset"] == pytest.approx((9.99, 1.0))
    assert taken["wave"] == (3.0, 9.0, 10.0)  # direction wrapped into [-180, 180]
    assert inputs.take(2.1) == {}
    # WARN only for the inputs never received (current, wind)
    level, message, _ = inputs.status(2.1)
    assert level == 1 and "rejected" not in message and "no sea_state/wind received" in message


def test_staleness_and_profile_fallback(inputs):
    inputs.set_timeout("vessel_offset", 2.0)
    _feed_all(inputs, 10.0)
    inputs.offer("current_profile", np.array([[0.0, 1.0, 0.0], [400.0, 0.1, 0.0]]), 10.0)
    inputs.take(10.0)
    assert inputs.status(11.9)[0] == 0
    level, message, kv = inputs.status(12.5)
    assert level == 3 and "vessel_offset" in message
    assert dict(kv)["vessel_offset.age_s"] == "2.50"
    # the profile (timeout 60 s) goes stale later and then returns the model to the law
    assert "current_profile" not in inputs.take(12.5)
    taken = inputs.take(71.0)
    assert taken["current_profile"].shape == (0, 3)
    assert inputs.take(72.0) == {}
    # a fresh sample clears STALE
    _feed_all(inputs, 80.0)
    inputs.offer("current_profile", np.zeros((0, 3)), 80.0)
    assert inputs.status(80.5)[0] == 0


def _feed_all(inputs, now):
    inputs.offer("vessel_offset", (1.0, 0.0), now)
    inputs.offer("wave", (3.0, 9.0, 0.0), now)
    inputs.offer("current", (1.0, 0.0), now)
    inputs.offer("wind", (5.0, 0.0), now)


def test_never_received_warns_then_goes_stale(inputs):
    level, message, kv = inputs.status(1e6)  # no start time known: WARN
    assert level == 1 and "no sea_state/wave received yet, using the case value" in message
    assert dict(kv)["wave.age_s"] == "never"
    inputs.started = 100.0
    inputs.set_timeout("vessel_offset", 2.0)
    level, message, _ = inputs.status(101.0)
    assert level == 1 and "no vessel/offset received yet" in message
    level, message, _ = inputs.status(102.5)  # 2 s after the start: STALE
    assert level == 3 and "no vessel/offset received in 2 s, using the case value" in message
    assert "no sea_state/wave received yet" in message  # its timeout is 30 s
    # the optional measured profile is never a fault
    _feed_all(inputs, 102.6)
    level, message, _ = inputs.status(102.7)
    assert level == 0 and "case law for: current_profile" in message


def test_rejection_warn_expires(inputs):
    inputs.set_timeout("vessel_offset", 30.0)
    _feed_all(inputs, 1.0)
    inputs.offer("wind", (math.nan, 0.0), 1.0)
    assert inputs.status(5.9)[0] == 1
    assert inputs.status(6.1)[0] == 0
    assert inputs.slots["wind"].rejected == 1
