"""Hermite beam elements against closed forms: cantilevers, element matrices, shape functions.

These tests work at the element level (:mod:`drillriser_ros.engine.beam`), assembling a single
bending plane by hand, so that the element matrices are checked independently of the riser
assembly.
"""

from __future__ import annotations

import numpy as np
import pytest

from drillriser_ros.engine import beam

pytestmark = pytest.mark.verification

EI = 2.146e8  # N m^2, the paper's riser
LENGTH = 60.0  # m
# A deliberately non-uniform mesh [m]: exactness must not rely on equal element lengths.
NODES = np.array([0.0, 4.0, 11.0, 19.5, 30.0, 38.0, 47.5, 60.0])


def _assemble_plane(element_mats: np.ndarray) -> np.ndarray:
    """Dense global matrix of one bending plane, dofs [w_0, w_0', w_1, w_1', ...]."""
    n_el = element_mats.shape[0]
    k = np.zeros((2 * n_el + 2, 2 * n_el + 2))
    for e in range(n_el):
        k[2 * e:2 * e + 4, 2 * e:2 * e + 4] += element_mats[e]
    return k


def _consistent_load(z: np.ndarray, q: float) -> np.ndarray:
    """Work-equivalent nodal loads int N^T q dz from the engine's shape functions."""
    h = np.diff(z)
    xg, wg = np.polynomial.legendre.leggauss(4)
    xi, wi = 0.5 * (xg + 1), 0.5 * wg
    f = np.zeros(2 * z.size)
    for e in range(h.size):
        n = beam.shape(xi, h[e])  # [4 points, 4]
        f[2 * e:2 * e + 4] += q * h[e] * (wi[:, None] * n).sum(axis=0)
    return f


def _clamped_solve(k: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Solve with w_0 = w_0' = 0 (clamped at z = 0)."""
    u = np.zeros_like(f)
    u[2:] = np.linalg.solve(k[2:, 2:], f[2:])
    return u


def test_cantilever_tip_load_exact():
    """Tip load P: w(x) = P x^2 (3L - x) / (6 EI), tip PL^3/3EI, tip slope PL^2/2EI.

    The exact solution is a cubic, which Hermite elements contain: nodal values must be exact
    to round-off. Tolerance 1e-10 relative (the condition number of K for this mesh is ~1e8).
    """
    h = np.diff(NODES)
    k = _assemble_plane(beam.bending_stiffness(np.full(h.size, EI), h))
    p = 5.0e4  # N
    f = np.zeros(2 * NODES.size)
    f[-2] = p
    u = _clamped_solve(k, f)
    x = NODES
    exact_w = p * x**2 * (3 * LENGTH - x) / (6 * EI)
    exact_slope = p * x * (2 * LENGTH - x) / (2 * EI)
    assert u[-2] == pytest.approx(p * LENGTH**3 / (3 * EI), rel=1e-10)
    assert u[-1] == pytest.approx(p * LENGTH**2 / (2 * EI), rel=1e-10)
    np.testing.assert_allclose(u[0::2], exact_w, rtol=1e-10, atol=1e-10 * exact_w.max())
    np.testing.assert_allclose(u[1::2], exact_slope, rtol=1e-10, atol=1e-10 * exact_slope.max())


def test_cantilever_uniform_load_exact_with_consistent_loads():
    """Uniform load q with work-equivalent nodal loads: tip qL^4/8EI exactly.

    For the Euler-Bernoulli beam the Hermite FE solution is nodally exact whenever the loads
    are consistent (the Green's function is a piecewise cubic). Tolerance 1e-10 relative.
    """
    h = np.diff(NODES)
    k = _assemble_plane(beam.bending_stiffness(np.full(h.size, EI), h))
    q = 300.0  # N/m
    u = _clamped_solve(k, _consistent_load(NODES, q))
    x = NODES
    exact_w = q * x**2 * (6 * LENGTH**2 - 4 * LENGTH * x + x**2) / (24 * EI)
    assert u[-2] == pytest.approx(q * LENGTH**4 / (8 * EI), rel=1e-10)
    assert u[-1] == pytest.approx(q * LENGTH**3 / (6 * EI), rel=1e-10)
    np.testing.assert_allclose(u[0::2], exact_w, rtol=1e-10, atol=1e-10 * exact_w.max())


def test_consistent_load_vector_closed_form():
    """int N q dz over one element = q [h/2, h^2/12, h/2, -h^2/12] (quadrature exact: 1e-13)."""
    h = 7.5
    f = _consistent_load(np.array([0.0, h]), 1.0)
    np.testing.assert_allclose(f, [h / 2, h**2 / 12, h / 2, -(h**2) / 12], rtol=1e-13)


def _quadrature(h: float, integrand, points: int = 6) -> np.ndarray:
    """int_0^h integrand(xi) dz with Gauss-Legendre (exact for polynomials of degree 2p-1)."""
    xg, wg = np.polynomial.legendre.leggauss(points)
    return sum(0.5 * w * h * integrand(0.5 * (x + 1)) for x, w in zip(xg, wg, strict=True))


@pytest.mark.parametrize("h", [0.5, 10.0, 37.0])
def test_element_matrices_match_their_integrals(h):
    """K_b = int EI N''^T N'', M = int m N^T N, K_g = int T N'^T N' (T linear) by quadrature.

    Six-point Gauss-Legendre integrates these polynomials (degree <= 6) exactly, so the only
    difference is round-off: tolerance 1e-12 relative to the largest entry.
    """
    ei, m = 3.0e7, 412.0
    z1, t0, t1 = 120.0, 1.5e6, 9.0e5  # tension linear from t0 at z1 to t1 at z1 + h

    def tension(z):
        return t0 + (t1 - t0) * (np.asarray(z) - z1) / h

    def b2(xi):
        v = beam.shape_dz2(np.array(xi), h)
        return ei * np.outer(v, v)

    def nn(xi):
        v = beam.shape(np.array(xi), h)
        return m * np.outer(v, v)

    def gg(xi):
        v = beam.shape_dz(np.array(xi), h)
        return tension(z1 + xi * h) * np.outer(v, v)

    for got, want in (
            (beam.bending_stiffness(np.array([ei]), np.array([h]))[0], _quadrature(h, b2)),
            (beam.consistent_mass(np.array([m]), np.array([h]))[0], _quadrature(h, nn)),
            (beam.geometric_stiffness(np.array([z1]), np.array([h]), tension)[0],
             _quadrature(h, gg))):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * np.abs(want).max())


