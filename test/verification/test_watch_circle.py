"""Verification of the watch circle (docs/operability.md): symmetry, the effect of current,
the limit offsets against independent static solves, and the drift-off time.

All on the operational 2000 m case with a 40 m mesh (51 node levels; a static solve takes
a few ms), except the mesh check, which compares with the case's own 10 m mesh.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from drillriser_ros.assessments import drift_off as drift
from drillriser_ros.assessments import operability as op
from drillriser_ros.assessments.limits import MODES, Limits
from drillriser_ros.engine.twin import Twin
from drillriser_ros.io.case_file import load_case
from drillriser_ros.monitors.safety import SafetyMonitor

pytestmark = pytest.mark.verification

CASE = Path(__file__).resolve().parents[2] / "config" / "cases" / \
    "deepwater_2000m_operational.yaml"
COARSE = {"mesh.element_length": 40.0}
#: Bracket width of every limit offset [m] (the issue's 0.25 m).
TOL = 0.25


def coarse_case(**overrides):
    return load_case(CASE, {**COARSE, **overrides})


@pytest.fixture(scope="module")
def current_circle():
    twin = Twin(coarse_case())
    return twin, op.watch_circle(twin, Limits(), op.Operability(headings=12))


def test_no_current_circle_is_round():
    """Without current (and wind) the model is axisymmetric: every heading's limit offset
    lies within 0.5 m of the others (two brackets of 0.25 m)."""
    case = coarse_case(**{"environment.current.surface_speed": 0.0,
                          "environment.wind.speed": 0.0})
    circle = op.watch_circle(Twin(case), Limits(), op.Operability(headings=12))
    for radii in (circle.drilling, circle.non_drilling, circle.red):
        assert np.ptp(radii) <= 0.5, radii
    assert np.all(circle.drilling > 10.0)


def test_current_moves_the_circle_upstream(current_circle):
    """A current bows the riser downstream: the lower flex joint already leans downstream at
    zero offset, so a downstream offset reaches its limit first and the allowable offset is
    larger upstream. (The issue expected the reverse; that holds only where the upper joint
    governs on both sides, which it does not for this riser: docs/operability.md.)

    Independent check: the lower joint's slope is nearly linear in the offset X,
    s(X) = s0 + S X, so the lower-joint-governed limit offsets lie on the circle
    |s0 + S X| = tan(2 deg): centre -s0 / S (upstream), radius tan(2 deg) / S. A circle fitted
    to the computed limit offsets must match it within 1 m (centre) and 1 % (radius): the
    brackets are 0.25 m and the slope's nonlinearity over 100 m is below 1 %.
    """
    twin, circle = current_circle
    heading = np.degrees(circle.headings)
    down = circle.drilling[np.isclose(heading, 0.0)][0]
    up = circle.drilling[np.isclose(heading, 180.0)][0]
    assert up > down + 10.0, (up, down)
    assert circle.drilling_governing[0] == "lower_flex_joint_mean_angle"
    sel = [i for i, g in enumerate(circle.drilling_governing)
           if g == "lower_flex_joint_mean_angle"]
    assert len(sel) >= 6
    r, th = circle.drilling[sel], circle.headings[sel]
    x, y = r * np.cos(th), r * np.sin(th)
    a = np.c_[2 * x, 2 * y, np.ones_like(x)]
    cx, cy, k = np.linalg.lstsq(a, x**2 + y**2, rcond=None)[0]
    radius = math.sqrt(k + cx**2 + cy**2)
    probe = op.StaticProbe(twin)
    s0 = probe.solve((0.0, 0.0)).lower_joint
    slope = (probe.solve((10.0, 0.0)).lower_joint[0] - s0[0]) / 10.0
    assert cx == pytest.approx(-s0[0] / slope, abs=1.0)
    assert cy == pytest.approx(0.0, abs=1.0)
    assert radius == pytest.approx(math.tan(math.radians(2.0)) / slope, rel=0.01)
    assert cx < -10.0  # upstream: the current travels towards +x


def _independent_utilisation(case, offset, mode):
    """Check utilisations at ``offset`` from a fresh twin's ``resync`` (public API) and the
    live alarm code (:class:`SafetyMonitor`), the static angle fed as its mean."""
    twin = Twin(case)
    twin.set_inputs(vessel_offset=offset)
    twin.resync()
    snap = twin.snapshot()
    limits = Limits(mode=mode)
    mon = SafetyMonitor(case, limits, twin.structure.tributary)
    mon.observe(replace(snap, t=1.0), 1.0)
    s = twin.structure
    res = mon.evaluate(snap, twin.riser_top_tension, s.drillstring_tension.weight,
                       s.drillstring.bending_stiffness)
    return {r.name: r.utilisation for r in res}


def test_limit_offsets_against_independent_solves(current_circle):
    """At every reported limit offset (4 of the 12 headings, both modes) a static solve
    0.5 m inside is within every limit and one 0.5 m outside exceeds the governing check.
    The solves and checks are independent of the search: a new twin's ``resync`` and
    :meth:`SafetyMonitor.evaluate`."""
    twin, circle = current_circle
    case = twin.case
    checks = set(op.CHECKS) - {"upper_flex_joint_angle", "lower_flex_joint_angle"}
    for i in (0, 3, 6, 8):
        th = circle.headings[i]
        e = np.array([math.cos(th), math.sin(th)])
        for mode, radii, gov in (("drilling", circle.drilling, circle.drilling_governing),
                                 ("connected_non_drilling", circle.non_drilling,
                                  circle.non_drilling_governing)):
            inside = _independent_utilisation(case, (radii[i] - 0.5) * e, mode)
            outside = _independent_utilisation(case, (radii[i] + 0.5) * e, mode)
            assert max(inside[c] for c in checks) < 1.0, (mode, i, inside)
            assert outside[gov[i]] > 1.0, (mode, i, gov[i], outside)


def test_check_utilisations_equal_the_alarm_code(current_circle):
    """:func:`check_utilisations` of a static state equals the live :class:`SafetyMonitor`
    (to 1e-12 relative: the same formulas)."""
    twin, _ = current_circle
    probe = op.StaticProbe(twin)
    snap = probe.solve((20.0, -15.0))
    for mode in MODES:
        lim = Limits(mode=mode)
        mine = op.check_utilisations(twin.case, snap,
                                     op.check_context(twin.case, twin.structure, lim), lim)
        mon = SafetyMonitor(twin.case, lim, twin.structure.tributary)
        mon.observe(replace(snap, t=1.0), 1.0)
        s = twin.structure
        theirs = {r.name: r.utilisation for r in mon.evaluate(
            snap, twin.riser_top_tension, s.drillstring_tension.weight,
            s.drillstring.bending_stiffness)}
        for name, u in mine.items():
            assert u == pytest.approx(theirs[name], rel=1e-12, abs=1e-15), (mode, name)


def test_time_to_red_of_a_constant_drift(current_circle):
    """A constant drift of 0.8 m/s along 30 deg: the filtered speed converges to 0.8 m/s
    (first-order filter, error exp(-t / tau) after t = 20 tau: below 1e-8) and the time to
    red equals (red radius along 30 deg - offset) / speed (to 1e-6 relative)."""
    _, circle = current_circle
    speed, th = 0.8, math.radians(30.0)
    e = np.array([math.cos(th), math.sin(th)])
    filt = drift.DriftFilter(time_constant=10.0)
    for k in range(2001):
        t = 0.1 * k
        filt.update(t, (-60.0 + speed * t) * e)
    assert filt.speed == pytest.approx(speed, rel=1e-8)
    offset = (-60.0 + speed * 200.0) * e  # 100 m, inside the stroke-limited red circle
    pos = drift.circle_position(circle, offset, filt.speed)
    _, red = circle.along(th)
    assert red > 100.0
    assert pos.heading == pytest.approx(th)
    assert pos.to_red == pytest.approx(red - 100.0)
    assert pos.time_to_red == pytest.approx((red - 100.0) / speed, rel=1e-6)
    # 30 deg is a computed heading (12 headings): along() returns its radius exactly
    assert red == circle.red[1]


def test_coarse_mesh_against_the_case_mesh():
    """The 40 m circle mesh against the case's 10 m mesh at three headings: drilling limit
    offsets within 2 % (+ the 0.25 m bracket) -- the lower joint's slope per metre of offset
    changes by about 1.5 % between the meshes (measured; docs/operability.md)."""
    settings = op.Operability()
    fine = Twin(load_case(CASE))
    coarse = Twin(coarse_case())
    for deg in (0.0, 90.0, 180.0):
        th = math.radians(deg)
        a = op.limit_offset(fine, Limits(), th, settings)
        b = op.limit_offset(coarse, Limits(), th, settings)
        assert a.governing == b.governing
        assert b.offset == pytest.approx(a.offset, rel=0.02, abs=TOL)


def test_red_circle_is_non_drilling_less_drift_distance(current_circle):
    """red = max(non-drilling limit - disconnect time x drift speed, 0), exactly."""
    _, circle = current_circle
    np.testing.assert_array_equal(
        circle.red, np.maximum(circle.non_drilling - 45.0 * 1.0, 0.0))
    fast = circle.with_drift(8.0)
    np.testing.assert_array_equal(fast.red, np.maximum(circle.non_drilling - 360.0, 0.0))
