"""Wellhead and LMRP-connector moments: a hand calculation, the riser's horizontal force by
equilibrium, and the live checks."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from drillriser_ros.assessments.limits import Limits
from drillriser_ros.assessments.stack import (
    moment_below_joint,
    riser_drag_at_lower_joint,
    stack_moments,
)
from drillriser_ros.engine.analysis import solve_static
from drillriser_ros.io.case_file import load_case
from drillriser_ros.monitors.safety import SafetyMonitor

ROOT = Path(__file__).resolve().parents[2]
OPERATIONAL = ROOT / "config" / "cases" / "deepwater_2000m_operational.yaml"


@pytest.fixture(scope="module")
def offset_state():
    case = load_case(OPERATIONAL, {"vessel.offset_x": 150.0, "vessel.offset_y": 40.0})
    twin, snap = solve_static(case)
    return case, twin, snap


def test_moment_formula_by_hand():
    """M(h) = M_fj + H h + f h^2 / 2 with round numbers: 0.5 MN m + 100 kN x 15 m + 200 N/m
    x 15^2 / 2 = 2.0225 MN m (x); a force across the lean adds in quadrature."""
    m = moment_below_joint(np.array([5e5, 0.0]), np.array([1e5, 0.0]),
                           np.array([200.0, 0.0]), 15.0)
    assert m == pytest.approx([2.0225e6, 0.0], rel=1e-15)
    m = moment_below_joint(np.array([3e5, 0.0]), np.array([0.0, 2e4]), np.zeros(2), 20.0)
    assert math.hypot(*m) == pytest.approx(5e5, rel=1e-15)


def test_stack_moments_against_a_hand_calculation(offset_state):
    """From the snapshot's numbers: k_b theta_b along the lean, H = T_e(0) x'(0) + V(0), the
    stack's drag from the riser's near-bed drag scaled by C_d W / (C_d D_h), moments at
    5 m (LMRP connector) and 15 m (wellhead) below the flex joint, utilisations against
    7.8 MN m (to 1e-12)."""
    case, _, snap = offset_state
    i0 = snap.riser_first
    slope = snap.lower_joint
    theta = math.atan(math.hypot(*slope))
    m_fj = case.riser.lower_joint_stiffness * theta * slope / math.hypot(*slope)
    h = snap.riser.effective_tension[i0] * slope + snap.riser.shear[i0]
    st = case.stack
    # u|u| from the riser's load per metre over the lowest 15 m (trapezoid mean)
    sp = snap.riser_span
    z, q = snap.z[sp], snap.riser_load[sp]
    k = int(np.searchsorted(z, 15.0 + 1e-9, side="right"))
    mean = np.trapezoid(q[:k], z[:k], axis=0) / (z[k - 1] - z[0])
    f = mean / riser_drag_at_lower_joint(case) * (
        0.5 * case.fluids.seawater_density * st.drag_coefficient * st.width)
    wh = m_fj + h * 15.0 + f * 15.0**2 / 2
    lm = m_fj + h * 5.0 + f * 5.0**2 / 2
    got = stack_moments(case, snap)
    np.testing.assert_allclose(got.wellhead, wh, rtol=1e-12)
    np.testing.assert_allclose(got.lmrp_connector, lm, rtol=1e-12)
    assert got.wellhead_utilisation == pytest.approx(math.hypot(*wh) / 7.8e6, rel=1e-12)
    # the parts: the flex joint's moment and the force are of one sign along the lean,
    # the current's drag on the stack is small but present
    assert got.wellhead_moment > got.lmrp_connector_moment > math.hypot(*m_fj)
    assert 0.0 < math.hypot(*f) * 15.0 < 0.05 * math.hypot(*h)


def test_horizontal_force_by_equilibrium():
    """H(z) = T_e x' - EI x''' satisfies dH/dz = -q: H at the flex joint less H at 100, 300,
    1000 and 1900 m equals the riser's hydrodynamic load between them, to 0.5 % of H(0).
    The difference is the same at every height (measured 484 N, 0.26 % of H(0)): it sits at
    the joint, whose shear is the first element's constant w'''. The riser alone: with the
    drillstring its contact on the riser is a load the snapshot gives without a direction."""
    case = load_case(OPERATIONAL, {"vessel.offset_x": 150.0, "drillstring.enabled": False})
    _, snap = solve_static(case)
    sp = snap.riser_span
    z = snap.z[sp]
    r = snap.riser
    force = r.effective_tension[sp, None] * r.slope[sp] + r.shear[sp]
    h0 = stack_moments(case, snap).horizontal_force
    assert h0 == pytest.approx(force[0], rel=1e-12)
    for height in (100.0, 300.0, 1000.0, 1900.0):
        j = int(np.searchsorted(z, height))
        load = np.trapezoid(snap.riser_load[sp][: j + 1], z[: j + 1], axis=0)
        assert abs(force[0, 0] - force[j, 0] - load[0]) <= 5e-3 * h0[0], height


def test_live_checks_equal_the_formula(offset_state):
    """``drillriser: wellhead_moment`` and ``drillriser: lmrp_connector_moment``."""
    case, twin, snap = offset_state
    s = twin.structure
    mon = SafetyMonitor(case, Limits(), s.tributary)
    mon.observe(replace(snap, t=1.0), 1.0)
    res = {r.name: r for r in mon.evaluate(snap, twin.riser_top_tension,
                                           s.drillstring_tension.weight,
                                           s.drillstring.bending_stiffness)}
    got = stack_moments(case, snap)
    w, lm = res["wellhead_moment"], res["lmrp_connector_moment"]
    assert w.value == pytest.approx(got.wellhead_moment, rel=1e-12)
    assert w.limit == case.stack.wellhead_capacity and w.unit == "N m"
    assert lm.value == pytest.approx(got.lmrp_connector_moment, rel=1e-12)
    assert w.z == -15.0 and lm.z == -5.0
    assert "wellhead moment" in w.message and "LMRP connector moment" in lm.message
