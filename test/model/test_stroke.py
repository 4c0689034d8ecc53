"""Telescopic-joint and tensioner stroke: set-down against the static shape's arc length,
the elastic part against the closed form of a uniform riser, the signs, the live check."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from drillriser_ros.assessments.limits import ERROR, OK, Limits
from drillriser_ros.assessments.stroke import (
    riser_axial_stiffness,
    stroke_reference,
    stroke_state,
)
from drillriser_ros.case import with_overrides
from drillriser_ros.engine.analysis import solve_static
from drillriser_ros.io.case_file import load_case
from drillriser_ros.monitors.safety import SafetyMonitor

ROOT = Path(__file__).resolve().parents[2]
OPERATIONAL = ROOT / "config" / "cases" / "deepwater_2000m_operational.yaml"
#: The operational case on a 40 m mesh (the watch circle's test mesh).
COARSE = {"mesh.element_length": 40.0}


def _static(**overrides):
    case = load_case(OPERATIONAL, {**COARSE, **overrides})
    twin, snap = solve_static(case)
    return case, twin, snap


@pytest.mark.parametrize("offset", [60.0, 150.0, 250.0])
def test_set_down_against_the_arc_length_of_the_static_shape(offset):
    """The set-down 1/2 integral of x'^2 + y'^2 equals the arc length of the static shape
    (sum of the node-to-node segment lengths, numpy) less its vertical span.

    Tolerance: sqrt(1 + s^2) - 1 = s^2/2 - s^4/8 + ..., so the quadratic form exceeds the
    exact length by at most s_max^2 / 4 of itself (s_max the largest slope); the chords of
    the polyline and the slopes at the nodes differ by O(h^2) of the curvature, which the
    extra 1 % and 2 mm cover on the 40 m mesh (measured: 0.2-0.9 % in all).
    """
    case, _, snap = _static(**{"vessel.offset_x": offset, "vessel.offset_y": 0.3 * offset})
    ref = stroke_reference(case, snap.z, snap.riser_span)
    s = stroke_state(snap, ref).set_down
    sp = snap.riser_span
    z, xy = snap.z[sp], snap.riser.position[sp]
    arc = float(np.sum(np.sqrt(np.diff(z) ** 2 + np.diff(xy[:, 0]) ** 2
                               + np.diff(xy[:, 1]) ** 2))) - (z[-1] - z[0])
    slope = snap.riser.slope[sp]
    s_max2 = float(np.max(slope[:, 0] ** 2 + slope[:, 1] ** 2))
    assert s >= arc - 2e-3
    assert s - arc <= (s_max2 / 4 + 0.01) * s + 2e-3, (s, arc, s_max2)


def test_elastic_stretch_of_a_uniform_riser_is_dt_l_over_ea():
    """A top tension raised by dT raises T_e by dT everywhere: the riser stretches by
    dT L / EA (EA of the steel wall), to 1e-9 relative (the trapezoid rule is exact for a
    constant), and the telescopic joint strokes in by as much."""
    base = load_case(OPERATIONAL, {**COARSE, "riser.buoyancy_factor": 0.0,
                                   "environment.current.surface_speed": 0.0,
                                   "environment.wind.speed": 0.0})
    twin, snap0 = solve_static(base)
    t0 = twin.riser_top_tension
    dt = 2.0e5
    tensioned = with_overrides(base, {"riser.top_tension": t0 + dt})
    _, snap = solve_static(tensioned)
    ref = stroke_reference(base, snap.z, snap.riser_span)
    st = stroke_state(snap, ref)
    r = base.riser
    area = math.pi / 4 * (r.outer_diameter**2 - (r.outer_diameter - 2 * r.wall_thickness)**2)
    expected = dt * base.water_depth / (r.youngs_modulus * area)
    assert riser_axial_stiffness(base) == pytest.approx(r.youngs_modulus * area, rel=1e-12)
    assert st.stretch == pytest.approx(expected, rel=1e-9)
    assert st.set_down == pytest.approx(0.0, abs=1e-12)  # still water, no offset: straight
    assert st.extension == pytest.approx(-expected, rel=1e-9)
    assert stroke_state(snap0, ref).stretch == pytest.approx(0.0, abs=1e-12)


def test_signs_heave_tide_and_amplitude():
    """Heave and tide up stroke the joint out (down-stroke) one for one; the amplitude adds
    to both directions; the governing limit is the shorter device's, its direction the
    larger demand."""
    case, _, snap = _static(**{"vessel.offset_x": 100.0, "environment.tide": 0.5,
                               "vessel.heave_amplitude": 1.5,
                               "stroke.tensioner": 15.0})
    ref = stroke_reference(case, snap.z, snap.riser_span)
    st0 = stroke_state(snap, ref, heave=0.0, dynamic=0.0)
    st = stroke_state(snap, ref, heave=2.0)
    assert st0.tide == 0.5 and st.dynamic == 1.5
    assert st.extension == pytest.approx(st0.extension + 2.0)
    assert st0.extension == pytest.approx(st0.set_down + 0.5)
    assert st.down == pytest.approx(st.extension + 1.5)
    assert st.up == pytest.approx(-st.extension + 1.5)
    device, direction, u = st.governing()
    assert (device, direction) == ("tensioner", "down")
    assert u == pytest.approx(st.down / (7.5 - case.stroke.margin))
    up = stroke_state(snap, ref, heave=-20.0, dynamic=0.0).governing()
    assert up[:2] == ("tensioner", "up")


def test_the_live_check_reads_the_heave():
    """``drillriser: stroke``: the set-down plus the heave passed to evaluate over half the
    stroke less the margin; a heave that uses the stroke up turns it ERROR."""
    case, twin, snap = _static(**{"vessel.offset_x": 100.0})
    s = twin.structure
    mon = SafetyMonitor(case, Limits(), s.tributary)
    mon.observe(replace(snap, t=1.0), 1.0)
    ref = stroke_reference(case, snap.z, snap.riser_span)
    room = 0.5 * case.stroke.telescopic_joint - case.stroke.margin
    for heave, level in ((0.0, OK), (8.0, ERROR)):
        res = {r.name: r for r in mon.evaluate(snap, twin.riser_top_tension,
                                               s.drillstring_tension.weight,
                                               s.drillstring.bending_stiffness, heave=heave)}
        r = res["stroke"]
        expected = stroke_state(snap, ref, heave=heave, dynamic=0.0).down
        assert r.value == pytest.approx(expected, rel=1e-12)
        assert r.utilisation == pytest.approx(expected / room, rel=1e-12)
        assert r.level == level, r.message
        assert r.unit == "m" and "from mid-stroke" in r.message
        assert dict(r.extra)["heave_m"] == heave
