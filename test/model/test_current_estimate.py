"""The twin experiment of the current estimator (assessments/current_estimate.py), no ROS.

The engine's own static angles at a known current (1.0 m/s travelling at 30 deg) are fed as
measurements to an estimator whose case says 0.5 m/s at 0 deg; the fit must find the known
current back (exactly without noise; within the noise's reach with it) and must call a
biased sensor a poor fit rather than return a confident wrong current.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from drillriser_ros.assessments.current_estimate import (
    ANGLE_NAMES,
    StaticAngles,
    estimate_current,
    speed_direction_covariance,
)
from drillriser_ros.case import with_overrides
from drillriser_ros.io.case_file import load_case

COARSE_CASE = Path(__file__).resolve().parents[1] / "ros" / "cases" / "coarse_500m.yaml"
#: The known current: 1.0 m/s travelling at 30 deg (east, north) [m/s].
TRUE_SPEED = 1.0
TRUE_DIRECTION_DEG = 30.0
TRUE_CURRENT = (TRUE_SPEED * math.cos(math.radians(TRUE_DIRECTION_DEG)),
                TRUE_SPEED * math.sin(math.radians(TRUE_DIRECTION_DEG)))
#: The vessel offset of the experiment (east, north) [m]: known to the estimator.
OFFSET = (5.0, -3.0)


@pytest.fixture(scope="module")
def model() -> StaticAngles:
    case = with_overrides(load_case(COARSE_CASE), {"environment.current.surface_speed": 0.5,
                                                    "environment.current.direction": 0.0})
    return StaticAngles(case)


@pytest.fixture(scope="module")
def truth(model: StaticAngles) -> np.ndarray:
    return model(TRUE_CURRENT, OFFSET)


def _case_guess(model: StaticAngles) -> tuple[float, float]:
    c = model.twin.case.environment.current
    d = math.radians(c.direction)
    return c.surface_speed * math.cos(d), c.surface_speed * math.sin(d)


def _direction_error(a: float, b: float) -> float:
    d = abs(a - b) % 360.0
    return min(d, 360.0 - d)


def test_twin_experiment_without_noise(model, truth):
    """From the case's 0.5 m/s at 0 deg to the true current: within 5 % in speed and 3 deg
    in direction (in fact to the solver's tolerance), and a fit RMS of nothing."""
    assert _case_guess(model) == pytest.approx((0.5, 0.0))
    est = estimate_current(model, truth, OFFSET, guess=_case_guess(model))
    assert abs(est.speed - TRUE_SPEED) / TRUE_SPEED < 0.05
    assert _direction_error(est.direction_deg, TRUE_DIRECTION_DEG) < 3.0
    # the tolerance actually reached: the static solves converge far below these
    assert est.speed == pytest.approx(TRUE_SPEED, abs=1e-4)
    assert est.direction_deg == pytest.approx(TRUE_DIRECTION_DEG, abs=1e-2)
    assert est.fit_rms_deg < 1e-4 and not est.poor_fit and est.used == 4
    assert est.speed_std < 0.02 and est.direction_std_deg < 1.0


def test_twin_experiment_with_noise(model, truth):
    """0.05 deg of noise on every angle: within 10 % in speed and direction (3 deg) on
    each of 12 draws, never a poor fit, and the scatter of the draws agrees with the
    uncertainty the fit reports (within a factor of 2.5: 12 draws)."""
    rng = np.random.default_rng(20261223)
    speeds, dirs, stds = [], [], []
    for _ in range(12):
        meas = truth + math.radians(0.05) * rng.standard_normal(4)
        est = estimate_current(model, meas, OFFSET, guess=_case_guess(model))
        assert abs(est.speed - TRUE_SPEED) / TRUE_SPEED < 0.10
        assert _direction_error(est.direction_deg, TRUE_DIRECTION_DEG) < 3.0
        assert not est.poor_fit, est.note
        speeds.append(est.speed)
        dirs.append(est.direction_deg)
        stds.append((est.speed_std, est.direction_std_deg))
    speed_std, dir_std = np.mean(stds, axis=0)
    assert np.std(speeds) < 2.5 * speed_std and np.std(speeds) > speed_std / 2.5
    assert np.std(dirs) < 2.5 * dir_std and np.std(dirs) > dir_std / 2.5


@pytest.mark.parametrize("biased", ANGLE_NAMES)
def test_a_biased_joint_gives_a_poor_fit_naming_it(model, truth, biased):
    """A 0.5 deg bias on one angle: no current explains it, the fit says poor fit, and
    leaving each angle out in turn finds the biased one."""
    meas = truth.copy()
    meas[ANGLE_NAMES.index(biased)] += math.radians(0.5)
    est = estimate_current(model, meas, OFFSET, guess=_case_guess(model))
    assert est.poor_fit
    assert est.fit_rms_deg > 0.1
    assert est.note.startswith("poor fit")
    assert est.suspect == biased and biased in est.note
    assert math.degrees(est.suspect_rms) < 1e-3


def test_a_stuck_sensor_gives_a_poor_fit(model, truth):
    """A lower joint whose x angle reads 0 (stuck): a poor fit naming it."""
    meas = truth.copy()
    meas[2] = 0.0
    est = estimate_current(model, meas, OFFSET, guess=_case_guess(model))
    assert est.poor_fit and est.suspect == "lower_flex_joint_x"


def test_a_wrong_top_tension_is_a_poor_fit_not_a_confident_current(model, truth):
    """Angles of a riser at a top tension ratio of 1.5 fitted by a model at the case's 1.2
    (a 25 % error): no current explains them; the poor fit names its largest residual. An
    8 % error (1.3) stays inside the noise and moves the speed by 4 % (docs/assimilation.md)."""
    case = model.twin.case
    assert case.riser.top_tension_ratio == pytest.approx(1.2)
    tense = StaticAngles(case)
    tense.set_operating(riser_top_tension_ratio=1.5)
    est = estimate_current(model, tense(TRUE_CURRENT, OFFSET), OFFSET, guess=_case_guess(model))
    assert est.poor_fit and est.note.startswith("poor fit"), est.note
    assert est.worst_angle()[0] in est.note
    tense.set_operating(riser_top_tension_ratio=1.3)
    est = estimate_current(model, tense(TRUE_CURRENT, OFFSET), OFFSET, guess=_case_guess(model))
    assert not est.poor_fit
    assert est.speed == pytest.approx(0.96 * TRUE_SPEED, abs=0.01)  # a tauter riser: less current


def test_one_joint_is_enough_but_cannot_see_a_bias(model, truth):
    """The upper joint alone (two angles, two unknowns) finds the current, and says a bias
    would not show."""
    meas = truth.copy()
    meas[2:] = math.nan
    est = estimate_current(model, meas, OFFSET, guess=_case_guess(model))
    assert est.used == 2
    assert est.speed == pytest.approx(TRUE_SPEED, abs=1e-3)
    assert "bias cannot be seen" in est.note
    with pytest.raises(ValueError, match="at least 2"):
        estimate_current(model, [truth[0], math.nan, math.nan, math.nan], OFFSET)


def test_a_prior_pulls_a_noisy_fit(model, truth):
    """An ADCP prior at the true current with a small standard deviation narrows the
    reported uncertainty."""
    meas = truth + math.radians(0.05) * np.random.default_rng(7).standard_normal(4)
    free = estimate_current(model, meas, OFFSET, guess=_case_guess(model))
    held = estimate_current(model, meas, OFFSET, guess=_case_guess(model),
                            prior=TRUE_CURRENT, prior_std=0.005)
    assert held.speed_std < free.speed_std
    assert abs(held.speed - TRUE_SPEED) <= abs(free.speed - TRUE_SPEED) + 1e-6


def test_speed_direction_covariance_matches_finite_differences():
    """The polar map's Jacobian against a finite-difference one (1e-6 m/s steps)."""
    v = np.array([0.8, 0.45])
    cov = np.array([[4e-4, 1e-4], [1e-4, 9e-4]])

    def polar(x):
        return np.array([math.hypot(*x), math.degrees(math.atan2(x[1], x[0]))])

    h = 1e-6
    g = np.column_stack([(polar(v + h * e) - polar(v - h * e)) / (2 * h) for e in np.eye(2)])
    np.testing.assert_allclose(speed_direction_covariance(v, cov), g @ cov @ g.T, rtol=1e-6)
