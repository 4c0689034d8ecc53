"""Buoyancy modules with mass and size: volume and diameter from the uplift asked for, the
modules' mass in the mass matrix, the module diameter in drag, inertia and added mass."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sla

from drillriser_ros.case import Case, with_overrides
from drillriser_ros.engine.assembly import DISP, RISER, X, assemble
from drillriser_ros.engine.forces import force_model
from drillriser_ros.engine.sections import pipe_areas, riser_section

#: Hand numbers of the paper's riser (Table 1) with 500 kg/m^3 foam, B_f = 0.9.
RHO_S, RHO_W, RHO_F, RHO_MUD = 7850.0, 1050.0, 500.0, 1200.0


def _hand(case: Case) -> dict[str, float]:
    """Module volume, diameter and buoyed mass per metre computed here from first principles."""
    r, fl = case.riser, case.fluids
    d_o, d_i = r.outer_diameter, r.outer_diameter - 2 * r.wall_thickness
    a_s = math.pi / 4 * (d_o**2 - d_i**2)
    # net uplift of the foam = B_f x (weight of the bare steel in seawater), per metre
    uplift = r.buoyancy_factor * (r.density - fl.seawater_density) * a_s * case.gravity
    volume = uplift / ((fl.seawater_density - r.buoyancy_density) * case.gravity)
    d_b = math.sqrt(d_o**2 + 4 * volume / math.pi)
    ds_area = math.pi / 4 * case.drillstring.outer_diameter**2 if case.drillstring.enabled \
        else 0.0
    mud = fl.mud_density * (math.pi / 4 * d_i**2 - ds_area)
    added_b = fl.seawater_density * (fl.inertia_coefficient - 1) * math.pi / 4 * d_b**2
    added_0 = fl.seawater_density * (fl.inertia_coefficient - 1) * math.pi / 4 * d_o**2
    steel = r.density * a_s
    return {"volume": volume, "diameter": d_b, "uplift": uplift,
            "bare_mass": steel + mud + added_0,
            "buoyed_mass": steel + mud + r.buoyancy_density * volume + added_b}


def test_mass_balance_per_metre():
    """Per metre of buoyed riser: foam volume x (rho_w - rho_f) g = the uplift asked for; the
    module is an annulus of area V around the pipe; the buoyed mass is steel + mud + foam +
    seawater added mass of the module diameter. Round-off tolerance (same formulas, other
    path); the submerged weight drops by exactly the uplift."""
    case = Case()
    hand = _hand(case)
    bare, buoyed = riser_section(case), riser_section(case, buoyed=True)
    assert buoyed.module_volume == pytest.approx(hand["volume"], rel=1e-12)
    assert buoyed.module_diameter == pytest.approx(hand["diameter"], rel=1e-12)
    assert math.pi / 4 * (buoyed.module_diameter**2 - case.riser.outer_diameter**2) == \
        pytest.approx(buoyed.module_volume, rel=1e-12)
    assert (RHO_W - RHO_F) * buoyed.module_volume * case.gravity == \
        pytest.approx(hand["uplift"], rel=1e-12)
    assert bare.submerged_weight - buoyed.submerged_weight == pytest.approx(hand["uplift"],
                                                                           rel=1e-12)
    assert buoyed.module_mass_per_length == pytest.approx(RHO_F * hand["volume"], rel=1e-12)
    assert buoyed.mass_per_length == pytest.approx(hand["buoyed_mass"], rel=1e-12)
    assert bare.mass_per_length == pytest.approx(hand["bare_mass"], rel=1e-12)
    # Table 1: 0.343 m^3/m of foam, a 0.85 m module, +172 kg/m of foam
    assert hand["volume"] == pytest.approx(0.3434, abs=1e-3)
    assert hand["diameter"] == pytest.approx(0.850, abs=1e-3)


def test_buoyed_joints_carry_the_module_mass_in_the_mass_matrix():
    """The riser's total mass from the consistent mass matrix (rigid translation u_x = 1)
    equals m_b x (buoyed length) + m_0 x (bare length), with modules on 600..1400 m of a
    2000 m riser whose nodes do not fall on those heights (tributary-weighted elements)."""
    case = with_overrides(Case(), {"riser.buoyancy_bottom": 603.0, "riser.buoyancy_top": 1397.0,
                                   "drillstring.enabled": False})
    s = assemble(case)
    hand = _hand(case)
    one = np.zeros(s.ndof)
    one[s.dof(RISER, X, DISP)[s.riser_span]] = 1.0
    total = one @ (s.mass @ one)
    buoyed = 1397.0 - 603.0
    expect = hand["buoyed_mass"] * buoyed + hand["bare_mass"] * (case.water_depth - buoyed)
    assert total == pytest.approx(expect, rel=1e-12)


def test_buoyed_riser_frequencies_match_the_closed_form_with_the_heavier_mass():
    """Weightless pinned riser (T = 2 MN in newtons), buoyed over its whole length: modes 1-5
    vs f_n = (n/2L) sqrt(T/m_b) sqrt(1 + n^2 pi^2 EI/(T L^2)) with the module mass and the
    module diameter's added mass in m_b. Tolerance 0.5 % (the Hermite FE error is < 1e-5);
    the bare mass would be over 20 % off, so the check discriminates."""
    span, tension = 500.0, 2.0e6
    case = with_overrides(Case(), {"gravity": 0.0, "water_depth": span,
                                   "drillstring.enabled": False,
                                   "riser.upper_joint_stiffness": 0.0,
                                   "riser.lower_joint_stiffness": 0.0,
                                   "riser.top_tension": tension, "mesh.elements": 50,
                                   "mesh.joint_element_fraction": 1.0})
    s = assemble(case)
    free = s.free
    k = s.stiffness.toarray()[np.ix_(free, free)]
    m = s.mass.toarray()[np.ix_(free, free)]
    freq = np.sqrt(sla.eigh(k, m, eigvals_only=True, subset_by_index=[0, 9])) / (2 * math.pi)
    # g = 0: no uplift, but the modules sized for B_f are there (their volume needs no g)
    hand = _hand(with_overrides(Case(), {"drillstring.enabled": False}))
    ei = s.riser.bending_stiffness
    n = np.arange(1, 6)

    def closed(mass):
        return n / (2 * span) * math.sqrt(tension / mass) * np.sqrt(
            1 + n**2 * math.pi**2 * ei / (tension * span**2))
    np.testing.assert_allclose(freq[0::2], closed(hand["buoyed_mass"]), rtol=5e-3)
    assert np.all(np.abs(freq[0::2] / closed(hand["bare_mass"]) - 1) > 0.2)


def test_drag_and_inertia_scale_with_the_module_diameter():
    """Per node: drag coefficient ~ D_h and inertia ~ D_h^2, D_h the module diameter on
    buoyed joints (or riser.buoyed_hydrodynamic_diameter), the bare diameter elsewhere; a node
    half in the buoyed zone gets the tributary-weighted mean. Round-off tolerance."""
    base = with_overrides(Case(), {"drillstring.enabled": False, "water_depth": 1000.0,
                                   "mesh.joint_element_fraction": 1.0,
                                   "riser.buoyancy_bottom": 500.0})
    d_o = base.riser.outer_diameter
    d_b = _hand(base)["diameter"]
    s = assemble(base)
    fm = force_model(base, s)
    z = s.z
    trib = s.riser_tributary
    fl = base.fluids
    unit_drag = 0.5 * fl.seawater_density * fl.drag_coefficient * trib
    unit_inertia = fl.seawater_density * fl.inertia_coefficient * math.pi / 4 * trib
    low, high, edge = z < 499.0, z > 501.0, np.isclose(z, 500.0)
    np.testing.assert_allclose(fm.drag_coef[low], unit_drag[low] * d_o, rtol=1e-13)
    np.testing.assert_allclose(fm.drag_coef[high], unit_drag[high] * d_b, rtol=1e-13)
    np.testing.assert_allclose(fm.drag_coef[edge], unit_drag[edge] * (d_o + d_b) / 2,
                               rtol=1e-13)
    np.testing.assert_allclose(fm.inertia_coef[high], unit_inertia[high] * d_b**2, rtol=1e-13)
    # a configured hydrodynamic diameter replaces the module diameter
    fixed = with_overrides(base, {"riser.buoyed_hydrodynamic_diameter": 1.2})
    fm2 = force_model(fixed, assemble(fixed))
    np.testing.assert_allclose(fm2.drag_coef[high], unit_drag[high] * 1.2, rtol=1e-13)
    np.testing.assert_allclose(fm2.drag_coef[low], fm.drag_coef[low], rtol=1e-13)


def test_foam_heavier_than_seawater_is_refused():
    from drillriser_ros.case import ConfigError
    with pytest.raises(ConfigError, match="riser.buoyancy_density"):
        with_overrides(Case(), {"riser.buoyancy_density": 1100.0})
    # without modules any density is accepted
    with_overrides(Case(), {"riser.buoyancy_density": 1100.0, "riser.buoyancy_factor": 0.0})


def test_pipe_areas_unchanged():
    """The steel area the module sizing rests on is the plain annulus (guards the hand
    formula above)."""
    r = Case().riser
    _, a_s, _, _, _ = pipe_areas(r)
    d_i = r.outer_diameter - 2 * r.wall_thickness
    assert a_s == pytest.approx(math.pi / 4 * (r.outer_diameter**2 - d_i**2), rel=1e-14)
