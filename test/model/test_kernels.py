"""The compiled kernels equal the plain numpy formulas (test/model/numpy_reference.py).

Tolerance: 1e-12 relative to each array's largest entry. The kernels evaluate the same
formulas in a different order (loops instead of vectorised expressions), so they agree to a
few ulps; any wrong term differs at O(1).
"""

from __future__ import annotations

import numpy as np
import numpy_reference as ref
import pytest
import scipy.sparse as sp

from drillriser_ros.case import Case, with_overrides
from drillriser_ros.engine.assembly import assemble
from drillriser_ros.engine.banded import (
    band_lu,
    band_lu_nopivot,
    band_lu_nopivot_from,
    band_lu_nopivot_range,
    band_lu_solve,
    band_max_diagonal,
    band_shape,
    band_solve_nopivot,
    paired_rows,
    rows_matvec,
    rows_matvec2,
    twisted_schur,
    twisted_solve,
)
from drillriser_ros.engine.bundles import Coefficients, Flow, Matrices, NewtonWork, Predictor
from drillriser_ros.engine.contact import contact_kernel
from drillriser_ros.engine.forces import ForceWork, force_model
from drillriser_ros.engine.integrator import _max_abs, _residual, max_abs_difference
from drillriser_ros.engine.morison import drag_kernel

RTOL = 1e-12
GAP = 0.173


def _close(a, b):
    scale = max(float(np.max(np.abs(b))), 1e-300)
    np.testing.assert_allclose(a, b, rtol=0, atol=RTOL * scale)


def test_drag_kernel_equals_numpy():
    rng = np.random.default_rng(1)
    coef = rng.uniform(10, 500, 50)
    w = rng.normal(size=(50, 2))
    w[3] = 0.0
    f, jac = np.empty((50, 2)), np.empty((50, 2, 2))
    drag_kernel(coef, w, f, jac)
    fr, jr = ref.drag(coef, w)
    _close(f, fr)
    _close(jac, jr)


@pytest.mark.parametrize("smoothing", [0.0, 2e-3])
@pytest.mark.parametrize("damping", [0.0, 3e5])
def test_contact_kernel_equals_numpy(smoothing, damping):
    """Open, rounding-zone and closed units, approaching and separating, with friction,
    rotation and the dashpot (a separating unit whose damper would pull carries nothing)."""
    rng = np.random.default_rng(2)
    n = 400
    ang = rng.uniform(-np.pi, np.pi, n)
    delta = GAP + rng.uniform(-0.01, 0.01, n)
    d = np.column_stack([np.cos(ang), np.sin(ang)]) * delta[:, None]
    dd = rng.normal(scale=0.2, size=(n, 2))
    k = rng.uniform(1e7, 3e8, n)
    gap = np.full(n, GAP)
    c = np.full(n, damping)
    out = (np.empty((n, 2)), np.empty(n), np.empty(n, dtype=bool), np.empty((n, 2, 2)),
           np.empty((n, 2, 2)))
    closed = contact_kernel(k, gap, c, 0.3, 0.05, 0.47, smoothing, d, dd, *out)
    expect = ref.contact(k, gap, c, 0.3, 0.05, 0.47, smoothing, d, dd)
    assert closed == int(expect[2].sum()) and 0 < closed < n
    np.testing.assert_array_equal(out[2], expect[2])
    for got, want in zip(out[:2] + out[3:], expect[:2] + expect[3:], strict=True):
        _close(got, want)


