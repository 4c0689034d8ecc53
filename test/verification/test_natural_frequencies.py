"""Natural frequencies against closed forms: tensioned pinned beam and varying-tension string."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sla
from scipy import optimize, special

from drillriser_ros.case import Case, with_overrides
from drillriser_ros.engine.assembly import assemble
from drillriser_ros.engine.modal import modal_analysis

pytestmark = pytest.mark.verification

T = 2.0e6  # N
SPAN = 500.0  # m
EI = 2.146e8  # N m^2


def test_uniform_tension_pinned_beam_modes(beam_case, uniform_tension_structure):
    """Modes 1-5 vs f_n = (n / 2L) sqrt(T/m) sqrt(1 + n^2 pi^2 EI / (T L^2)).

    The engine's consistent mass and stiffness (50 elements of 10 m) with the fixture's
    uniform tension, eigenvalues of the free dofs. Tolerance 0.5 % (the brief's); the
    consistent-mass Hermite error is O(h^4) and is measured at < 1e-5 for mode 5 (20 elements
    per wavelength), so the tolerance is generous. Both bending planes are modelled: each
    frequency appears twice, equal to 1e-10 relative (identical x and y matrices).
    """
    case = beam_case(50)
    structure = uniform_tension_structure(case, T)
    free = structure.free
    k = structure.stiffness.toarray()[np.ix_(free, free)]
    m = structure.mass.toarray()[np.ix_(free, free)]
    omega2 = sla.eigh(k, m, eigvals_only=True, subset_by_index=[0, 9])
    freq = np.sqrt(omega2) / (2 * math.pi)
    np.testing.assert_allclose(freq[0::2], freq[1::2], rtol=1e-10)
    mass = structure.riser.mass_per_length
    n = np.arange(1, 6)
    exact = n / (2 * SPAN) * math.sqrt(T / mass) * np.sqrt(1 + n**2 * math.pi**2 * EI /
                                                           (T * SPAN**2))
    np.testing.assert_allclose(freq[0::2], exact, rtol=5e-3)


def _bessel_string_frequencies(mass: float, t_bottom: float, t_top: float, length: float,
                               count: int) -> np.ndarray:
    """Lowest ``count`` frequencies [Hz] of a string with tension T_b + w z, fixed ends.

    Roots of J0(a) Y0(b) - J0(b) Y0(a) = 0, a = 2 omega sqrt(m T_b)/w, b = 2 omega
    sqrt(m T_t)/w, bracketed on a fine grid around the WKB estimates and polished by brentq.
    """
    w = (t_top - t_bottom) / length

    def det(omega):
        a = 2 * omega * math.sqrt(mass * t_bottom) / w
        b = 2 * omega * math.sqrt(mass * t_top) / w
        return special.j0(a) * special.y0(b) - special.j0(b) * special.y0(a)

    wkb = math.pi * w / (2 * math.sqrt(mass) * (math.sqrt(t_top) - math.sqrt(t_bottom)))
    grid = np.linspace(0.2 * wkb, (count + 0.8) * wkb, 4000 * count)
    vals = det(grid)
    brackets = np.nonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))[0][:count]
    roots = [optimize.brentq(det, grid[i], grid[i + 1], xtol=1e-14) for i in brackets]
    assert len(roots) == count
    return np.asarray(roots) / (2 * math.pi)


def test_linearly_varying_tension_string_modes():
    """The real riser's modal analysis vs the Bessel-root string frequencies, modes 1-5.

    With buoyancy over the whole length the engine's effective tension is exactly linear,
    T(z) = T_b + w_b z. To compare with a string, EI is made 1000x smaller (E = 210 MPa) and
    the flex joints free (k = 0, i.e. pinned). The residual bending stiffness raises every
    frequency: a Rayleigh-quotient estimate gives df/f ~ n^2 pi^2 EI / (2 T L^2), at most
    0.21 % for n = 5 using the smallest tension T_b (measured: 0.14 %), plus an FE error
    < 1e-5 at 5 m elements. Both effects can only raise the frequency (bending adds strain
    energy; Rayleigh-Ritz bounds from above), so the test asserts
    0 <= f_FE / f_Bessel - 1 <= 0.5 %.
    """
    case = with_overrides(Case(), {
        "water_depth": SPAN, "drillstring.enabled": False, "riser.youngs_modulus": 210e6,
        "riser.upper_joint_stiffness": 0.0, "riser.lower_joint_stiffness": 0.0,
        "riser.buoyancy_bottom": 0.0, "riser.buoyancy_top": SPAN, "mesh.elements": 100,
        "environment.current.surface_speed": 0.0, "environment.wind.speed": 0.0})
    structure = assemble(case)
    tension = structure.riser_tension
    t_b, t_t = tension(0.0), tension(SPAN)
    # exactly linear: the mid-height value is the mean of the end values
    assert float(tension(SPAN / 2)) == pytest.approx((t_b + t_t) / 2, rel=1e-12)
    assert t_b > 0  # a string needs tension everywhere
    modes = modal_analysis(case, count=10)
    fe = modes.frequency[0::2][:5]
    np.testing.assert_allclose(modes.frequency[0::2], modes.frequency[1::2], rtol=1e-8)
    # buoyed over the whole length: the modules' mass and their diameter's added mass count
    mass = structure.riser_buoyed.mass_per_length
    assert mass > structure.riser.mass_per_length
    exact = _bessel_string_frequencies(mass, t_b, t_t, SPAN, 5)
    rel = fe / exact - 1
    assert np.all(rel >= -1e-6), rel
    assert np.all(rel <= 5e-3), rel
    # a plain uniform-tension string with the mean tension would be off by more than this
    # check's tolerance, so the test does discriminate the tension profile
    mean_string = np.arange(1, 6) / (2 * SPAN) * math.sqrt(0.5 * (t_b + t_t) / mass)
    assert np.max(np.abs(mean_string / exact - 1)) > 5e-3
