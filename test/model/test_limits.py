"""Operating limits and alarm logic (pure numpy): API RP 16Q formulas, hysteresis, checks."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from drillriser_ros.assessments import limits as lim
from drillriser_ros.assessments.limits import ERROR, OK, WARN, Limits
from drillriser_ros.engine.analysis import solve_static
from drillriser_ros.io.case_file import load_case
from drillriser_ros.monitors.safety import SafetyMonitor


def test_minimum_top_tension_paper_2000m_by_hand():
    # Table 1 riser: OD 0.5334 m, wall 0.0191 m; steel 7850, seawater 1050, mud 1200 kg/m^3,
    # buoyancy factor 0.9 over the whole 2000 m (REFERENCE.md section properties).
    g, L = 9.81, 2000.0
    a_s, a_i = 0.03086, math.pi / 4 * 0.4952**2
    w_s = (7850 - 1050) * a_s * g * L
    b_n = 0.9 * w_s
    t_sr = w_s * 1.05 - b_n * 0.96 + a_i * (1200 * L - 1050 * L) * g
    t_min = t_sr * 6 / (0.9 * (6 - 1))
    got_sr, got_min = lim.case_minimum_top_tension(load_case(), Limits())
    # 1e-3: the hand value uses the 4-digit steel area of REFERENCE.md
    assert got_sr == pytest.approx(t_sr, rel=1e-3)
    assert got_min == pytest.approx(t_min, rel=1e-3)
    assert got_min == pytest.approx(1.777e6, rel=2e-3)


def test_minimum_top_tension_factors():
    assert lim.minimum_top_tension(1.0, 6, 1, 0.9) == pytest.approx(6 / 4.5)
    assert lim.minimum_top_tension(2.0, 4, 0, 1.0) == pytest.approx(2.0)
    with pytest.raises(ValueError):
        lim.minimum_top_tension(1.0, 6, 6, 0.9)
    # no mud above seawater density and no buoyancy: W_s f_wt only
    assert lim.minimum_slip_ring_tension(100.0, 0.0, 1.0, 1000.0, 10.0, 1000.0, 10.0,
                                         9.81) == pytest.approx(105.0)


def test_paper_case_is_below_the_api_minimum():
    twin, snap = solve_static(load_case())
    _, t_min = lim.case_minimum_top_tension(twin.case, Limits())
    assert twin.riser_top_tension < t_min  # REFERENCE.md: the paper's riser is under-tensioned


@pytest.mark.parametrize("seq,expected", [
    # rising through WARN (0.8) and ERROR (> 1.0); at exactly 1.0 still WARN
    ([0.5, 0.8, 1.0, 1.01], [OK, WARN, WARN, ERROR]),
    # falling: ERROR holds until < 0.95, WARN holds until < 0.75
    ([1.2, 0.97, 0.951, 0.949, 0.76, 0.751, 0.749], [ERROR, ERROR, ERROR, WARN, WARN, WARN, OK]),
    # a value wobbling on the ERROR threshold does not flap
    ([1.01, 0.99, 1.005, 0.98, 1.0, 0.96], [ERROR] * 6),
    # nor one wobbling on the WARN threshold
    ([0.81, 0.79, 0.8, 0.77, 0.76], [WARN] * 5),
])
def test_hysteresis(seq, expected):
    level, got = OK, []
    for u in seq:
        level = lim.level_from_utilisation(u, level, 0.8, 0.05)
        got.append(level)
    assert got == expected


def test_nan_utilisation_is_an_error():
    assert lim.level_from_utilisation(math.nan, OK) == ERROR


def test_limits_per_mode_and_validation():
    d = Limits()
    assert d.max_flex_joint_angle == pytest.approx(math.radians(4.0))
    assert d.mean_flex_joint_angle == pytest.approx(math.radians(2.0))
    assert d.von_mises_fraction == 0.4
    n = dataclasses.replace(d, mode="connected_non_drilling")
    assert n.max_flex_joint_angle == pytest.approx(math.radians(9.0))
    assert n.mean_flex_joint_angle == n.max_flex_joint_angle
    assert n.von_mises_fraction == 0.67
    for bad in ({"mode": "tripping"}, {"warn_fraction": 1.0}, {"hysteresis_fraction": 0.8},
                {"tensioners_out": 6}, {"mean_window": 0.0},
                {"drilling_max_flex_joint_angle": math.nan}):
        with pytest.raises(ValueError):
            dataclasses.replace(d, **bad)


def test_lubinski_buckling_load():
    # drill pipe of Table 1 in 1200 kg/m^3 mud: EI = 2.086e6 N m^2, w = 6650 * A_s * g
    w = (7850 - 1200) * 4.035e-3 * 9.81
    assert lim.lubinski_buckling_load(2.086e6, w) == pytest.approx(
        1.94 * (2.086e6 * w * w) ** (1 / 3), rel=1e-12)
    assert 9e3 < lim.lubinski_buckling_load(2.086e6, w) < 11e3


def test_slip_speed_and_wear_increment():
    d = np.array([[0.2, 0.0], [0.0, 0.2]])
    still = np.zeros((2, 2))
    np.testing.assert_allclose(lim.slip_speed(d, still, 0.5), [0.5, 0.5])
    # tangent of d = +x is +y: moving the riser relative to the string along +y adds -v
    moving = np.array([[0.0, 0.1], [0.0, 0.0]])
    np.testing.assert_allclose(lim.slip_speed(d, moving, 0.5), [0.6, 0.5])
    inc = lim.wear_energy_increment(np.array([100.0, 0.0]), np.array([0.5, 0.5]), 0.05, 2.0,
                                    np.array([10.0, 10.0]))
    np.testing.assert_allclose(inc, [0.5, 0.0])  # 0.05 * 100 N * 0.5 m/s * 2 s / 10 m


@pytest.fixture(scope="module")
def coarse():
    case = load_case(None, {"water_depth": 500.0, "mesh.element_length": 25.0,
                            "environment.current.surface_speed": 0.3,
                            "environment.wind.speed": 0.0, "vessel.offset_x": 20.0})
    return solve_static(case)


def _evaluate(mon: SafetyMonitor, twin, snap):
    s = twin.structure
    return {r.name: r for r in mon.evaluate(snap, twin.riser_top_tension,
                                             s.drillstring_tension.weight,
                                             s.drillstring.bending_stiffness)}


def test_check_texts_are_made_when_read_from_the_numbers_of_their_evaluation(coarse):
    """SafetyMonitor.evaluate defers each check's message and key/values until read; what
    they print is the evaluation's state, not a later one's (more wear observed after the
    evaluation does not change them), and a result pickles with its texts."""
    import pickle

    twin, snap = coarse
    mon = SafetyMonitor(twin.case, Limits(), twin.structure.tributary)
    slip = np.full(snap.z.size, 0.5)
    for _ in range(10):
        mon.observe(snap, 0.2, slip)
    first = _evaluate(mon, twin, snap)  # its texts not read yet
    for _ in range(10):  # as much wear again after the evaluation
        mon.observe(snap, 0.2, slip)
    later = _evaluate(mon, twin, snap)
    # read only now, after the later evaluation: still the first one's numbers
    wear_first = dict(first["contact_wear"].extra)["total_wear_energy_J"]
    wear_later = dict(later["contact_wear"].extra)["total_wear_energy_J"]
    assert wear_first > 0 and wear_later == pytest.approx(2 * wear_first)
    assert f"{first['contact_wear'].value / 1e3:.1f} kJ/m" in first["contact_wear"].message
    assert f"{later['contact_wear'].value / 1e3:.1f} kJ/m" in later["contact_wear"].message
    back = pickle.loads(pickle.dumps(first["riser_von_mises"]))
    assert back.message == first["riser_von_mises"].message and "MPa" in back.message
    assert back.extra == first["riser_von_mises"].extra and back.level == \
        first["riser_von_mises"].level


def test_monitor_checks_match_the_snapshot(coarse):
    twin, snap = coarse
    mon = SafetyMonitor(twin.case, Limits(), twin.structure.tributary)
    for _ in range(10):
        mon.observe(snap, 0.2, np.full(snap.z.size, 0.5))
    res = _evaluate(mon, twin, snap)
    assert set(res) == set(SafetyMonitor.CHECKS)
    low = res["lower_flex_joint_angle"]
    assert low.value == pytest.approx(snap.lower_joint_angle)
    assert low.limit == pytest.approx(math.radians(4.0))
    assert low.margin == pytest.approx(low.limit - low.value)
    assert (low.z, low.depth) == (0.0, 500.0)
    assert res["upper_flex_joint_angle"].z == 500.0
    # a constant snapshot: the window mean is the angle itself
    assert res["lower_flex_joint_mean_angle"].value == pytest.approx(snap.lower_joint_angle)
    vm = res["riser_von_mises"]
    assert vm.value == pytest.approx(snap.riser.von_mises.max())
    assert vm.limit == pytest.approx(0.4 * twin.case.riser.yield_strength)
    te = res["riser_effective_tension"]
    assert te.value == pytest.approx(snap.riser.effective_tension.min())
    assert te.margin == pytest.approx(te.value)  # limit 0 N
    tt = res["top_tension"]
    assert tt.value == pytest.approx(twin.riser_top_tension)
    assert tt.level == ERROR  # top tension ratio 1.2 is below the API minimum
    touching = snap.contact_force > 0
    length = dict(res["contact"].extra)["length_in_contact_m"]
    assert length == pytest.approx(twin.structure.tributary[touching].sum())
    expected_wear = (10 * 0.05 * snap.contact_force * 0.5 * 0.2 / twin.structure.tributary).max()
    assert res["contact_wear"].value == pytest.approx(expected_wear)


def test_mean_window_forgets_old_samples(coarse):
    twin, snap = coarse
    mon = SafetyMonitor(twin.case, dataclasses.replace(Limits(), mean_window=10.0),
                        twin.structure.tributary)
    tilted = dataclasses.replace(snap, lower_joint=np.array([0.05, 0.0]))
    straight = dataclasses.replace(snap, lower_joint=np.array([0.0, 0.0]))
    for i in range(50):  # 10 s tilted
        mon.observe(dataclasses.replace(tilted, t=0.2 * (i + 1)), 0.2)
    assert mon.mean_joint_angles()[1] == pytest.approx(math.atan(0.05))
    for i in range(25):  # then 5 s straight: half the window
        mon.observe(dataclasses.replace(straight, t=10.0 + 0.2 * (i + 1)), 0.2)
    assert mon.mean_joint_angles()[1] == pytest.approx(math.atan(0.025), rel=1e-6)


def test_drillstring_compression_beyond_lubinski_is_an_error(coarse):
    twin, snap = coarse
    mon = SafetyMonitor(twin.case, Limits(), twin.structure.tributary)
    ds = snap.drillstring
    wob = 20e3  # N: twice the Lubinski load of drill pipe
    compressed = dataclasses.replace(ds, effective_tension=ds.effective_tension - wob)
    res = _evaluate(mon, twin, dataclasses.replace(snap, drillstring=compressed))
    c = res["drillstring_compression"]
    assert c.value == pytest.approx(wob - ds.effective_tension.min())
    assert c.level == ERROR
    assert dict(c.extra)["compressed_length_m"] > 0
    # in tension (the paper's ratio 1.0 with no WOB): no compression
    assert _evaluate(mon, twin, snap)["drillstring_compression"].value == 0.0


def test_effective_tension_at_zero_is_an_error(coarse):
    twin, snap = coarse
    mon = SafetyMonitor(twin.case, Limits(), twin.structure.tributary)
    te = snap.riser.effective_tension
    slack = dataclasses.replace(snap.riser, effective_tension=te - te.min() - 1.0)
    r = _evaluate(mon, twin, dataclasses.replace(snap, riser=slack))["riser_effective_tension"]
    assert r.value < 0 and r.level == ERROR


def test_first_largest_is_numpy_argmax_nan_and_ties_included():
    """The model-validity check picks the pipe with the larger inclination as np.argmax
    would: the first of equals, a NaN (a diverged state) counted as the largest."""
    import itertools

    from drillriser_ros.monitors.checks import _first_largest

    values = [0.0, 1.0, 2.0, float("nan"), -1.0]
    for n in (1, 2, 3):
        for combo in itertools.product(values, repeat=n):
            assert _first_largest(list(combo)) == int(np.argmax(combo)), combo
