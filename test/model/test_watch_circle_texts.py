"""The live watch-circle texts when the limits are exceeded at zero offset: "no safe offset:
<check> is exceeded at the well centre", not "disconnect point reached: offset 0.0 m is
beyond the red circle (0.0 m)"."""

from __future__ import annotations

import math

import numpy as np

from drillriser_ros.assessments import drift_off as drift
from drillriser_ros.assessments import operability as op
from drillriser_ros.assessments.limits import ERROR
from drillriser_ros.monitors import watch_circle as wc
from drillriser_ros.monitors.diagnostics import Updater


def _circle(yellow: float, non_drilling: float, zero: dict) -> op.WatchCircle:
    n = 4
    nd = np.full(n, non_drilling)
    return op.WatchCircle(np.arange(n) * (math.pi / 2), np.full(n, yellow),
                          ("lower_flex_joint_mean_angle",) * n, nd, ("stroke",) * n,
                          np.maximum(nd - 45.0, 0.0), 1.0, 45.0, (0.0, 0.0), 0.0, zero,
                          1, 1, 0, 0.0, 10, 1e6)


def test_exceeded_at_centre_is_the_worst_check_over_its_limit():
    zero = {"drilling": {"a": 0.5, "b": 1.7, "c": 1.2},
            "connected_non_drilling": {"a": 0.2, "b": 0.9}}
    c = _circle(0.0, 100.0, zero)
    assert wc.exceeded_at_centre(c, "drilling") == "b"
    assert wc.exceeded_at_centre(c, "connected_non_drilling") is None
    assert wc.centre_text(c, "drilling") == ("no drilling offset: b is exceeded at the well "
                                             "centre")
    nan = _circle(0.0, 0.0, {"connected_non_drilling": {"a": 2.0, "b": math.nan}})
    assert wc.exceeded_at_centre(nan, "connected_non_drilling") == "b"


def _position(circle: op.WatchCircle, offset: float) -> drift.CirclePosition:
    return drift.circle_position(circle, np.array([offset, 0.0]), 1.0)


def _manager(monkeypatch, circle: op.WatchCircle, offset: float) -> wc.WatchCircleManager:
    """A manager whose live circle is ``circle`` (no worker started)."""
    pos = _position(circle, offset)
    monkeypatch.setattr(wc.WatchCircleManager, "_evaluate", lambda self: (circle, pos, 0))
    m = object.__new__(wc.WatchCircleManager)
    m.report_compute_time, m.error, m._circle_time, m.circles = False, None, 0.0, 1
    m.drift_off = m.drive_off = None  # no drift-off or drive-off computed
    return m


def test_live_status_says_no_safe_offset_at_the_well_centre(monkeypatch):
    zero = {"drilling": {"lower_flex_joint_mean_angle": 1.6},
            "connected_non_drilling": {"stroke": 1.3, "riser_von_mises": 0.7}}
    up = Updater("drillriser", "hw")
    st = _manager(monkeypatch, _circle(0.0, 0.0, zero), 0.0).circle_status(up.status, 1.0,
                                                                           ERROR)
    assert st.level == ERROR
    assert st.message == ("no safe offset: stroke is exceeded at the well centre (offset 0.0 m "
                          "at 0 deg)")
    # the red circle at 0 m because of the drift alone, the limit beyond the well centre
    drift_only = _circle(0.0, 30.0, {"drilling": zero["drilling"],
                                     "connected_non_drilling": {"stroke": 0.4}})
    st = _manager(monkeypatch, drift_only, 0.0).circle_status(up.status, 1.0, ERROR)
    assert st.message.startswith(wc.DISCONNECT), st.message
    # inside red, the drilling limits exceeded at the well centre
    drilling_only = _circle(0.0, 200.0, {"drilling": zero["drilling"],
                                         "connected_non_drilling": {"stroke": 0.4}})
    st = _manager(monkeypatch, drilling_only, 10.0).circle_status(up.status, 1.0, ERROR)
    assert st.message.startswith("no drilling offset: lower_flex_joint_mean_angle is exceeded "
                                 "at the well centre (offset 10.0 m at 0 deg, 145.0 m to red"), \
        st.message