def _coupled_state():
    case = with_overrides(Case(), {"water_depth": 100.0, "mesh.elements": 8,
                                   "contact.friction": 0.3})
    s = assemble(case)
    model = force_model(case, s)
    rng = np.random.default_rng(5)
    tr = s.translational()
    u = np.zeros(s.ndof)
    v = np.zeros(s.ndof)
    u[tr[:, 0:2].ravel()] = rng.normal(size=2 * s.nodes)
    rel = rng.normal(size=(s.nodes, 2))
    rel *= (GAP + rng.uniform(-0.05, 0.03, (s.nodes, 1))) / np.hypot(*rel.T)[:, None]
    u[tr[:, 2]] = u[tr[:, 0]] - rel[:, 0]
    u[tr[:, 3]] = u[tr[:, 1]] - rel[:, 1]
    v[:] = rng.normal(scale=0.3, size=s.ndof)
    u[~s.free] = 0.0
    fv = rng.normal(scale=0.8, size=(s.nodes, 2))
    fa = rng.normal(scale=0.3, size=(s.nodes, 2))
    return case, s, model, u, v, fv, fa


def test_forces_kernel_equals_numpy():
    _, s, model, u, v, fv, fa = _coupled_state()
    work = ForceWork(model, s.ndof)
    work.run(u, v, fv, fa)
    f, jd, jv, load = ref.forces(model, u, v, fv, fa, s.ndof)
    for got, want in ((work.f, f), (work.jd, jd), (work.jv, jv), (work.load, load)):
        _close(got, want)


def test_forces_kernel_clears_the_units_that_opened():
    """The kernel clears the contact tangents of the units closed at its call before, not of
    every unit: after a call with the units pressed into the wall, a call with some open gives
    exactly a fresh kernel's outputs (and the units opened have zero contact tangents)."""
    _, s, model, u, v, fv, fa = _coupled_state()
    tr = s.translational()
    pressed = u.copy()
    pressed[tr[:, 2]] = u[tr[:, 0]] - 2.0  # every drillstring node far into the wall
    pressed[~s.free] = 0.0
    reused = ForceWork(model, s.ndof)
    reused.run(pressed, v, fv, fa)
    before = reused.c_active.copy()
    closed = reused.run(u, v, fv, fa)
    fresh = ForceWork(model, s.ndof)
    assert fresh.run(u, v, fv, fa) == closed and closed > 0
    assert (before & ~reused.c_active).sum() >= 3  # units that opened between the calls
    for name in ("f", "jd", "jv", "load", "c_force", "c_normal", "c_active"):
        np.testing.assert_array_equal(getattr(reused, name), getattr(fresh, name), err_msg=name)
    opened = ~reused.c_active
    assert not reused.jd[opened].any()
    assert not reused.jv[opened][:, 2:, :].any() and not reused.jv[opened][:, :, 2:].any()


def test_hht_residual_kernel_equals_numpy():
    """Residual evaluations of the Newton kernel against the HHT formula with numpy: the first
    of a step (two products, the linear part kept) and a later one at another displacement
    (the kept part plus one product with the constant iteration matrix)."""
    case, s, model, u, v, fv, fa = _coupled_state()
    rng = np.random.default_rng(9)
    n = s.ndof
    u_star, v_star, g_n = rng.normal(size=(3, n))
    alpha, a0, a1, dt = -0.3, 0.01, 0.002, 0.1
    beta, gamma = (1 - alpha) ** 2 / 4, 0.5 - alpha
    c_a, gdt = 1 / (beta * dt * dt), gamma * dt
    op, cv = 1 + alpha, gamma / (beta * dt)
    presc = s.prescribed.astype(np.int64)
    pv, pa = rng.normal(size=(2, presc.size))
    vv, aa, kuf = (np.empty(n) for _ in range(3))
    work = ForceWork(model, n)
    width, cols, kv_, mv_ = paired_rows(s.stiffness, s.mass)
    keff = op * (1 + cv * a1) * kv_ + (c_a + op * cv * a0) * mv_
    mat = Matrices(width, cols, kv_, mv_, 0, (), work.tr, work.tr, s.free, presc,
                   np.zeros((0, 4, 4)), np.zeros(n), 0, 0)
    nw = NewtonWork(*(np.empty(n) for _ in range(11)), np.zeros(3))
    r = nw.r
    known = Predictor(u_star, v_star, g_n, pv, pa, True)
    coef = Coefficients(c_a, gdt, op, alpha, a0, a1, cv)
    step = 1e-3 * rng.normal(size=n) * s.free  # a Newton correction: prescribed dofs stay
    for first, uu in ((True, u.copy()), (False, u + step)):
        fmax = _residual(uu, vv, aa, kuf, first, known, coef, mat, work.loads, Flow(fv, fa),
                         keff, nw, work.out)
        a_ref = (uu - u_star) * c_a
        v_ref = v_star + gdt * a_ref
        v_ref[presc], a_ref[presc] = pv, pa
        f, _, _, _ = ref.forces(model, uu, v_ref, fv, fa, n)
        r_ref = ref.hht_residual(s.stiffness, s.mass, f, uu, v_ref, a_ref, g_n, alpha, a0, a1,
                                 s.free)
        _close(vv, v_ref)
        _close(aa, a_ref)
        _close(r, r_ref)
        assert fmax == pytest.approx(np.max(np.abs(f)), rel=1e-15)


