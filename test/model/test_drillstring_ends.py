"""The drillstring's path through the flex joints (rig ends), the graded mesh and its
convergence, the bores as contact gaps, and the flex-joint bore contact in the alarms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drillriser_ros.assessments.limits import Limits
from drillriser_ros.case import with_overrides
from drillriser_ros.engine import Twin
from drillriser_ros.engine.analysis import solve_static
from drillriser_ros.engine.assembly import DISP, DRILLSTRING, RISER, SLOPE, X, Y, assemble
from drillriser_ros.engine.ends import (
    contact_gaps,
    drillstring_path,
    grading_parameters,
    node_levels,
)
from drillriser_ros.io.case_file import load_case
from drillriser_ros.monitors.checks import flex_joint_bores
from drillriser_ros.monitors.safety import SafetyMonitor


@pytest.fixture(scope="module")
def paper_static():
    """Static maxima of the 2000 m paper case at 10, 5 and 2.5 m mean element length."""
    out = {}
    for h in (10.0, 5.0, 2.5):
        _, snap = solve_static(load_case(overrides={"mesh.element_length": h}))
        out[h] = snap
    return out


def test_node_levels_keep_the_riser_count_and_reach_the_far_ends():
    """The riser span keeps L / element_length elements (the uniform mesh's node count);
    the levels run from -(stack + casing) to L + floor height; the element length is
    h_0 = fraction x mean at both flex joints and grows by at most the growth rate."""
    case = load_case()
    z, i0, i1 = node_levels(case)
    ds = case.drillstring
    assert i1 - i0 == 200
    assert z[i0] == 0.0 and z[i1] == case.water_depth
    assert z[0] == pytest.approx(-(ds.stack_height + ds.casing_length))
    assert z[-1] == pytest.approx(case.water_depth + ds.floor_height)
    h = np.diff(z)
    assert np.all(h > 0)
    h0, _ = grading_parameters(2000.0, 200, case.mesh.joint_element_fraction, case.mesh.growth)
    assert h0 == pytest.approx(0.02 * 10.0)
    assert h[i0] == pytest.approx(h0, rel=0.1) and h[i1 - 1] == pytest.approx(h0, rel=0.1)
    # neighbouring elements differ by at most (1 + growth x h): a smooth grading
    ratio = h[1:] / h[:-1]
    assert np.all(np.maximum(ratio, 1 / ratio) <= 1 + case.mesh.growth * h[:-1].max() + 1e-9)
    # paper ends: no extensions; uniform on request
    zp, j0, j1 = node_levels(with_overrides(case, {"drillstring.end_condition": "paper",
                                                   "mesh.joint_element_fraction": 1.0}))
    np.testing.assert_allclose(zp, np.linspace(0, 2000, 201))
    assert (j0, j1) == (0, 200)


def test_bores_are_the_contact_gaps():
    """Riser annulus on [0, L]; BOP/wellhead bore below, casing below the wellhead, diverter
    above L: G = (bore - OD) / 2 per node, handed to the contact units."""
    case = load_case()
    tw = Twin(case, start_static=False)
    s = tw.structure
    od = case.drillstring.outer_diameter
    ds = case.drillstring
    riser_id = case.riser.outer_diameter - 2 * case.riser.wall_thickness
    expect = np.full(s.nodes, (riser_id - od) / 2)
    expect[s.z < 0] = (ds.stack_bore - od) / 2
    expect[s.z < -ds.stack_height] = (ds.casing_bore - od) / 2
    expect[s.z > case.water_depth] = (ds.diverter_bore - od) / 2
    np.testing.assert_allclose(contact_gaps(case, s.z), expect, rtol=1e-15)
    np.testing.assert_allclose(tw.forces_model.contact.gap, expect, rtol=1e-15)
    assert s.gap == pytest.approx((riser_id - od) / 2)


def test_end_conditions_of_both_pipes():
    """Riser: housings beyond the joints fixed (stack) or with the vessel (diverter), slopes
    0; its flex joints on [0, L]. Drillstring: far ends on the well / derrick axis and
    vertical; the bit excitation at the lower far end."""
    case = load_case(overrides={"vessel.offset_x": 30.0, "vessel.offset_y": -10.0})
    tw = Twin(case)
    s, u = tw.structure, tw.state.u
    top = s.riser_last
    for comp, off in ((X, 30.0), (Y, -10.0)):
        r_disp = u[s.dof(RISER, comp, DISP)]
        r_slope = u[s.dof(RISER, comp, SLOPE)]
        assert np.all(r_disp[:s.riser_first + 1] == 0.0)
        np.testing.assert_allclose(r_disp[top:], off, rtol=1e-12)
        assert np.all(r_slope[:s.riser_first] == 0.0) and np.all(r_slope[top + 1:] == 0.0)
        d_disp = u[s.dof(DRILLSTRING, comp, DISP)]
        d_slope = u[s.dof(DRILLSTRING, comp, SLOPE)]
        assert d_disp[-1] == pytest.approx(off) and d_slope[-1] == 0.0
        assert d_disp[0] == 0.0 and d_slope[0] == 0.0  # static: the bit ramp starts at zero
    snap = tw.snapshot()
    # the flex-joint angles are the riser's slopes at z = 0 and z = L, not at the far ends
    np.testing.assert_array_equal(snap.upper_joint, snap.riser.slope[top])
    np.testing.assert_array_equal(snap.lower_joint, snap.riser.slope[s.riser_first])
    assert snap.lower_joint_angle > math.radians(5)
    np.testing.assert_allclose(snap.vessel_offset, [30.0, -10.0])
    # the riser carries no stress at the housings
    outside = np.ones(s.nodes, bool)
    outside[s.riser_span] = False
    assert np.all(snap.riser.von_mises[outside] == 0.0)
    # the bit moves the lower far end once the ramp has started
    for _ in range(20):
        tw.step()
    assert abs(tw.state.u[s.dof(DRILLSTRING, X, DISP)[0]]) > 0.0


def test_paper_end_condition_reproduces_the_paper_reading():
    """end_condition = paper on a uniform 10 m mesh is the earlier model: the drillstring
    clamped vertical at both flex joints, 1337 MPa at the wellhead node, riser 489.5 MPa,
    139.0 m (docs/validation.md; module mass does not change a static answer)."""
    case = load_case(overrides={"drillstring.end_condition": "paper",
                                "mesh.joint_element_fraction": 1.0})
    assert drillstring_path(case).bottom == 0.0
    _, snap = solve_static(case)
    assert snap.drillstring.von_mises.max() == pytest.approx(1337.3e6, rel=1e-3)
    assert snap.riser.von_mises.max() == pytest.approx(489.5e6, rel=1e-3)
    assert snap.riser.deflection.max() == pytest.approx(138.97, rel=1e-3)


def test_riser_von_mises_converges_with_the_graded_mesh(paper_static):
    """Maximum riser von Mises (at the lower flex joint): <= 2 % change from 10 m to 5 m mean
    element length (uniform mesh: 489 -> 477 MPa, 2.5 %). Measured 493.06 -> 493.21 MPa."""
    a, b = (paper_static[h].riser.von_mises.max() for h in (10.0, 5.0))
    assert abs(a / b - 1) <= 0.02
    z = paper_static[10.0].z
    assert z[np.argmax(paper_static[10.0].riser.von_mises)] == 0.0


def test_drillstring_von_mises_converges_with_the_graded_mesh(paper_static):
    """Maximum drillstring von Mises, flex joints included: <= 2 % change 10 -> 5 m and
    5 -> 2.5 m (paper ends: 1337 -> 2184 MPa and growing). Measured 775.2 / 767.5 /
    764.5 MPa, at the upper flex joint (the string bent through the 8 deg joint)."""
    vm = {h: s.drillstring.von_mises.max() for h, s in paper_static.items()}
    assert abs(vm[10.0] / vm[5.0] - 1) <= 0.02
    assert abs(vm[5.0] / vm[2.5] - 1) <= 0.02
    s = paper_static[2.5]
    assert abs(s.z[np.argmax(s.drillstring.von_mises)] - 2000.0) <= 2.0


def test_flex_joint_bore_contact_is_reported_and_feeds_the_contact_alarm(paper_static):
    """The drillstring bears on both flex-joint bores; the force there (sum over +/- 2 m)
    converges with the mesh (upper 89.2 kN at 10 and 5 m, within 1 %) and is in the
    contact check's key/values and message; the wear accumulates there too."""
    forces = {}
    for h, snap in paper_static.items():
        trib = np.ones(snap.z.size)
        forces[h] = flex_joint_bores(snap, trib)
    for name in ("lower", "upper"):
        f = [forces[h][f"{name}_flex_joint_contact_force_N"] for h in (10.0, 5.0, 2.5)]
        assert f[0] > 1e3
        assert abs(f[0] / f[1] - 1) <= 0.03 and abs(f[1] / f[2] - 1) <= 0.03
    case = load_case()
    tw = Twin(case)
    s = tw.structure
    mon = SafetyMonitor(case, Limits(), s.tributary)
    snap = tw.snapshot()
    slip = np.full(s.nodes, 0.5)
    mon.observe(snap, 1.0, slip)
    res = {r.name: r for r in mon.evaluate(snap, tw.riser_top_tension,
                                           s.drillstring_tension.weight,
                                           s.drillstring.bending_stiffness)}
    extra = dict(res["contact"].extra)
    assert extra["upper_flex_joint_contact_force_N"] == pytest.approx(
        forces[10.0]["upper_flex_joint_contact_force_N"], rel=1e-9)
    assert "flex-joint bores" in res["contact"].message
    wear = dict(res["contact_wear"].extra)
    zone = np.abs(s.z - 2000.0) <= 2.0
    expect = np.max(case.contact.friction * snap.contact_force[zone] * 0.5 / s.tributary[zone])
    assert wear["upper_flex_joint_wear_J_per_m"] == pytest.approx(expect, rel=1e-12)
    # the drillstring stress alarm reports where the string bends: at a flex joint
    assert "flex joint" in res["drillstring_von_mises"].message


def test_riser_alone_keeps_the_riser_span():
    """Without drillstring there are no extensions: the riser-alone model is unchanged."""
    case = load_case(overrides={"drillstring.enabled": False})
    s = assemble(case)
    assert s.z[0] == 0.0 and s.z[-1] == 2000.0 and s.riser_first == 0
    assert s.riser_last == s.nodes - 1


def test_drillstring_stress_alarm_is_quiet_within_the_api_angles_and_on_beyond():
    """An alarm you can trust: with a 0.5 m/s current the flex joints stay within the API
    4 deg (1.5 / 2.6 deg) and the drillstring alarm is OK (293 MPa vs 0.9 x 517 MPa); in the
    paper's 1.35 m/s case (8.2 / 14.3 deg) it is ERROR with the real bending at the upper
    flex joint (775 MPa). With the paper's ends the mild case read 260 MPa, so the new ends
    do not make the alarm noisier."""
    from drillriser_ros.assessments.limits import ERROR, OK

    levels = {}
    for name, over in (("mild", {"environment.current.surface_speed": 0.5,
                                 "environment.wind.speed": 0.0}), ("paper", {})):
        tw = Twin(load_case(overrides=over))
        s = tw.structure
        mon = SafetyMonitor(tw.case, Limits(), s.tributary)
        res = {r.name: r for r in mon.evaluate(tw.snapshot(), tw.riser_top_tension,
                                               s.drillstring_tension.weight,
                                               s.drillstring.bending_stiffness)}
        levels[name] = res["drillstring_von_mises"]
    assert levels["mild"].level == OK and levels["mild"].utilisation < 0.8
    assert levels["paper"].level == ERROR
    assert levels["paper"].limit == pytest.approx(0.9 * 517e6)
