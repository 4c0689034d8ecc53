"""The alarm checks of :mod:`drillriser_ros.monitors.safety`, one at a time.

Each check class runs alone on a static snapshot of a coarse 500 m riser whose governing
array is set by hand, so its value is a chosen fraction of the stated limit: 0.5 (OK),
0.9 (WARN: the default ``warn_fraction`` is 0.8) and 1.1 (ERROR: above 1). Values are set
exactly or through one ``atan``/``tan`` round trip, hence ``pytest.approx`` at its default
1e-6 relative tolerance for values and exact comparisons for levels, names and heights.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from drillriser_ros.assessments.limits import (
    CONTACT_FORCE_PER_LENGTH,
    DRILLING_MAX_FLEX_JOINT_ANGLE,
    DRILLING_MEAN_FLEX_JOINT_ANGLE,
    DRILLING_VON_MISES_FRACTION,
    DRILLSTRING_VON_MISES_FRACTION,
    ERROR,
    MODEL_VALIDITY_ANGLE,
    NON_DRILLING_VON_MISES_FRACTION,
    OK,
    WARN,
    WEAR_ENERGY_PER_LENGTH,
    Limits,
    case_effective_tension_margin,
    case_minimum_top_tension,
    lubinski_buckling_load,
)
from drillriser_ros.engine.analysis import solve_static
from drillriser_ros.io.case_file import load_case
from drillriser_ros.monitors.checks import (
    CHECK_TABLE,
    Check,
    CheckInputs,
    Contact,
    ContactWear,
    DrillstringCompression,
    DrillstringVonMises,
    FlexJointAngle,
    FlexJointMeanAngle,
    JointWindow,
    LmrpConnectorMoment,
    ModelValidity,
    RiserEffectiveTension,
    RiserVonMises,
    Stroke,
    TopTension,
    WellheadMoment,
)
from drillriser_ros.monitors.safety import SafetyMonitor

#: Fractions of the limit and the level each gives from OK (warn_fraction 0.8).
GRADES = [(0.5, OK), (0.9, WARN), (1.1, ERROR)]
#: A node on the riser span, between the flex joints, of the coarse mesh.
NODE = 10


@pytest.fixture(scope="module")
def coarse():
    case = load_case(None, {"water_depth": 500.0, "mesh.element_length": 25.0,
                            "environment.current.surface_speed": 0.3,
                            "environment.wind.speed": 0.0, "vessel.offset_x": 20.0})
    twin, snap = solve_static(case)
    assert snap.riser_first < NODE < snap.riser_last % snap.z.size
    return twin, snap


def _inputs(coarse, snap=None, limits: Limits | None = None, **kw) -> CheckInputs:
    twin, static = coarse
    s = twin.structure
    args = {"riser_top_tension": twin.riser_top_tension,
            "drillstring_weight": s.drillstring_tension.weight,
            "drillstring_bending_stiffness": s.drillstring.bending_stiffness}
    args.update({k: kw.pop(k) for k in list(kw) if k in args})
    return CheckInputs(static if snap is None else snap, limits or Limits(), twin.case,
                       s.tributary, **args, **kw)


def _peak(snap, fill: float, value: float) -> np.ndarray:
    """An array over the nodes of ``snap`` at ``fill`` with ``value`` at :data:`NODE`."""
    a = np.full(snap.z.size, fill)
    a[NODE] = value
    return a


# ---------------------------------------------------------------- flex joints
@pytest.mark.parametrize("joint", ["upper", "lower"])
@pytest.mark.parametrize("fraction,level", GRADES)
def test_flex_joint_angle(coarse, joint, fraction, level):
    _, snap = coarse
    angle = fraction * DRILLING_MAX_FLEX_JOINT_ANGLE  # API RP 16Q drilling maximum, 4 deg
    tilted = dataclasses.replace(snap, **{f"{joint}_joint": np.array([0.0, math.tan(angle)])})
    r = FlexJointAngle(joint).run(_inputs(coarse, tilted))
    assert r.name == f"{joint}_flex_joint_angle" and r.level == level and r.unit == "rad"
    assert r.value == pytest.approx(angle)
    assert r.limit == DRILLING_MAX_FLEX_JOINT_ANGLE == math.radians(4.0)
    assert r.utilisation == pytest.approx(fraction)
    assert r.margin == pytest.approx(r.limit - r.value)
    assert (r.z, r.depth) == ((500.0, 0.0) if joint == "upper" else (0.0, 500.0))
    assert r.message == (f"{joint} flex joint {math.degrees(r.value):.2f} deg (max 4.00 deg, "
                         "drilling)")


def test_flex_joint_angle_limit_of_the_mode(coarse):
    """Connected, not drilling: 90 % of the available 10 deg rotation (API RP 16Q)."""
    _, snap = coarse
    tilted = dataclasses.replace(snap, lower_joint=np.array([math.tan(math.radians(6.0)), 0]))
    lim = Limits(mode="connected_non_drilling")
    assert FlexJointAngle("lower").run(_inputs(coarse, tilted)).level == ERROR
    r = FlexJointAngle("lower").run(_inputs(coarse, tilted, lim))
    assert r.limit == pytest.approx(math.radians(9.0)) and r.level == OK
    assert "connected_non_drilling" in r.message


def test_flex_joint_angle_hysteresis_from_the_previous_level(coarse):
    """0.97 of the limit: WARN rising from OK, held at ERROR coming down from it."""
    _, snap = coarse
    tilted = dataclasses.replace(
        snap, lower_joint=np.array([math.tan(0.97 * DRILLING_MAX_FLEX_JOINT_ANGLE), 0.0]))
    check, inputs = FlexJointAngle("lower"), _inputs(coarse, tilted)
    assert check.run(inputs, OK).level == WARN
    assert check.run(inputs, ERROR).level == ERROR


def test_a_joint_is_upper_or_lower():
    for cls in (FlexJointAngle, FlexJointMeanAngle):
        with pytest.raises(ValueError, match="upper, lower"):
            cls("middle")


@pytest.mark.parametrize("joint", ["upper", "lower"])
@pytest.mark.parametrize("fraction,level", GRADES)
def test_flex_joint_mean_angle(coarse, joint, fraction, level):
    angle = fraction * DRILLING_MEAN_FLEX_JOINT_ANGLE  # API RP 16Q drilling mean, 2 deg
    windows = {j: JointWindow(60.0) for j in ("upper", "lower")}
    for k in range(10):  # +-0.5 deg about the mean in y: the mean slope is (tan(angle), 0)
        windows[joint].add(float(k + 1), 1.0, np.array([math.tan(angle),
                                                        (-1) ** k * math.radians(0.5)]))
    r = FlexJointMeanAngle(joint).run(_inputs(coarse, windows=windows))
    assert r.name == f"{joint}_flex_joint_mean_angle" and r.level == level
    assert r.value == pytest.approx(angle)
    assert r.limit == DRILLING_MEAN_FLEX_JOINT_ANGLE == math.radians(2.0)
    assert r.extra == (("window_s", 60.0), ("span_s", 10.0))
    assert "over 10 s so far (60 s window) (limit 2.00 deg, drilling)" in r.message


def test_flex_joint_mean_angle_says_over_60_s_once_60_s_have_passed(coarse):
    """The text names the window's length only once the window holds that long."""
    windows = {j: JointWindow(60.0) for j in ("upper", "lower")}
    texts = []
    for k in range(70):  # 0.5 s steps: 35 s
        windows["lower"].add(0.5 * (k + 1), 0.5, np.array([0.01, 0.0]))
    texts.append(FlexJointMeanAngle("lower").run(_inputs(coarse, windows=windows)).message)
    for k in range(70, 200):  # to 100 s
        windows["lower"].add(0.5 * (k + 1), 0.5, np.array([0.01, 0.0]))
    r = FlexJointMeanAngle("lower").run(_inputs(coarse, windows=windows))
    assert "mean 0.57 deg over 35 s so far (60 s window) (limit" in texts[0]
    assert "mean 0.57 deg over 60 s (limit 2.00 deg, drilling)" in r.message
    assert dict(r.extra)["span_s"] == pytest.approx(60.0)


