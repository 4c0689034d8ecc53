"""assessments/operability.py: the limit-offset search, settings, static probe, tension advice."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from drillriser_ros.assessments import operability as op
from drillriser_ros.assessments import tension_advice as ta
from drillriser_ros.assessments.limits import Limits, case_minimum_top_tension
from drillriser_ros.case.schema import ConfigError
from drillriser_ros.engine.sections import pipe_areas
from drillriser_ros.engine.twin import Twin
from drillriser_ros.io.case_file import load_case

CASE = Path(__file__).resolve().parents[2] / "config" / "cases" / \
    "deepwater_2000m_operational.yaml"


def _search(fn, r_max=400.0, tol=0.25, guess=None):
    calls = []

    def g(r):
        calls.append(r)
        return {"check": fn(r), "constant": -0.2}
    return op._search(g, r_max, tol, guess), calls


@pytest.mark.parametrize("root", [0.3, 7.0, 37.3, 212.0, 399.9])
@pytest.mark.parametrize("shape", ["linear", "quadratic", "dip"])
def test_search_brackets_the_first_crossing(root, shape):
    """The bracket [lo, hi] holds the root, is at most 0.25 m wide, lo is reported; also
    for a function that first falls (an upstream offset straightening the riser)."""
    c = 0.4 * root  # "dip": falls to a minimum at c, crosses zero at root
    fns = {"linear": lambda r: r / root - 1.0,
           "quadratic": lambda r: (r / root) ** 2 - 1.0,
           "dip": lambda r: ((r - c) ** 2 - (root - c) ** 2) / root**2}
    fn = fns[shape]
    assert fn(0.0) < 0 and abs(fn(root)) < 1e-12
    (lo, name, (a, b), at0), calls = _search(fn)
    assert a <= root <= b and b - a <= 0.25 and lo == a and name == "check" and not at0
    assert len(calls) < 40


def test_search_at_zero_and_out_of_range():
    (lo, name, br, at0), _ = _search(lambda r: 0.5)
    assert (lo, name, at0) == (0.0, "check", True)
    (lo, name, br, at0), _ = _search(lambda r: r / 1000.0 - 1.0)
    assert (lo, name, at0) == (400.0, op.NO_LIMIT, False)


def test_search_with_a_good_guess_takes_few_solves():
    """A guess within the bracket width closes the bracket in two evaluations (+ zero)."""
    (lo, _, (a, b), _), calls = _search(lambda r: r / 50.0 - 1.0, guess=50.05)
    assert a <= 50.0 <= b and b - a <= 0.25
    assert len(calls) == 3  # zero and the two points straddling the guess


def test_settings_errors_name_the_key():
    with pytest.raises(ConfigError, match=r"operability\.headings = 2 is out of range"):
        op.operability_from_dict({"headings": 2})
    with pytest.raises(ConfigError, match="unknown key operability.colour"):
        op.operability_from_dict({"colour": 1})
    with pytest.raises(ConfigError, match="tension_ratio_min"):
        op.operability_from_dict({"tension_ratio_min": 3.0, "tension_ratio_max": 2.0})
    assert op.operability_from_dict({"disconnect_time": "60"}).disconnect_time == 60.0


@pytest.fixture(scope="module")
def twin():
    return Twin(load_case(CASE, {"mesh.element_length": 40.0}))


def test_probe_prescribed_values_and_solution_match_resync(twin):
    """The probe's prescribed vector equals the twin's own at rest, and its solution equals
    ``Twin.resync`` at the same offset (to the Newton tolerance: 1e-6 m)."""
    off = np.array([23.0, -11.0])
    np.testing.assert_array_equal(op.prescribed_at_offset(twin.structure, off),
                                  twin._prescribed0(off))
    snap = op.StaticProbe(twin).solve(off)
    other = Twin(twin.case)
    other.set_inputs(vessel_offset=off)
    other.resync()
    ref = other.snapshot()
    np.testing.assert_allclose(snap.riser.position, ref.riser.position, atol=1e-6)
    np.testing.assert_allclose(snap.vessel_offset, off, atol=1e-12)


def test_tension_advice_is_the_smallest_tension(twin):
    """At the advised ratio both mean flex-joint angles are within 2 deg and 1 % below it
    one exceeds it; the twin gets its tension back."""
    limits, settings = Limits(), op.Operability()
    offset = (45.0, 0.0)
    before = twin.riser_top_tension
    a = ta.tension_advice(twin, limits, settings, offset, 2.0)
    assert twin.riser_top_tension == before
    assert math.isfinite(a.required) and a.governing == "lower_flex_joint_mean_angle"
    alpha = math.radians(2.0)

    def worst(ratio):
        twin.set_operating(riser_top_tension_ratio=ratio)
        s = op.StaticProbe(twin).solve(offset)
        return max(s.upper_joint_angle, s.lower_joint_angle)
    try:
        assert worst(a.required_ratio) <= alpha
        assert worst(a.required_ratio * 0.99) > alpha
    finally:
        twin.set_operating(riser_top_tension_ratio=2.0)
    assert a.present == pytest.approx(before)
    assert a.advised == max(a.api_minimum, a.required)


def test_api_minimum_follows_the_mud_weight(twin):
    """T_min grows with the mud density by A_i g L N / (R_f (N - n)) per kg/m^3 (closed
    form of API RP 16Q §3.3, to 1e-9 relative)."""
    case = twin.case
    lim = Limits()
    heavy = load_case(CASE, {"fluids.mud_density": 1500.0})
    _, t1 = case_minimum_top_tension(case, lim)
    _, t2 = case_minimum_top_tension(heavy, lim)
    a_i = pipe_areas(case.riser)[3]
    slope = a_i * case.gravity * case.water_depth * 6 / (0.9 * 5)
    assert (t2 - t1) == pytest.approx(300.0 * slope, rel=1e-9)
    a = ta.tension_advice(Twin(load_case(CASE, {"mesh.element_length": 40.0,
                                                "fluids.mud_density": 1500.0})),
                          lim, op.Operability(), (0.0, 0.0), 2.0)
    assert a.api_minimum == pytest.approx(t2) and a.mud_density == 1500.0


def test_tension_advice_unreachable(twin):
    """An offset no tension in range can cope with reports inf."""
    a = ta.tension_advice(twin, Limits(), op.Operability(tension_ratio_max=2.2), (300.0, 0.0),
                          2.0)
    assert a.required == math.inf and a.advised == math.inf


def test_dynamic_allowance_shrinks_the_drilling_circle():
    """With the wave-frequency allowance the instantaneous-angle and stress limits shrink:
    every limit offset is at most the quasi-static one (+ the bracket)."""
    case = load_case(CASE, {"mesh.element_length": 40.0, "environment.wave.height": 8.0})
    allowance = op.dynamic_allowance(case, 3.0)
    assert set(allowance) == {"upper_flex_joint_angle", "lower_flex_joint_angle",
                              "riser_von_mises"}
    assert all(v >= 0.0 for v in allowance.values()) and allowance["riser_von_mises"] > 0
    twin = Twin(case)
    s = op.Operability(headings=4)
    plain = op.watch_circle(twin, Limits(), s)
    dyn = op.watch_circle(twin, Limits(), s, allowance=allowance)
    assert np.all(dyn.non_drilling <= plain.non_drilling + 0.25)
    assert dyn.allowance == allowance