def _banded(n: int, bw: int, rng, diag: float) -> tuple[np.ndarray, np.ndarray]:
    """A random banded matrix (dense) and its factor storage F[j, 2 bw + i - j]."""
    a = np.zeros((n, n))
    for i in range(n):
        lo, hi = max(0, i - bw), min(n, i + bw + 1)
        a[i, lo:hi] = rng.normal(size=hi - lo)
    a += diag * np.eye(n)
    return a, _storage(a, bw)


def _storage(a: np.ndarray, bw: int) -> np.ndarray:
    """Factor storage F[j, 2 bw + i - j] = A[i, j] of a banded matrix (dense)."""
    n = a.shape[0]
    f = np.zeros((n, 3 * bw + 1))
    for j in range(n):
        for i in range(max(0, j - bw), min(n, j + bw + 1)):
            f[j, 2 * bw + i - j] = a[i, j]
    return f


@pytest.mark.parametrize("diag", [0.0, 30.0], ids=["needs-pivoting", "diagonally-heavy"])
def test_banded_lu_solves_like_numpy(diag):
    """Partial-pivoting band LU on a matrix that needs row interchanges, and on one that does
    not; the solution against numpy.linalg.solve to 1e-10 relative (condition ~1e4)."""
    rng = np.random.default_rng(4)
    n, bw = 300, 9
    a, f = _banded(n, bw, rng, diag)
    b = rng.normal(size=n)
    piv = np.zeros(n, dtype=np.int64)
    assert band_lu(f, bw, piv) == 0
    x = b.copy()
    band_lu_solve(f, bw, piv, x)
    want = np.linalg.solve(a, b)
    np.testing.assert_allclose(x, want, rtol=0, atol=1e-10 * np.abs(want).max())
    if diag == 0.0:
        assert np.any(piv != np.arange(n))  # interchanges did happen


@pytest.mark.parametrize("bw", [1, 5, 9])
def test_banded_lu_without_pivoting_and_its_fallback(bw):
    """The LU without interchanges and both of its solves against numpy.linalg.solve to 1e-12
    relative, at the half bandwidths of a single pipe (5), the pipe pair (9) and a chain (1);
    the matrix is small enough that the end columns (shorter than the band) are a good part."""
    rng = np.random.default_rng(6)
    n = 60
    a, f = _banded(n, bw, rng, 30.0)
    b = rng.normal(size=n)
    piv = np.zeros(n, dtype=np.int64)
    assert band_lu_nopivot(f, band_shape(bw), piv) == 0
    want = np.linalg.solve(a, b)
    for solve in (lambda x: band_lu_solve(f, bw, piv, x, bw),
                  lambda x: band_solve_nopivot(f, band_shape(bw), x)):
        x = b.copy()
        solve(x)
        np.testing.assert_allclose(x, want, rtol=0, atol=1e-12 * np.abs(want).max())
    # a zero leading pivot is refused (the caller then factorises with interchanges)
    _, g = _banded(n, bw, rng, 0.0)
    g[0, 2 * bw] = 0.0
    assert band_lu_nopivot(g, band_shape(bw), piv) == 1