def test_flex_joint_mean_angle_is_zero_before_a_sample(coarse):
    for windows in (None, {"upper": JointWindow(60.0), "lower": JointWindow(60.0)}):
        r = FlexJointMeanAngle("upper").run(_inputs(coarse, windows=windows))
        assert (r.value, r.level, r.utilisation) == (0.0, OK, 0.0)


# ---------------------------------------------------------------- riser
@pytest.mark.parametrize("fraction,level", GRADES)
def test_riser_von_mises(coarse, fraction, level):
    twin, snap = coarse
    ys = twin.case.riser.yield_strength
    allowable = DRILLING_VON_MISES_FRACTION * ys  # API RP 16Q drilling: 0.4 x yield
    riser = dataclasses.replace(snap.riser, von_mises=_peak(snap, 0.1 * allowable,
                                                             fraction * allowable))
    r = RiserVonMises().run(_inputs(coarse, dataclasses.replace(snap, riser=riser)))
    assert r.name == "riser_von_mises" and r.level == level and r.unit == "Pa"
    assert r.value == fraction * allowable and r.limit == allowable
    assert (r.z, r.depth) == (snap.z[NODE], 500.0 - snap.z[NODE])
    assert r.extra == (("yield_strength_Pa", ys), ("yield_fraction", 0.4))
    assert f"allowable 0.4 x yield = {allowable / 1e6:.0f} MPa" in r.message


