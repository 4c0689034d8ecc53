"""Drift-off and drive-off (assessments/vessel_drift.py): the free vessel against the closed
form, the riser's force by equilibrium, POD and red against the EDS time, the operational
case against the stroke limit, and the statics along the path against a dynamic twin."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from drillriser_ros.assessments import operability as op
from drillriser_ros.assessments import vessel_drift as vd
from drillriser_ros.assessments.limits import Limits
from drillriser_ros.engine.twin import Twin
from drillriser_ros.io.case_file import load_case

ROOT = Path(__file__).resolve().parents[2]
OPERATIONAL = ROOT / "config" / "cases" / "deepwater_2000m_operational.yaml"
COARSE = ROOT / "test" / "ros" / "cases" / "coarse_500m.yaml"
#: The coarse 500 m case made drillable (its paper tension ratio 1.2 is below the API
#: minimum at zero offset).
DRILLABLE = {"riser.top_tension_ratio": 2.0}


@pytest.fixture(scope="module")
def coarse_twin() -> Twin:
    return Twin(load_case(COARSE, DRILLABLE))


def test_free_vessel_under_a_constant_force_against_the_closed_form():
    """Riser force off, no velocity-dependent loads: x = F t^2 / (2 (M + A)). RK4 integrates
    a constant acceleration exactly, so the tolerance is round-off (1e-9 relative)."""
    case = load_case(OPERATIONAL, {"vessel.wind_coefficient": 0.0,
                                   "vessel.current_coefficient": 0.0})
    loads = vd.hull_loads(case, "drive", 12.0, 0.7, 3.0)
    v = case.vessel
    force = v.wave_drift_coefficient * 3.0 ** 2 + v.max_thrust
    assert loads.mass == v.mass + v.added_mass and loads.steady == pytest.approx(force)
    t, s, _ = vd.integrate(loads, np.zeros_like, 1, 300.0, 1.0)
    np.testing.assert_allclose(s[:, 0], force * t ** 2 / (2 * loads.mass), rtol=1e-9,
                               atol=1e-9)
    # the loads by hand (bow-on wind and current, relative velocities)
    v = load_case(OPERATIONAL).vessel
    full = vd.hull_loads(load_case(OPERATIONAL), "drift", 12.0, 0.7, 3.0)
    hand = (0.5 * vd.AIR_DENSITY * v.wind_coefficient * v.wind_area * (12.0 - 0.3) ** 2
            + 0.5 * 1050.0 * v.current_coefficient * v.current_area * (0.7 - 0.3) ** 2
            + v.wave_drift_coefficient * 9.0)
    assert full.force(0.3) == pytest.approx(hand, rel=1e-12)


def test_early_drive_off_follows_the_free_vessel(coarse_twin):
    """Before the riser's restoring force matters (the first 10 s of a drive-off, 1.4 m of
    travel), the distance is (F_hull(0) + F_riser(0)) t^2 / (2 (M + A)) within 1 %."""
    circle = vd.drift_circle(coarse_twin, Limits(), op.Operability(), mode="drive",
                             headings=4)
    run = circle.runs[0]
    probe = op.StaticProbe(coarse_twin)
    f0 = vd.static_point(probe, Limits(), np.zeros(2)).force[0] + circle.loads.force(0.0)
    k = int(np.searchsorted(run.time, 10.0))
    expected = f0 * run.time[:k + 1] ** 2 / (2 * circle.loads.mass)
    np.testing.assert_allclose(run.distance[1:k + 1], expected[1:], rtol=0.01)


def test_riser_force_on_the_vessel_by_equilibrium():
    """Riser alone: the force on the vessel (the reaction K u - f at the vessel's dofs) is
    the current's drag on the riser less the horizontal force on the stack (H of
    assessments/stack.py). The post-processed H (a shear constant per element) converges
    to it as the mesh is refined: on 5 m elements within 0.5 %; the reaction itself moves
    by under 0.1 % between 25 m and 5 m elements."""
    from drillriser_ros.assessments.stack import stack_moments

    forces = {}
    for element in (25.0, 5.0):
        case = load_case(COARSE, {**DRILLABLE, "drillstring.enabled": False,
                                  "mesh.element_length": element})
        probe = op.StaticProbe(Twin(case))
        for offset in ((0.0, 0.0), (20.0, 5.0), (50.0, 0.0)):
            pt = vd.static_point(probe, Limits(), np.array(offset))
            forces[element, offset] = pt.force
            if element == 5.0:
                snap = probe.solve(offset)
                span = snap.riser_span
                drag = np.trapezoid(snap.riser_load[span], snap.z[span], axis=0)
                h = stack_moments(case, snap).horizontal_force
                np.testing.assert_allclose(pt.force, drag - h,
                                           atol=0.005 * np.hypot(*pt.force))
    for offset in ((0.0, 0.0), (20.0, 5.0), (50.0, 0.0)):
        f = forces[5.0, offset]
        np.testing.assert_allclose(forces[25.0, offset], f, atol=1e-3 * np.hypot(*f))


def test_pod_fixed_and_red_earlier_as_the_disconnect_time_grows(coarse_twin):
    runs = [vd.drift_circle(coarse_twin, Limits(),
                            op.Operability(disconnect_time=eds, warning_time=10.0),
                            mode="drive", headings=2).runs
            for eds in (10.0, 25.0, 40.0)]
    for k in range(2):
        pods = [r[k].pod_time for r in runs]
        reds = [r[k].red_time for r in runs]
        assert math.isfinite(pods[0]) and pods[0] > 40.0
        assert pods[0] == pods[1] == pods[2]
        assert reds[0] > reds[1] > reds[2]
        np.testing.assert_allclose(reds, [pods[0] - 10.0, pods[0] - 25.0, pods[0] - 40.0])
        yel = [r[k].yellow_time for r in runs]
        np.testing.assert_allclose(yel, np.array(reds) - 10.0)
        assert [r[k].red_offset for r in runs] == sorted(r[k].red_offset for r in runs)[::-1]


def test_no_pod_within_the_horizon_is_said(coarse_twin):
    """No wind, no waves: the riser holds the drifting vessel a few metres off; no number."""
    circle = vd.drift_circle(coarse_twin, Limits(), op.Operability(drift_horizon=600.0),
                             mode="drift", headings=4)
    for run in circle.runs:
        assert run.governing == vd.NO_POD and math.isnan(run.pod_time)
        assert math.isnan(run.red_time) and math.isnan(run.yellow_offset)
        assert run.note.startswith("no point of disconnect within 600 s")


def test_red_and_yellow_never_before_the_start():
    t = np.arange(0.0, 61.0)
    offset = 0.05 * t ** 2
    u = {"stroke": offset / 100.0}  # POD at 44.7 s
    pod, at, name, red, red_at, yel, yel_at, note = vd.points(t, offset, u, 60.0, 90.0,
                                                              600.0)
    assert name == "stroke" and pod == pytest.approx(math.sqrt(2000.0), abs=0.05)
    assert red == 0.0 and yel == 0.0 and red_at == 0.0 and "red at the start" in note


def test_operational_drift_off_red_inside_the_stroke_limit():
    """The operational case: the down-stroke governs the POD at every heading, the POD lies
    on the watch circle's non-drilling limit (0.25 m bracket + 10 m grid: 1 m) and the red
    offset inside it."""
    case = load_case(OPERATIONAL)
    twin = Twin(case)
    settings = op.Operability(headings=4)
    circle = op.watch_circle(twin, Limits(), settings)
    drift = vd.drift_circle(twin, Limits(), settings, mode="drift")
    for k, run in enumerate(drift.runs):
        assert run.governing == "stroke" == circle.non_drilling_governing[k]
        assert run.pod_offset == pytest.approx(circle.non_drilling[k], abs=1.0)
        assert run.red_offset < run.pod_offset - 5.0 and 300.0 < run.pod_time < 1000.0
        assert run.yellow_offset < run.red_offset
    assert drift.runs[0].pod_time < drift.runs[2].pod_time  # downstream first


def test_statics_along_the_path_against_a_dynamic_twin():
    """A twin stepped along the drift path (coarse case, 25 m/s wind): at the static POD the
    governing check's dynamic utilisation is below the static 1.0 (the riser lags behind
    the vessel and sees its own drag), by less than 25 %: the statics reach the limit first.
    docs/operability.md quotes the numbers of this comparison and of the operational case."""
    case = load_case(COARSE, {**DRILLABLE, "environment.wind.speed": 25.0,
                              "vessel.max_speed": 10.0})
    run = vd.drift_circle(Twin(case), Limits(), op.Operability(), mode="drift",
                          headings=4).runs[0]
    assert math.isfinite(run.pod_time)
    dyn = Twin(case, start_static=True)
    lims = replace(Limits(), mode=vd.POD_MODE)
    ctx = op.check_context(case, dyn.structure, lims)
    dt = case.time.step
    while dyn.time < run.pod_time - 0.5 * dt:
        t_next = dyn.time + dt
        dyn.set_inputs(vessel_offset=(float(np.interp(t_next, run.time, run.distance)), 0.0))
        dyn.step(dt)
    u = op.check_utilisations(case, dyn.snapshot(), ctx, lims)[run.governing]
    assert 0.75 < u < 1.0, u


def test_drive_off_dynamics_reach_a_limit_before_the_statics():
    """A known limit of the statics along the path: in a drive-off at full thrust (3 m/s on
    the coarse case) the riser lags behind the vessel and the twin stepped along the same
    path exceeds a limit (the upper flex joint) before the static POD. docs/operability.md
    ("Statics along the path") quotes the operational case: dynamic POD 70 s (upper flex
    joint) against the static 86 s (stroke)."""
    case = load_case(COARSE, {**DRILLABLE, "vessel.max_speed": 10.0})
    run = vd.drift_circle(Twin(case), Limits(), op.Operability(), mode="drive",
                          headings=4).runs[0]
    dyn = Twin(case, start_static=True)
    lims = replace(Limits(), mode=vd.POD_MODE)
    ctx = op.check_context(case, dyn.structure, lims)
    dt = case.time.step
    first = None
    while dyn.time < run.pod_time - 0.5 * dt and first is None:
        t_next = dyn.time + dt
        dyn.set_inputs(vessel_offset=(float(np.interp(t_next, run.time, run.distance)), 0.0))
        dyn.step(dt)
        u = op.check_utilisations(case, dyn.snapshot(), ctx, lims)
        name = max(u, key=lambda k: u[k])
        if u[name] >= 1.0:
            first = (dyn.time, name)
    assert first is not None and first[0] < run.pod_time - 5.0, (first, run.pod_time)
    assert first[1].startswith("upper_flex_joint")


def test_a_failed_static_solve_on_the_grid_counts_as_beyond_every_limit(coarse_twin,
                                                                        monkeypatch):
    """A solve that fails at the third grid point ends the track there: POD just after the
    second point (within the 1 s step's travel: the utilisation jumps to 1000 there),
    governed by ``static_solve_failed``."""
    probe = op.StaticProbe(coarse_twin)
    real = probe.solve
    step = vd.GRID_STEP_FRACTION * coarse_twin.case.water_depth

    def solve(offset, guess=None):
        if np.hypot(*offset) > 1.5 * step:
            raise op.StepFailed("no equilibrium (test)")
        return real(offset, guess)

    monkeypatch.setattr(probe, "solve", solve)
    run = vd.drift_circle(coarse_twin, Limits(), op.Operability(), mode="drive",
                          headings=1, probe=probe).runs[0]
    assert run.governing == op.SOLVE_FAILED
    assert 0.8 * step < run.pod_offset < 1.2 * step