@pytest.mark.parametrize("bw", [1, 5, 9])
def test_banded_solves_of_matrices_no_wider_than_a_few_bands(bw):
    """The LU without interchanges and its solve (the unknowns a row reads carried in
    registers, ``banded.window``) at every size from one row to a few bandwidths, where the
    whole-band loops are short or empty, against numpy.linalg.solve to 1e-12 relative."""
    rng = np.random.default_rng(12)
    for n in range(1, 3 * bw + 4):
        a, f = _banded(n, bw, rng, 30.0)
        b = rng.normal(size=n)
        piv = np.zeros(n, dtype=np.int64)
        assert band_lu_nopivot(f, band_shape(bw), piv) == 0
        want = np.linalg.solve(a, b)
        x = b.copy()
        band_solve_nopivot(f, band_shape(bw), x)
        np.testing.assert_allclose(x, want, rtol=0, atol=1e-12 * np.abs(want).max(),
                                   err_msg=f"n = {n}")


@pytest.mark.parametrize("bw", [1, 5, 9])
@pytest.mark.parametrize("start", [1, 25, 59])
def test_banded_lu_refactorised_from_a_column_equals_a_full_factorisation(bw, start):
    """Refactorising only the trailing block after the matrix changed there (rows and columns
    from ``start`` on) gives the factors of a full factorisation of the new matrix to
    round-off, and its solve matches numpy (near the end the Schur updates of the last bw
    columns are cut short by the matrix's edge)."""
    rng = np.random.default_rng(11)
    n = 60
    a, f = _banded(n, bw, rng, 30.0)
    piv = np.zeros(n, dtype=np.int64)
    ref_diag = band_max_diagonal(f, bw)
    assert band_lu_nopivot(f, band_shape(bw), piv) == 0
    b_mat = a.copy()
    tail = b_mat[start:, start:]
    mask = np.abs(np.subtract.outer(np.arange(n - start), np.arange(n - start))) <= bw
    tail += rng.normal(size=tail.shape) * mask
    fb = _storage(b_mat, bw)  # factor storage of the new matrix
    g = f.copy()
    for j in range(start, n):  # the new entries in rows and columns from start on
        for i in range(max(start, j - bw), min(n, j + bw + 1)):
            g[j, 2 * bw + i - j] = fb[j, 2 * bw + i - j]
    assert band_lu_nopivot_from(g, band_shape(bw), start, ref_diag) == 0
    full = fb.copy()
    assert band_lu_nopivot(full, band_shape(bw), piv) == 0
    np.testing.assert_allclose(g[:, bw:], full[:, bw:], rtol=1e-12, atol=1e-12)
    x = rng.normal(size=n)
    want = np.linalg.solve(b_mat, x)
    band_solve_nopivot(g, band_shape(bw), x)
    np.testing.assert_allclose(x, want, rtol=0, atol=1e-12 * np.abs(want).max())


def _twisted(a: np.ndarray, bw: int, e: int, ref: float):
    """The twisted factors of a (the middle block [e - bw, e)) from scratch: F as numbered,
    G reversed with the middle block zeroed, both ends eliminated, S their Schur sum."""
    n = a.shape[0]
    m = e - bw
    f = _storage(a, bw)
    rev = a[::-1, ::-1].copy()
    rev[n - e:n - m, n - e:n - m] = 0.0
    g = _storage(rev, bw)
    band = band_shape(bw)
    assert band_lu_nopivot_range(f, band, 0, m, e, ref) == 0
    assert band_lu_nopivot_range(g, band, 0, n - e, n - m, ref) == 0
    s = np.zeros((bw, bw))
    assert twisted_schur(f, g, s, band, e, ref) == 0
    return f, g, s


