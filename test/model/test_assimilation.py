"""The node-side monitors of the measured angles (monitors/assimilation.py), no ROS.

:class:`ModelVsMeasured`: residuals over a sliding window, the ``model_vs_measured`` levels
(STALE without or with old measurements, OK / WARN / ERROR on the window's mean residual).
:class:`CurrentEstimator` on the in-process executor (deterministic): the twin experiment
through the monitor (the engine's static angles at 1.0 m/s towards 30 deg fed to a case of
0.5 m/s towards 0 deg), the freeze on a stale measurement and the poor fit on a biased joint.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from drillriser_ros.assessments.current_estimate import ANGLE_NAMES, StaticAngles
from drillriser_ros.assessments.limits import ERROR, OK, STALE, WARN
from drillriser_ros.case import with_overrides
from drillriser_ros.io.case_file import load_case
from drillriser_ros.monitors.assimilation import (
    CurrentEstimator,
    InProcessExecutor,
    ModelVsMeasured,
    residual_fields,
    surface_velocity_from_profile,
)
from drillriser_ros.monitors.diagnostics import Status

COARSE_CASE = Path(__file__).resolve().parents[1] / "ros" / "cases" / "coarse_500m.yaml"
TRUE = (math.cos(math.radians(30.0)), math.sin(math.radians(30.0)))  # 1.0 m/s at 30 deg
OFFSET = (5.0, -3.0)  # [m]
OPERATING = {"riser_top_tension_ratio": 1.3, "drillstring_top_tension_ratio": 1.1,
             "weight_on_bit": 0.0}


def _make(name: str, level: int, message: str, kv: list) -> Status:
    return Status(f"drillriser: {name}", level, message, "test", tuple(kv))


def _values(s: Status) -> dict[str, str]:
    return dict(s.values)


def _angles(deg: tuple[float, float, float, float]) -> dict[str, float]:
    return {n: math.radians(d) for n, d in zip(ANGLE_NAMES, deg, strict=True)}


def test_residual_levels_follow_the_window_mean():
    mvm = ModelVsMeasured(warn_deg=0.5, error_deg=1.0, window=60.0, timeout=5.0)
    assert mvm.status(0.0)[0] == STALE  # nothing received
    model = np.radians([1.0, 0.5, 2.0, -1.0])
    for k in range(61):  # 60 s at 1 Hz, measured = model + 0.2 deg on the lower x angle
        mvm.observe(float(k), _angles((1.0, 0.5, 2.2, -1.0)), model, OFFSET)
    level, text, kv = mvm.status(60.0)
    assert level == OK, text
    assert float(dict(kv)["lower_flex_joint_x.mean_residual_deg"]) == pytest.approx(0.2)
    for k in range(61, 100):  # the residual grows to 0.8 deg: WARN once the mean passes 0.5
        mvm.observe(float(k), _angles((1.0, 0.5, 2.8, -1.0)), model, OFFSET)
    level, text, _ = mvm.status(99.0)
    assert level == WARN and "lower_flex_joint_x" in text, text
    for k in range(100, 170):  # 1.5 deg for a whole window: ERROR; the old samples have left
        mvm.observe(float(k), _angles((1.0, 0.5, 3.5, -1.0)), model, OFFSET)
    level, text, kv = mvm.status(169.0)
    assert level == ERROR, text
    assert int(dict(kv)["samples_in_window"]) == 61
    assert mvm.status(175.0)[0] == STALE  # 6 s without a measurement, timeout 5 s
    # an angle never measured stays out of the means
    partial = ModelVsMeasured()
    partial.observe(0.0, {"lower_flex_joint_x": 0.01}, model, OFFSET)
    mean, meas, _, _ = partial.means()
    assert np.isnan(meas[:2]).all() and np.isnan(mean[3])
    assert residual_fields(mean, {"lower_flex_joint_x": 0.01})["name"] == ["lower_flex_joint_x"]


def test_a_measured_profile_gives_the_laws_surface_velocity():
    # 1/7 power law: at 250 m depth in 500 m of water the factor is 0.5 ** (1/7)
    f = 0.5 ** (1.0 / 7.0)
    east, north = surface_velocity_from_profile([[400.0, 0.1, 0.0], [250.0, f, -f]], 500.0)
    assert (east, north) == pytest.approx((1.0, -1.0))
    assert surface_velocity_from_profile([], 500.0) is None


@pytest.fixture(scope="module")
def case_and_truth():
    case = with_overrides(load_case(COARSE_CASE), {"environment.current.surface_speed": 0.5,
                                                    "environment.current.direction": 0.0})
    model = StaticAngles(case)
    model.set_operating(riser_top_tension_ratio=OPERATING["riser_top_tension_ratio"],
                        drillstring_top_tension_ratio=OPERATING[
                            "drillstring_top_tension_ratio"],
                        weight_on_bit=OPERATING["weight_on_bit"])
    model.set_wind((0.0, 0.0))
    return case, model(TRUE, OFFSET), model(case_current(case), OFFSET)


def case_current(case) -> tuple[float, float]:
    c = case.environment.current
    return (c.surface_speed * math.cos(math.radians(c.direction)),
            c.surface_speed * math.sin(math.radians(c.direction)))


def _run(case, measured: np.ndarray, modelled: np.ndarray, until: float,
         bias_deg: float = 0.0) -> tuple[ModelVsMeasured, CurrentEstimator]:
    mvm = ModelVsMeasured()
    est = CurrentEstimator(case, period=10.0, min_span=30.0,
                           executor_factory=InProcessExecutor)
    est.report_compute_time = False
    meas = measured.copy()
    meas[0] += math.radians(bias_deg)
    for k in range(int(until) + 1):
        t = float(k)
        mvm.observe(t, dict(zip(ANGLE_NAMES, meas, strict=True)), modelled, OFFSET)
        est.poll(t, mvm, OPERATING, (0.0, 0.0))
    return mvm, est


def test_the_estimator_finds_the_true_current_within_two_minutes(case_and_truth):
    case, truth, modelled = case_and_truth
    mvm, est = _run(case, truth, modelled, 120.0)
    assert mvm.status(120.0)[0] == ERROR  # the case's current is wrong: the model disagrees
    e = est.estimate
    assert e is not None and not e.poor_fit
    assert e.speed == pytest.approx(1.0, rel=0.05)
    d = abs(e.direction_deg - 30.0) % 360.0
    assert min(d, 360.0 - d) <= 3.0
    assert est.usable() == pytest.approx(e.velocity)
    s = est.status(_make, 120.0)
    assert s.level == OK and "towards 30 deg" in s.message, s.message
    assert float(_values(s)["speed_m_s"]) == pytest.approx(e.speed)
    # the measurement stops: the estimate freezes and says so, and is still the one to use
    est.poll(130.0, mvm, OPERATING, (0.0, 0.0))
    s = est.status(_make, 130.0)
    assert s.level == STALE and s.message.startswith("frozen"), s.message
    assert est.usable() == pytest.approx(e.velocity)
    fits = est.fits
    est.poll(200.0, mvm, OPERATING, (0.0, 0.0))
    assert est.fits == fits  # nothing new fitted on a stale window


def test_a_biased_joint_gives_a_poor_fit_warn_and_no_usable_estimate(case_and_truth):
    case, truth, modelled = case_and_truth
    _, est = _run(case, truth, modelled, 60.0, bias_deg=0.5)
    s = est.status(_make, 60.0)
    assert s.level == WARN and "poor fit" in s.message, s.message
    assert est.usable() is None
    assert _values(s).get("suspect") == "upper_flex_joint_x"


def test_no_estimate_before_the_window_covers_min_span(case_and_truth):
    case, truth, modelled = case_and_truth
    _, est = _run(case, truth, modelled, 20.0)
    s = est.status(_make, 20.0)
    assert est.estimate is None and s.level == STALE, s.message


def test_inclinometers_along_the_riser_against_the_model():
    """Inclinometer rows at the model's own inclinations agree (residual 0 to round-off);
    a 0.8 deg offset on one of them is a WARN that names it; between node levels the model
    is interpolated linearly in slope."""
    from drillriser_ros.assessments.limits import OK, WARN
    from drillriser_ros.engine.twin import Twin
    from drillriser_ros.io.case_file import load_case
    from drillriser_ros.monitors.assimilation import ModelVsMeasured, model_inclinations

    case = load_case(None, {"water_depth": 500.0, "mesh.element_length": 25.0,
                            "environment.current.surface_speed": 0.8})
    snap = Twin(case).snapshot()
    span = snap.riser_span
    z, slope = snap.z[span], snap.riser.slope[span]
    k = [2, 7, 12]
    rows = np.column_stack([z[k], np.arctan(slope[k])])
    w = ModelVsMeasured()
    for t in range(10):
        res = w.observe_inclinations(float(t), rows, snap)
        assert np.abs(res).max() < 1e-12
    level, message, kv = w.status(9.5)
    assert level == OK, message
    keys = dict(kv)
    z7 = round(float(z[7]), 2)  # heights are grouped to 1 cm
    assert f"inclinometer_z{z7:g}m.mean_residual_x_deg" in keys
    biased = rows.copy()
    biased[1, 2] += np.radians(0.8)
    for t in range(10, 80):
        w.observe_inclinations(float(t), biased, snap)
    level, message, _ = w.status(79.5)
    assert level == WARN and f"inclinometer at z = {z7:g} m y +0.8 deg" in message, message
    mid = 0.5 * (z[3] + z[4])
    want = np.arctan(0.5 * (slope[3] + slope[4]))
    np.testing.assert_allclose(model_inclinations(snap, [mid])[0], want, rtol=1e-12)


def test_the_two_measured_streams_do_not_reset_each_other():
    """Joint angles (stamped by their sensor) and inclinometer rows (stamped at arrival) come
    in any order within a tick: an inclinometer sample older than the last joint sample is
    no reason to drop the joint window, and the reverse."""
    from drillriser_ros.engine.twin import Twin
    from drillriser_ros.io.case_file import load_case
    from drillriser_ros.monitors.assimilation import ModelVsMeasured

    case = load_case(None, {"water_depth": 500.0, "mesh.element_length": 50.0})
    snap = Twin(case).snapshot()
    w = ModelVsMeasured()
    for t in range(20):
        w.observe(t + 0.3, {"upper_flex_joint_x": 0.01}, np.zeros(4), (0.0, 0.0))
        w.observe_inclinations(float(t), [(100.0, 0.0, 0.0)], snap)
    assert len(w.samples) == 20 and len(w.inclinations) == 20
    w.observe(5.0, {"upper_flex_joint_x": 0.01}, np.zeros(4), (0.0, 0.0))  # really out of order
    assert len(w.samples) == 1 and len(w.inclinations) == 20