def test_geometric_stiffness_constant_tension_closed_form():
    """For constant T: K_g = T/(30 h) [[36, 3h, -36, 3h], [3h, 4h^2, -3h, -h^2], ...] (1e-12)."""
    h, t = 12.5, 2.0e6
    kg = beam.geometric_stiffness(np.array([0.0]), np.array([h]),
                                  lambda z: np.full_like(z, t))[0]
    want = t / (30 * h) * np.array([[36, 3 * h, -36, 3 * h],
                                    [3 * h, 4 * h**2, -3 * h, -(h**2)],
                                    [-36, -3 * h, 36, -3 * h],
                                    [3 * h, -(h**2), -3 * h, 4 * h**2]])
    np.testing.assert_allclose(kg, want, rtol=0, atol=1e-12 * np.abs(want).max())


def test_rigid_body_modes_are_stress_free():
    """Translation [1, 0, 1, 0] is in the null space of K_b and K_g; rigid rotation
    [0, 1, h, 1] (w = z) in the null space of K_b. Round-off only: 1e-12 of |K| |u|."""
    h = 9.0
    kb = beam.bending_stiffness(np.array([EI]), np.array([h]))[0]
    kg = beam.geometric_stiffness(np.array([0.0]), np.array([h]), lambda z: 1e6 + 0 * z)[0]
    for k, modes in ((kb, ([1, 0, 1, 0], [0, 1, h, 1])), (kg, ([1, 0, 1, 0],))):
        for mode in modes:
            mode = np.asarray(mode, float)
            assert np.abs(k @ mode).max() <= 1e-12 * np.abs(k).max() * np.abs(mode).max()


def test_shape_function_derivatives_match_finite_differences():
    """shape_dz, shape_dz2, shape_dz3 against central differences of the lower derivative.

    Step 1e-5 in xi on cubics: the truncation error is O(step^2) times the next derivative,
    and round-off ~1e-16/step, so 1e-8 relative to the largest entry is safe.
    """
    h = 6.0
    xi = np.linspace(0.05, 0.95, 7)
    step = 1e-5
    pairs = ((beam.shape, beam.shape_dz), (beam.shape_dz, beam.shape_dz2))
    for lower, upper in pairs:
        fd = (lower(xi + step, h) - lower(xi - step, h)) / (2 * step * h)
        want = upper(xi, h)
        np.testing.assert_allclose(fd, want, rtol=0, atol=1e-8 * np.abs(want).max())
    fd3 = (beam.shape_dz2(xi + step, h) - beam.shape_dz2(xi - step, h)) / (2 * step * h)
    want3 = np.broadcast_to(beam.shape_dz3(h), fd3.shape)
    np.testing.assert_allclose(fd3, want3, rtol=0, atol=1e-8 * np.abs(want3).max())
    # partition of unity and nodal interpolation (exact arithmetic on these polynomials)
    n = beam.shape(xi, h)
    np.testing.assert_allclose(n[:, 0] + n[:, 2], 1.0, rtol=0, atol=1e-14)
    np.testing.assert_allclose(beam.shape(np.array([0.0, 1.0]), h),
                               [[1, 0, 0, 0], [0, 0, 1, 0]], atol=1e-15)