def test_riser_von_mises_limit_of_the_mode(coarse):
    """Connected, not drilling (extreme): 0.67 x yield (API RP 16Q)."""
    twin, snap = coarse
    r = RiserVonMises().run(_inputs(coarse, limits=Limits(mode="connected_non_drilling")))
    assert r.limit == NON_DRILLING_VON_MISES_FRACTION * twin.case.riser.yield_strength


@pytest.mark.parametrize("fraction,level", GRADES)
def test_riser_effective_tension(coarse, fraction, level):
    """ERROR at 0 N, WARN once within the API RP 16Q tolerance margin of it (utilisation
    0.8 at that margin, linear); the housings beyond the riser's span (here slack on purpose)
    are not the riser."""
    twin, snap = coarse
    top = twin.riser_top_tension
    margin = case_effective_tension_margin(twin.case, Limits())
    te_min = (1.0 - fraction) / 0.2 * margin  # utilisation = fraction
    te = _peak(snap, top, te_min)
    te[:snap.riser_first] = te[snap.riser_last % snap.z.size + 1:] = -1e6
    riser = dataclasses.replace(snap.riser, effective_tension=te)
    r = RiserEffectiveTension().run(_inputs(coarse, dataclasses.replace(snap, riser=riser)))
    assert r.name == "riser_effective_tension" and r.level == level and r.unit == "N"
    assert r.value == pytest.approx(te_min)
    assert r.limit == 0.0 and r.margin == r.value  # "min" check: margin value - limit
    assert r.utilisation == pytest.approx(fraction)
    assert r.z == snap.z[NODE]
    assert r.extra == (("top_tension_N", top), ("warn_margin_N", margin))
    assert (f"(must stay > 0 kN; WARN below {margin / 1e3:.0f} kN, the API RP 16Q weight and "
            "buoyancy tolerances)") in r.message


def test_effective_tension_margin_is_the_api_tolerances():
    """(f_wt - 1) W_s + (1 - f_bt) B_n is T_SRmin less the nominal submerged weight (API RP
    16Q §3.3): a riser at the API minimum slip-ring tension sits at utilisation 0.8 at the
    wellhead, the operational case (above the API minimum) is OK, the paper's ratio 1.2 (below
    it) WARNs, and a riser in compression is an ERROR."""
    lim = Limits()
    for name, level in (("deepwater_2000m_operational", OK), ("paper_2000m", WARN)):
        case = load_case(f"config/cases/{name}.yaml", {})
        twin, snap = solve_static(case)
        t_sr, _ = case_minimum_top_tension(case, lim)
        margin = case_effective_tension_margin(case, lim)
        wellhead = snap.riser.effective_tension[snap.riser_first]
        submerged = twin.riser_top_tension - wellhead  # nominal weight the tension carries
        # 1e-9: the static solve's tension against the closed-form weights
        assert t_sr - submerged == pytest.approx(margin, rel=1e-9)
        r = RiserEffectiveTension().run(CheckInputs(
            snap, lim, case, twin.structure.tributary, twin.riser_top_tension))
        assert r.level == level, r.message
def test_top_tension(coarse):
    """A "min" check: utilisation T_min / T_top, T_min the API RP 16Q tensioner setting."""
    twin, _ = coarse
    t_sr, t_min = case_minimum_top_tension(twin.case, Limits())
    for fraction, level in GRADES:
        r = TopTension().run(_inputs(coarse, riser_top_tension=t_min / fraction))
        assert r.name == "top_tension" and r.level == level and r.unit == "N"
        assert r.limit == t_min and r.value == t_min / fraction
        assert r.utilisation == pytest.approx(fraction)
        assert r.margin == r.value - r.limit
        assert (r.z, r.depth) == (500.0, 0.0)
        assert dict(r.extra) == {"slip_ring_tension_min_N": t_sr, "tensioners": 6.0,
                                 "tensioners_out": 1.0, "reduction_factor": 0.9}
        assert "(N = 6, n = 1, R_f = 0.9)" in r.message
    lost = TopTension().run(_inputs(coarse, riser_top_tension=0.0))
    assert lost.utilisation == math.inf and lost.level == ERROR


