"""The ``model_validity`` check: WARN while the largest inclination passes the angle where the
small-rotation theory errs by more than 1 % (test/verification/test_elastica.py)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from drillriser_ros.assessments.limits import (
    MODEL_VALIDITY_ANGLE,
    OK,
    WARN,
    Limits,
    model_validity_summary,
)
from drillriser_ros.commands.static import static_summary
from drillriser_ros.engine.analysis import solve_static
from drillriser_ros.io.case_file import load_case
from drillriser_ros.monitors.checks import model_validity_status
from drillriser_ros.monitors.safety import SafetyMonitor


@pytest.fixture(scope="module")
def snap():
    return solve_static(load_case(overrides={"water_depth": 500.0,
                                             "mesh.element_length": 25.0}))[1]


def _tilted(snap, angle: float):
    """``snap`` with every slope scaled so the largest inclination is ``angle`` [rad]."""
    rot = max(snap.riser.rotation.max(), snap.drillstring.rotation.max())
    k = math.tan(angle) / math.tan(rot)
    riser = dataclasses.replace(snap.riser, slope=snap.riser.slope * k)
    ds = dataclasses.replace(snap.drillstring, slope=snap.drillstring.slope * k)
    return dataclasses.replace(snap, riser=riser, drillstring=ds)


def test_warn_past_the_validity_angle_with_hysteresis(snap):
    lim = Limits()
    limit = lim.model_validity_angle
    assert limit == MODEL_VALIDITY_ANGLE
    below = model_validity_status(_tilted(snap, 0.9 * limit), lim)
    above = model_validity_status(_tilted(snap, 1.01 * limit), lim)
    assert below.level == OK and above.level == WARN
    assert above.value == pytest.approx(1.01 * limit, rel=1e-9)
    assert above.name == "model_validity" and above.unit == "rad"
    assert "small-rotation" in above.message
    # just below the limit a WARN holds (hysteresis), further down it clears
    held = model_validity_status(_tilted(snap, (1 - lim.hysteresis_fraction / 2) * limit), lim,
                                 previous=WARN)
    cleared = model_validity_status(_tilted(snap, 0.9 * limit), lim, previous=WARN)
    assert held.level == WARN and cleared.level == OK
    # never ERROR, however far outside
    assert model_validity_status(_tilted(snap, math.radians(60)), lim).level == WARN


def test_monitor_reports_model_validity_with_a_parameter_angle(snap):
    """The check is one of the monitor's (so the node publishes `drillriser: model_validity`)
    and its angle is a limit parameter."""
    assert "model_validity" in SafetyMonitor.CHECKS
    case = load_case(overrides={"water_depth": 500.0, "mesh.element_length": 25.0})
    small = math.radians(1.0)
    mon = SafetyMonitor(case, Limits(model_validity_angle=small), np.ones(snap.z.size))
    res = {r.name: r for r in mon.evaluate(snap, 1e6)}
    assert res["model_validity"].level == (WARN if snap.riser.rotation.max() > small else OK)
    assert res["model_validity"].limit == small


def test_offline_summary_field():
    """The paper's 2000 m case inclines the riser ~24 deg above the lower flex joint: the
    static summary says the answer is outside the 1 % theory."""
    case = load_case()
    _, s = solve_static(case)
    out = static_summary(case, s)["model_validity"]
    assert out["status"] == "warn"
    assert out["riser_max_inclination_deg"] > math.degrees(MODEL_VALIDITY_ANGLE)
    assert out["validity_angle_deg"] == pytest.approx(math.degrees(MODEL_VALIDITY_ANGLE))
    ok = model_validity_summary(math.radians(3.0), math.radians(4.0))
    assert ok["status"] == "ok" and ok["drillstring_max_inclination_deg"] == pytest.approx(4.0)
