"""Static tensioned beam: the closed form and the mesh-convergence rate of the static solve.

The uniform lateral load is the engine's Morison drag of a uniform current table; the static
solve is :meth:`HHTIntegrator.static`. The uniform tension is the case's ``riser.top_tension``
on a weightless beam (see ``conftest.py``).
"""

from __future__ import annotations

import numpy as np
import pytest

from drillriser_ros.case import Case, with_overrides
from drillriser_ros.engine import analysis, postpro
from drillriser_ros.engine.assembly import DISP, RISER, X, Y
from drillriser_ros.engine.current import table_profile
from drillriser_ros.engine.forces import force_model
from drillriser_ros.engine.integrator import HHTIntegrator

pytestmark = pytest.mark.verification

T = 2.0e6  # N
Q = 300.0  # N/m
SPAN = 500.0  # m
EI = 2.146e8  # N m^2


def _static_uniform(beam_case, uniform_tension_structure, elements):
    case = beam_case(elements)
    structure = uniform_tension_structure(case, T)
    model = force_model(case, structure)
    solver = HHTIntegrator(structure, model, (0.0, 0.0), tolerance=case.time.tolerance)
    flow = table_profile(structure.z, SPAN, np.asarray(case.environment.current.profile))
    u, forces, iterations = solver.static(np.zeros(structure.ndof),
                                          np.zeros(structure.prescribed.size), flow)
    return structure, u, forces, iterations


def test_closed_form_reference_value(closed_form_midspan):
    """The reference numbers themselves: 4.6714 m (quoted to 4 decimals) and the string
    limit qL^2/8T = 4.6875 m as EI -> 0."""
    assert closed_form_midspan(T, Q, SPAN, EI) == pytest.approx(4.6714, abs=5e-5)
    assert closed_form_midspan(T, Q, SPAN, 1e-3) == pytest.approx(Q * SPAN**2 / (8 * T),
                                                                 rel=1e-9)


def test_pinned_tensioned_beam_midspan(beam_case, uniform_tension_structure,
                                       closed_form_midspan):
    """Mid-span deflection vs y_mid = qL^2/8T - q/(T k^2)(1 - sech(kL/2)) = 4.6714 m.

    Tolerance 1e-4 relative at 100 elements (5 m): the engine lumps the distributed load to
    nodes with tributary lengths, an O(h^2) error measured as 0.67 % at 50 m elements and
    shrinking 4x per halving (test below), i.e. ~2.7e-5 at 5 m.
    """
    structure, u, forces, _ = _static_uniform(beam_case, uniform_tension_structure, 100)
    # the drag of the chosen current is the intended load q [N/m] at every interior node
    np.testing.assert_allclose(forces.riser_load[1:-1, 0], Q, rtol=1e-12)
    w = u[structure.dof(RISER, X, DISP)]
    mid = structure.nodes // 2
    assert structure.z[mid] == pytest.approx(SPAN / 2)
    exact = closed_form_midspan(T, Q, SPAN, EI)
    assert w[mid] == pytest.approx(exact, rel=1e-4)
    # no load across the current: the y plane stays straight (exactly zero rhs)
    assert np.abs(u[structure.dof(RISER, Y, DISP)]).max() == 0.0
    # symmetric about mid-span to round-off
    np.testing.assert_allclose(w, w[::-1], rtol=0, atol=1e-10 * w.max())


def test_static_mesh_convergence_uniform_tension(beam_case, uniform_tension_structure,
                                                 closed_form_midspan):
    """log(error) vs log(h) slope against the closed form: 2.0 +/- 0.1.

    Second order, not the O(h^4) of Hermite elements with consistent loads, because the
    engine lumps distributed loads to nodes with tributary lengths (point loads q h at the
    nodes instead of the work-equivalent forces and moments). The measured errors fall by a
    factor 4.00 per halving, so +/- 0.1 is wide.
    """
    exact = closed_form_midspan(T, Q, SPAN, EI)
    sizes, errors = [], []
    for elements in (10, 20, 40, 80):
        structure, u, _, _ = _static_uniform(beam_case, uniform_tension_structure, elements)
        w = u[structure.dof(RISER, X, DISP)]
        sizes.append(SPAN / elements)
        errors.append(abs(w[elements // 2] - exact))
    slope = np.polyfit(np.log(sizes), np.log(errors), 1)[0]
    assert slope == pytest.approx(2.0, abs=0.1)


def test_static_mesh_convergence_real_riser():
    """The full static path (gravity, linearly varying tension with buoyancy, flex joints,
    1/7-power-law current plus wind drift) converges at second order in the element length.

    Reference: the same case on 160 elements (3.1 m), 16x finer in h^2 than the finest mesh
    compared (40 elements), which biases the fitted slope by less than 0.05. Tolerance on the
    slope +/- 0.25 (the z^(1/7) current has an unbounded derivative at the mudline, which
    could spoil the asymptotic rate; it does not noticeably).
    """
    base = with_overrides(Case(), {"water_depth": SPAN, "drillstring.enabled": False,
                                   "mesh.joint_element_fraction": 1.0})
    probe = 250.0  # m above the mudline, a node of every mesh below

    def deflection(elements):
        _, snap = analysis.solve_static(with_overrides(base, {"mesh.elements": elements}))
        return float(np.interp(probe, snap.z, snap.riser.position[:, 0]))

    ref = deflection(160)
    meshes = (10, 20, 40)
    errors = [abs(deflection(n) - ref) for n in meshes]
    slope = np.polyfit(np.log([SPAN / n for n in meshes]), np.log(errors), 1)[0]
    assert slope == pytest.approx(2.0, abs=0.25)


def test_bending_moment_matches_closed_form(beam_case, uniform_tension_structure):
    """Post-processed moment EI w'' along the span vs the closed form
    M(x) = EI (q/T) (cosh(k (x - L/2)) / cosh(kL/2) - 1).

    Away from the ends the exact deflection is a parabola plus a boundary layer of length
    1/k = 10.4 m, so the mid-span moment -q/k^2 is reproduced to round-off (asserted 1e-8).
    The error sits in the end boundary layers: at most 0.55 % of |M_mid| at 6.25 m elements
    (asserted 1 %), and it falls at least second order with the element length (measured
    slope ~2.7 between 12.5 and 3.1 m; asserted > 2).
    """
    k = np.sqrt(T / EI)
    errors, sizes = [], []
    for elements in (40, 80, 160):
        case = beam_case(elements)
        structure, u, forces, _ = _static_uniform(beam_case, uniform_tension_structure,
                                                  elements)
        snap = postpro.snapshot(case, structure, 0.0, u, forces)
        z = structure.z
        exact = EI * Q / T * (np.cosh(k * (z - SPAN / 2)) / np.cosh(k * SPAN / 2) - 1)
        moment = snap.riser.moment[:, 0]
        mid = elements // 2
        assert moment[mid] == pytest.approx(exact[mid], rel=1e-8)
        np.testing.assert_allclose(snap.riser.effective_tension, T, rtol=1e-15)
        err = float(np.abs(moment - exact).max() / abs(exact[mid]))
        if elements == 80:
            assert err <= 0.01
        errors.append(err)
        sizes.append(SPAN / elements)
    assert np.polyfit(np.log(sizes), np.log(errors), 1)[0] > 2.0