# ---------------------------------------------------------------- drillstring
@pytest.mark.parametrize("fraction,level", GRADES)
def test_drillstring_compression(coarse, fraction, level):
    twin, snap = coarse
    s = twin.structure
    critical = lubinski_buckling_load(s.drillstring.bending_stiffness,
                                      s.drillstring_tension.weight)  # Lubinski (1950)
    ds = dataclasses.replace(snap.drillstring,
                             effective_tension=_peak(snap, 1e3, -fraction * critical))
    r = DrillstringCompression().run(_inputs(coarse, dataclasses.replace(snap, drillstring=ds)))
    assert r.name == "drillstring_compression" and r.level == level
    assert r.value == pytest.approx(fraction * critical) and r.limit == critical
    assert r.z == snap.z[NODE]
    assert dict(r.extra) == {"min_effective_tension_N": -fraction * critical,
                             "compressed_length_m": s.tributary[NODE]}
    assert f"vs Lubinski buckling load {critical / 1e3:.1f} kN" in r.message


def test_drillstring_compression_without_a_drillstring_or_its_weight(coarse):
    _, snap = coarse
    for inputs in (_inputs(coarse, dataclasses.replace(snap, drillstring=None)),
                   _inputs(coarse, drillstring_weight=None),
                   _inputs(coarse, drillstring_bending_stiffness=0.0)):
        r = DrillstringCompression().run(inputs)
        assert (r.level, r.value, r.limit, r.message) == (OK, 0.0, 1.0,
                                                         "no drillstring modelled")
        assert math.isnan(r.z) and r.extra == ()


@pytest.mark.parametrize("fraction,level", GRADES)
def test_drillstring_von_mises(coarse, fraction, level):
    twin, snap = coarse
    ys = twin.case.drillstring.yield_strength
    allowable = DRILLSTRING_VON_MISES_FRACTION * ys  # API RP 7G: 0.9 x yield, every mode
    ds = dataclasses.replace(snap.drillstring,
                             von_mises=_peak(snap, 0.1 * allowable, fraction * allowable))
    r = DrillstringVonMises().run(_inputs(coarse, dataclasses.replace(snap, drillstring=ds)))
    assert r.name == "drillstring_von_mises" and r.level == level and r.unit == "Pa"
    assert r.value == fraction * allowable and r.limit == allowable
    assert r.z == snap.z[NODE]
    assert dict(r.extra) == {"yield_strength_Pa": ys, "yield_fraction": 0.9,
                             "median_von_mises_Pa": 0.1 * allowable}
    assert "(in the riser; allowable 0.9 x yield" in r.message


def test_drillstring_von_mises_without_a_drillstring(coarse):
    _, snap = coarse
    r = DrillstringVonMises().run(_inputs(coarse, dataclasses.replace(snap, drillstring=None)))
    assert (r.level, r.value, r.limit, r.message) == (OK, 0.0, 1.0, "no drillstring modelled")


# ---------------------------------------------------------------- contact and wear
@pytest.mark.parametrize("fraction,level", GRADES)
def test_contact(coarse, fraction, level):
    twin, snap = coarse
    trib = twin.structure.tributary
    cf = _peak(snap, 0.0, fraction * CONTACT_FORCE_PER_LENGTH * trib[NODE])
    r = Contact().run(_inputs(coarse, dataclasses.replace(snap, contact_force=cf)))
    assert r.name == "contact" and r.level == level and r.unit == "N/m"
    assert r.value == pytest.approx(fraction * CONTACT_FORCE_PER_LENGTH)
    assert r.limit == CONTACT_FORCE_PER_LENGTH == 5e3
    assert r.z == snap.z[NODE]
    extra = dict(r.extra)
    assert extra["length_in_contact_m"] == trib[NODE] and extra["contact_nodes"] == 1.0
    assert extra["lower_flex_joint_contact_force_N"] == 0.0
    assert f"{trib[NODE]:.0f} m in contact" in r.message