@pytest.mark.parametrize("bw", [1, 5, 9])
@pytest.mark.parametrize("e", [10, 30, 50])
def test_twisted_factorisation_solves_like_numpy(bw, e):
    """Eliminating a banded matrix from both ends towards a middle block [e - bw, e) (as
    wide as the half bandwidth) and factorising the middle block's Schur complement densely
    solves A x = b like numpy, to 1e-12 of the solution's largest entry."""
    rng = np.random.default_rng(5)
    n = 60
    a, _ = _banded(n, bw, rng, 30.0)
    f, g, s = _twisted(a, bw, e, np.abs(np.diag(a)).max())
    b = rng.normal(size=n)
    want = np.linalg.solve(a, b)
    twisted_solve(f, g, s, band_shape(bw), e, b)
    np.testing.assert_allclose(b, want, rtol=0, atol=1e-12 * np.abs(want).max())


@pytest.mark.parametrize("changes", [(3,), (52,), (3, 52), (31,)],
                         ids=["first-end", "second-end", "both-ends", "middle"])
def test_twisted_refactorisation_of_one_end_equals_a_fresh_one(changes):
    """A change of the matrix at some dofs is refactorised in the twisted order by redoing
    only the end that holds it (from the change to the middle block, through
    band_lu_nopivot_range on the old factors) and the middle block: the factors equal a
    fresh twisted factorisation of the new matrix to round-off, and the solve numpy's."""
    rng = np.random.default_rng(9)
    n, bw, e = 60, 5, 34
    m = e - bw
    a, _ = _banded(n, bw, rng, 30.0)
    ref = np.abs(np.diag(a)).max()
    f, g, s = _twisted(a, bw, e, ref)
    new = a.copy()
    for k in changes:  # a node-like block changes at dofs k, k + 1
        new[k:k + 2, k:k + 2] += rng.normal(size=(2, 2))
    fresh = _twisted(new, bw, e, ref)
    band = band_shape(bw)
    f2, g2 = _storage(new, bw), _storage(new[::-1, ::-1].copy(), bw)
    first, last = min(changes), max(changes) + 1
    top, bottom = min(first, m), n - 1 - last
    if first < e:  # the change reaches the first end's storage or the middle block
        for j in range(top, e):
            for i in range(max(top, j - bw), min(e, j + bw + 1)):
                f[j, 2 * bw + i - j] = f2[j, 2 * bw + i - j]
        assert band_lu_nopivot_range(f, band, top, m, e, ref) == 0
    if bottom < n - e:  # the change lies in the second end
        for j in range(bottom, n - m):
            for i in range(max(bottom, j - bw), min(n - m, j + bw + 1)):
                inside = i >= n - e and j >= n - e  # the middle block: F's share
                g[j, 2 * bw + i - j] = 0.0 if inside else g2[j, 2 * bw + i - j]
        assert band_lu_nopivot_range(g, band, bottom, n - e, n - m, ref) == 0
    assert twisted_schur(f, g, s, band, e, ref) == 0
    np.testing.assert_allclose(f[:e, bw:], fresh[0][:e, bw:], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(g[:n - m, bw:], fresh[1][:n - m, bw:], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(s, fresh[2], rtol=1e-12, atol=1e-12)
    b = rng.normal(size=n)
    want = np.linalg.solve(new, b)
    twisted_solve(f, g, s, band, e, b)
    np.testing.assert_allclose(b, want, rtol=0, atol=1e-12 * np.abs(want).max())


def test_padded_row_products_equal_scipy_and_the_csr_sums():
    """The padded rows give K x and M y as scipy does, and bit for bit the sums of a CSR
    product in its stored order (the padding adds zeros at the end of each row)."""
    case = with_overrides(Case(), {"water_depth": 300.0, "mesh.elements": 30})
    s = assemble(case)
    rng = np.random.default_rng(8)
    x, y = rng.normal(size=(2, s.ndof))
    width, cols, kv, mv = paired_rows(s.stiffness, s.mass)
    ox, oy = np.empty(s.ndof), np.empty(s.ndof)
    rows_matvec2(width, cols, kv, mv, x, y, ox, oy)
    _close(ox, s.stiffness @ x)
    _close(oy, s.mass @ y)
    one = np.empty(s.ndof)
    rows_matvec(width, cols, kv, x, one)
    _close(one, s.stiffness @ x)
    pattern = (abs(s.stiffness) + abs(s.mass)).tocsr()
    pattern.sort_indices()
    assert len(width) == np.diff(pattern.indptr).max()
    k = sp.csr_matrix(s.stiffness)
    for i in range(s.ndof):
        acc = 0.0
        for j in pattern.indices[pattern.indptr[i]:pattern.indptr[i + 1]]:
            acc += k[i, j] * x[j]
        assert one[i] == acc


@pytest.mark.parametrize("span", [None, slice(3, 25)], ids=["whole", "span"])
def test_bending_kernel_equals_the_numpy_hermite_derivatives(span):
    """postpro.bending_kernel (what every snapshot runs) against ref.nodal_derivatives, the
    numpy formula, on a random displacement field of a two-pipe mesh, whole and on a span."""
    from drillriser_ros.engine.assembly import DISP, SLOPE, X, Y
    from drillriser_ros.engine.postpro import bending_kernel

    case = with_overrides(Case(), {"water_depth": 300.0, "mesh.elements": 30})
    s = assemble(case)
    rng = np.random.default_rng(9)
    u = rng.normal(size=s.ndof)
    n = s.z.size
    sl = slice(0, n) if span is None else span
    lo, hi, _ = sl.indices(n)
    ei = 3.3e8
    for pipe in range(s.pipes):
        dofs = np.stack([s.dof(pipe, c, k) for c in (X, Y) for k in (DISP, SLOPE)])
        out = [np.empty((n, 2)) for _ in range(4)]
        bending_kernel(u, dofs.astype(np.int64), s.z, lo, hi, ei, *out)
        pos, slope, moment, shear = out
        for c in (X, Y):
            w, th = u[s.dof(pipe, c, DISP)], u[s.dof(pipe, c, SLOPE)]
            curv, third = ref.nodal_derivatives(w[sl], th[sl], s.z[sl])
            np.testing.assert_array_equal(pos[:, c], w)
            np.testing.assert_array_equal(slope[sl, c], th[sl])
            _close(moment[sl, c], ei * curv)
            _close(shear[sl, c], -ei * third)
            outside = np.ones(n, bool)
            outside[sl] = False
            assert not np.any(moment[outside, c]) and not np.any(slope[outside, c])


@pytest.mark.parametrize("span", [None, slice(3, 25)], ids=["whole", "span"])
def test_von_mises_kernel_equals_the_numpy_form_to_the_bit(span):
    """postpro.von_mises_kernel (what every snapshot runs) gives the numpy form's numbers
    (ref.von_mises_outer, the package's formula before the kernel) exactly, zero outside the
    span."""
    from drillriser_ros.engine.postpro import hoop_stress_outer, von_mises_kernel

    rng = np.random.default_rng(11)
    n = 40
    moment = rng.normal(scale=2e6, size=(n, 2))
    axial = rng.normal(scale=5e7, size=n)
    p_in, p_out = rng.uniform(0, 3e7, size=n), rng.uniform(0, 2e7, size=n)
    r_in, r_out, second = 0.2445, 0.2667, 2.1e-3
    sl = slice(0, n) if span is None else span
    lo, hi, _ = sl.indices(n)
    out = np.empty(n)
    von_mises_kernel(moment, r_out, second, axial, hoop_stress_outer(p_in, p_out, r_in, r_out),
                     -p_out, lo, hi, out)
    bending = np.hypot(moment[:, 0], moment[:, 1]) * r_out / second
    want = ref.von_mises_outer(axial, bending, p_in, p_out, r_in, r_out)
    np.testing.assert_array_equal(out[sl], want[sl])
    outside = np.ones(n, bool)
    outside[sl] = False
    assert not np.any(out[outside])


def test_slip_speed_kernel_equals_the_numpy_form_to_the_bit():
    """limits.slip_speed_kernel (what every replayed and live step runs) gives
    limits.slip_speed's numbers exactly from the global vectors, a node at zero relative
    displacement included."""
    from drillriser_ros.assessments.limits import slip_speed
    from drillriser_ros.engine.slip import slip_speed_kernel

    case = with_overrides(Case(), {"water_depth": 300.0, "mesh.elements": 30})
    s = assemble(case)
    rng = np.random.default_rng(12)
    u, v = rng.normal(size=s.ndof), rng.normal(size=s.ndof)
    tr = s.translational()
    u[tr[4, 2:4]] = u[tr[4, 0:2]]  # node 4: the strings concentric
    out = np.empty(s.nodes)
    slip_speed_kernel(u, v, tr, 0.37, out)
    want = slip_speed(u[tr[:, 0:2]] - u[tr[:, 2:4]], v[tr[:, 0:2]] - v[tr[:, 2:4]], 0.37)
    np.testing.assert_array_equal(out, want)


def test_contact_step_limit_stops_a_correction_at_the_middle_of_the_rounding():
    """A correction that would close a unit from open to beyond G - s/2, or open it from
    there to fully open, is cut so the unit lands at delta = G - s/2 exactly; a correction
    inside the switch, or from open to open, is taken whole."""
    from drillriser_ros.engine.integrator import _contact_step_limit

    tr = np.array([[0, 1, 2, 3]], dtype=np.int64)
    gap, sm = np.array([0.1]), 0.002
    mid = gap[0] - sm / 2
    u = np.array([0.0, 0.0, -0.09, 0.0])  # d = u_riser - u_ds = (0.09, 0): open
    for du, cut in ((np.array([0.0, 0.0, -0.05, 0.01]), True),   # closes deep
                    (np.array([0.0, 0.0, -0.005, 0.0]), False),  # stays open
                    (np.array([0.0, 0.0, -0.0085, 0.0]), False)):  # only into the rounding
        lam = _contact_step_limit(u, du, tr, gap, sm)
        if cut:
            d = (u[:2] - u[2:]) + lam * (du[:2] - du[2:])
            assert 0 < lam < 1 and np.hypot(*d) == pytest.approx(mid, rel=1e-12)
        else:
            assert lam == 1.0
    u_in = np.array([0.0, 0.0, -0.1005, 0.0])  # inside the switch, beyond the middle
    du = np.array([0.0, 0.0, 0.03, 0.0])  # opens it fully
    lam = _contact_step_limit(u_in, du, tr, gap, sm)
    d = (u_in[:2] - u_in[2:]) + lam * (du[:2] - du[2:])
    assert np.hypot(*d) == pytest.approx(mid, rel=1e-12)
    u_mid = np.array([0.0, 0.0, -mid, 0.0])  # from the middle the next correction goes on
    assert _contact_step_limit(u_mid, du, tr, gap, sm) == 1.0


def test_step_history_equals_its_definition():
    """The history vector a converged step leaves, formed from its last residual as
    ((r - M a) + alpha g_n) / (1 + alpha), equals g = a0 M v + K (u + a1 v) - f on the free
    rows (the only ones the next step reads), to round-off, through offset-step substeps with
    contact.

    The fast Newton moves the residual's linear part by K_eff du = -lam r + op J du from the
    factors (``_linear_increment``), so r carries the banded solve's backward error: up to
    2.5e-11 of |K u| measured here (1.6e-11 with the CSR product per iteration). 1e-10 of
    |K u| is 2e-5 N, five times below the smallest Newton tolerance (1e-4 of a load scale of
    at least 1 N), so this also bounds the error of the residual the convergence test reads."""
    from drillriser_ros.engine import Twin
    from drillriser_ros.io.case_file import load_case

    twin = Twin(load_case("config/cases/paper_2000m.yaml", {"mesh.element_length": 50.0}))
    twin.set_inputs(vessel_offset=(60.0, 0.0))
    integ = twin.integrator
    free = twin.structure.free
    for _ in range(30):
        twin.step()
        st = twin.state
        want = integ.history(st.u, st.v, twin.last_forces.vector)
        scale = np.abs(integ.K @ st.u).max()
        np.testing.assert_allclose(st.g[free], want[free], rtol=0, atol=1e-10 * scale)


def test_a_step_takes_any_layout_of_its_inputs():
    """``HHTIntegrator.step`` calls its Newton kernel past numba's dispatcher, with the types of
    its first call, so it hands the kernel its arrays in one layout whatever the caller
    passes: after a first step from contiguous arrays, a step from a state held in strided
    views, with the prescribed values given as lists, equals the same step from contiguous
    arrays to the bit (two twins with the same history)."""
    from drillriser_ros.engine import Twin
    from drillriser_ros.engine.integrator import State
    from drillriser_ros.io.case_file import load_case

    def second_step(strided: bool):
        twin = Twin(load_case("config/cases/paper_2000m.yaml", {"mesh.element_length": 50.0}))
        dyn = twin._dynamics
        st, dt = dyn.state, 0.1
        inputs = dyn.inputs
        top = inputs.follow(dyn._offset + 0.5, dyn._offset_rate, st.t, dt)
        presc = inputs.prescribed(st.t + dt, top, dyn._phase, dyn._elapsed + dt)
        flow = inputs.flow_fn(st.t, dyn._phase, dyn._elapsed)
        twin.integrator.step(st, dt, presc, flow)  # the first call: contiguous arrays
        if strided:
            def view(x):
                out = np.empty(2 * x.size)[::2]
                out[:] = x
                return out
            st = State(st.t, view(st.u), view(st.v), view(st.a), view(st.g))
            presc = tuple(list(np.asarray(p, float)) for p in presc) \
                if isinstance(presc, tuple) else list(np.asarray(presc, float))
        return twin.integrator.step(st, dt, presc, flow)

    (a, ia), (b, ib) = second_step(False), second_step(True)
    for key in ("u", "v", "a", "g"):
        assert np.array_equal(getattr(a, key), getattr(b, key)), key
    assert ia.iterations == ib.iterations


def test_max_abs_is_nan_when_an_entry_is():
    """A residual, correction or acceleration change gone non-finite must fail the Newton
    iteration's and the error control's tests: the largest magnitude of an array with a NaN
    is NaN, not the largest of its other entries (which once let a diverged fast Newton
    iteration pass as converged with a NaN residual)."""
    x = np.array([1.0, np.nan, -3.0])
    assert np.isnan(_max_abs(x))
    assert _max_abs(np.array([1.0, -3.0, 2.0])) == 3.0 and _max_abs(np.zeros(0)) == 0.0
    zero = np.zeros(3)
    assert np.isnan(max_abs_difference(x, zero, np.array([0, 1, 2], dtype=np.int64)))
    assert max_abs_difference(x, zero, np.array([0, 2], dtype=np.int64)) == 3.0


def test_a_newton_step_from_a_non_finite_guess_fails():
    """The fast Newton iteration from a state with a NaN displacement fails (the step then
    raises, and a substep is retried or refused), never a converged step."""
    from dataclasses import replace

    from drillriser_ros.engine import Twin
    from drillriser_ros.engine.integrator import StepFailed
    from drillriser_ros.io.case_file import load_case

    twin = Twin(load_case("config/cases/paper_2000m.yaml", {"mesh.elements": 40}))
    dyn = twin._dynamics
    st = dyn.state
    u = st.u.copy()
    u[np.flatnonzero(twin.integrator._free)[len(u) // 3]] = np.nan
    dt = 0.1
    top = dyn.inputs.follow(dyn._offset, dyn._offset_rate, st.t, dt)
    presc = dyn.inputs.prescribed(st.t + dt, top, dyn._phase + dyn.inputs.sea.omega * dt,
                                  dyn._elapsed + dt)
    with pytest.raises(StepFailed, match="non-finite"):
        twin.integrator.step(replace(st, u=u), dt, presc,
                             dyn.inputs.flow_fn(st.t, dyn._phase, dyn._elapsed))