def test_contact_none(coarse):
    _, snap = coarse
    r = Contact().run(_inputs(coarse, dataclasses.replace(
        snap, contact_force=np.zeros(snap.z.size))))
    assert (r.level, r.value, r.message) == (OK, 0.0, "no riser-drillstring contact")
    assert math.isnan(r.z)


@pytest.mark.parametrize("fraction,level", GRADES)
def test_contact_wear(coarse, fraction, level):
    twin, snap = coarse
    trib = twin.structure.tributary
    wear = _peak(snap, 0.0, fraction * WEAR_ENERGY_PER_LENGTH)
    r = ContactWear().run(_inputs(coarse, wear=wear))
    assert r.name == "contact_wear" and r.level == level and r.unit == "J/m"
    assert r.value == fraction * WEAR_ENERGY_PER_LENGTH and r.limit == 1e7
    assert r.z == snap.z[NODE]
    assert dict(r.extra) == {"total_wear_energy_J": fraction * WEAR_ENERGY_PER_LENGTH
                             * trib[NODE], "lower_flex_joint_wear_J_per_m": 0.0,
                             "upper_flex_joint_wear_J_per_m": 0.0}
    assert r.message.startswith(f"wear indicator {r.value / 1e3:.1f} kJ/m")


def test_contact_wear_none(coarse):
    r = ContactWear().run(_inputs(coarse))  # no wear given: zero
    assert (r.level, r.value) == (OK, 0.0) and math.isnan(r.z)


# ---------------------------------------------------------------- model validity
@pytest.mark.parametrize("fraction,level", [(0.5, OK), (0.9, OK), (1.1, WARN), (5.0, WARN)])
def test_model_validity(coarse, fraction, level):
    """WARN past the small-rotation theory's angle, never ERROR (the twin still answers)."""
    _, snap = coarse
    angle = fraction * MODEL_VALIDITY_ANGLE
    riser = dataclasses.replace(snap.riser, slope=np.tile([math.tan(angle), 0.0],
                                                          (snap.z.size, 1)))
    r = ModelValidity().run(_inputs(coarse, dataclasses.replace(snap, riser=riser)))
    assert r.name == "model_validity" and r.level == level
    assert r.value == pytest.approx(angle) and r.limit == MODEL_VALIDITY_ANGLE
    assert ("beyond the 12.8 deg" in r.message) == (level == WARN)


# ---------------------------------------------------------------- the table
def test_the_table_is_the_monitors_checks_in_order():
    assert SafetyMonitor.TABLE is CHECK_TABLE
    assert SafetyMonitor.CHECKS == tuple(c.name for c in CHECK_TABLE) == (
        "upper_flex_joint_angle", "upper_flex_joint_mean_angle", "lower_flex_joint_angle",
        "lower_flex_joint_mean_angle", "riser_von_mises", "riser_effective_tension",
        "top_tension", "drillstring_compression", "drillstring_von_mises", "contact",
        "contact_wear", "model_validity", "stroke", "wellhead_moment", "lmrp_connector_moment")
    assert [type(c) for c in CHECK_TABLE] == [
        FlexJointAngle, FlexJointMeanAngle, FlexJointAngle, FlexJointMeanAngle, RiserVonMises,
        RiserEffectiveTension, TopTension, DrillstringCompression, DrillstringVonMises,
        Contact, ContactWear, ModelValidity, Stroke, WellheadMoment, LmrpConnectorMoment]
    assert all(isinstance(c, Check) for c in CHECK_TABLE)


def test_the_monitor_runs_its_table_with_its_state(coarse):
    """evaluate = each check of the table on the monitor's inputs and previous levels."""
    twin, snap = coarse
    s = twin.structure
    args = (snap, twin.riser_top_tension, s.drillstring_tension.weight,
            s.drillstring.bending_stiffness)
    mon = SafetyMonitor(twin.case, Limits(), s.tributary)
    for k in range(5):
        mon.observe(dataclasses.replace(snap, t=0.2 * (k + 1)), 0.2, np.full(snap.z.size, 0.5))
    levels = dict(mon.levels)
    inputs = mon.check_inputs(*args)
    alone = [c.run(inputs, levels[c.name]) for c in SafetyMonitor.TABLE]
    got = mon.evaluate(*args)
    assert [r.name for r in got] == list(SafetyMonitor.CHECKS)
    for a, b in zip(alone, got, strict=True):
        assert (a.name, a.level, a.value, a.limit, a.z, a.message, a.extra) == \
            (b.name, b.level, b.value, b.limit, b.z, b.message, b.extra)
    assert mon.levels == {r.name: r.level for r in got}
