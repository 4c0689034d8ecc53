"""Compiled banded linear algebra for the stepper: products, LU with partial pivoting, solves.

Every global matrix of the structure is banded with half bandwidth ``bw`` (see
:mod:`.assembly`). Two storages are used, both C-ordered so the inner loops run over
contiguous memory:

* **row band** ``R[i, bw + j - i] = A[i, j]`` (shape ``(n, 2 bw + 1)``), from which the
  constant part of the iteration matrix is built;
* **factor storage** ``F[j, 2 bw + i - j] = A[i, j]`` (shape ``(n, 3 bw + 1)``): LAPACK's
  ``dgbtrf`` band layout transposed (column j contiguous), with ``bw`` extra rows above for the
  fill-in that row interchanges bring into U. Factors without row interchanges need no
  fill-in rows; they keep the reciprocal pivots in ``F[:, 0]`` for the solves.

The LU is LAPACK's unblocked ``dgbtf2`` algorithm (partial pivoting by rows), written out so
the whole Newton iteration runs in one compiled call without allocating. Kernels release the
GIL (``nogil``) and are cached on disk (``cache``), so the first-call compile is paid once per
machine.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from numba import njit
from numba.extending import overload
from numpy.typing import NDArray


def row_band(matrix: sp.spmatrix, bw: int) -> NDArray:
    """Row band storage R[i, bw + j - i] = A[i, j] of a sparse matrix of half bandwidth bw."""
    coo = matrix.tocoo()
    off = coo.col - coo.row
    if np.any(np.abs(off) > bw):
        raise ValueError("matrix is wider than the given bandwidth")
    out = np.zeros((matrix.shape[0], 2 * bw + 1))
    np.add.at(out, (coo.row, bw + off), coo.data)
    return out


def paired_rows(a: sp.spmatrix, b: sp.spmatrix) -> tuple[tuple, NDArray, NDArray, NDArray]:
    """The union of the patterns of A and B as rows padded to one width: (the width as a
    tuple's length, column indices [n, w], values of A and of B [n, w]).

    Each row keeps its entries in column order, as CSR sorts them, and is padded at its end
    with zeros at its own diagonal, so :func:`rows_matvec` adds the same products in the same
    order as a CSR product does, and the same numbers come out. The width fixed at compile
    time (one specialisation per tuple length, as :func:`band_shape`) unrolls the rows: 2.1
    and 2.7 times as fast as a CSR pair and a single CSR product on the 2000 m case (1920
    dofs, 6 entries a row).
    """
    a = sp.csr_matrix(a)
    b = sp.csr_matrix(b)
    pattern = (abs(a) + abs(b)).tocsr()
    pattern.sort_indices()
    n = pattern.shape[0]
    counts = np.diff(pattern.indptr)
    width = max(int(counts.max()) if n else 1, 1)
    rows = np.repeat(np.arange(n), counts)
    slot = np.arange(pattern.indices.size) - np.repeat(pattern.indptr[:-1], counts)
    cols = np.repeat(np.arange(n, dtype=np.int64)[:, None], width, axis=1)
    va = np.zeros((n, width))
    vb = np.zeros((n, width))
    cols[rows, slot] = pattern.indices
    va[rows, slot] = np.asarray(a[rows, pattern.indices]).ravel()
    vb[rows, slot] = np.asarray(b[rows, pattern.indices]).ravel()
    return (0,) * width, cols, va, vb


@njit(cache=True, nogil=True)
def rows_matvec2(width: tuple, cols: NDArray, va: NDArray, vb: NDArray, x: NDArray,
                 y: NDArray, out_a: NDArray, out_b: NDArray) -> None:
    """out_a = A x and out_b = B y for A, B sharing one padded pattern (:func:`paired_rows`)."""
    w = len(width)
    for i in range(x.shape[0]):
        s1 = 0.0
        s2 = 0.0
        for c in range(w):
            j = cols[i, c]
            s1 += va[i, c] * x[j]
            s2 += vb[i, c] * y[j]
        out_a[i] = s1
        out_b[i] = s2


@njit(cache=True, nogil=True)
def rows_matvec(width: tuple, cols: NDArray, values: NDArray, x: NDArray,
                out: NDArray) -> None:
    """out = A x for A on a padded pattern (one matrix of a :func:`paired_rows` pair)."""
    w = len(width)
    for i in range(x.shape[0]):
        acc = 0.0
        for c in range(w):
            acc += values[i, c] * x[cols[i, c]]
        out[i] = acc


@njit(cache=True, nogil=True)
def band_lu(F: NDArray, bw: int, piv: NDArray) -> int:
    """In-place LU with partial pivoting of the matrix in factor storage F (``dgbtf2``).

    Returns 0, or j + 1 when the pivot of column j is exactly zero (the matrix is singular).
    """
    n = F.shape[0]
    kl = bw
    ku = bw
    kv = kl + ku  # row of the diagonal in factor storage
    # the fill-in rows above the band start zeroed
    for j in range(n):
        for r in range(kv - ku):
            F[j, r] = 0.0
    ju = 0
    info = 0
    for j in range(n):
        km = min(kl, n - 1 - j)
        # pivot: largest |A[j + p, j]|, p = 0..km
        jp = 0
        best = abs(F[j, kv])
        for p in range(1, km + 1):
            val = abs(F[j, kv + p])
            if val > best:
                best = val
                jp = p
        piv[j] = j + jp
        if F[j, kv + jp] == 0.0:
            if info == 0:
                info = j + 1
            continue
        last = min(j + ku + jp, n - 1)
        if last > ju:
            ju = last
        if jp != 0:
            # swap rows j and j + jp in columns j..ju: A[j, c] at F[c, kv + j - c]
            for c in range(j, ju + 1):
                a_idx = kv + j - c
                b_idx = a_idx + jp
                tmp = F[c, a_idx]
                F[c, a_idx] = F[c, b_idx]
                F[c, b_idx] = tmp
        pivot = F[j, kv]
        for p in range(1, km + 1):
            F[j, kv + p] /= pivot
        for c in range(j + 1, ju + 1):
            ajc = F[c, kv + j - c]
            if ajc != 0.0:
                base = kv + j - c
                for p in range(1, km + 1):
                    F[c, base + p] -= F[j, kv + p] * ajc
    return info


#: Floating-point freedoms of the hot loops: reassociation and fused multiply-add, but not
#: the no-NaN / no-infinity assumptions, so non-finite values still fail the pivot and
#: residual checks.
FAST = {"reassoc", "contract", "nsz", "arcp"}

#: A pivot below this fraction of the largest diagonal entry sends :func:`band_lu_nopivot`
#: back to the pivoting factorisation.
PIVOT_RATIO = 1e-10


def band_shape(bw: int) -> tuple[int, ...]:
    """The half bandwidth ``bw`` as the length of a tuple, the form :func:`band_lu_nopivot`
    and :func:`band_solve_nopivot` take it in: numba compiles one specialisation per tuple
    length, so the band loops have a trip count fixed at compile time and are unrolled and
    vectorised (1.6 times as fast as a run-time ``bw`` on the 2000 m case, bw = 9)."""
    return (0,) * int(bw)


@njit(cache=True, nogil=True, fastmath=FAST, error_model="numpy")
def band_max_diagonal(F: NDArray, bw: int) -> float:
    """Largest |A[j, j]| of the matrix in factor storage F (half bandwidth bw)."""
    ref = 0.0
    for j in range(F.shape[0]):
        a = abs(F[j, 2 * bw])
        if a > ref:
            ref = a
    return ref


@njit(cache=True, nogil=True, fastmath=FAST, error_model="numpy", inline="always")
def _eliminate_from(F: NDArray, band: tuple, start: int, stop: int, n: int,
                    tiny: float) -> int:
    """Columns ``start`` to ``stop`` - 1 of the LU without row interchanges of the leading
    ``n`` rows and columns of F (the body of :func:`band_lu_nopivot`); 0, or j + 1 at a pivot
    not above ``tiny``."""
    bw = len(band)
    width = F.shape[1]
    flat = F.ravel()
    kv = 2 * bw
    mult = np.empty(bw + 1)
    # the pivot is carried from the column before, which updates it first: its division
    # then overlaps the rest of that column's update instead of waiting on its store (the
    # same operations on every entry; 1.2 times as fast at bw = 5)
    pivot = flat[start * width + kv] if start < stop else 0.0
    for j in range(start, stop):
        d = j * width + kv  # the diagonal A[j, j]
        if not abs(pivot) > tiny:
            return j + 1
        inv = 1.0 / pivot
        flat[j * width] = inv  # kept for the solves (the column's unused fill-in row)
        if j + bw < n:  # the full band: loops of fixed length
            for p in range(1, bw + 1):
                x = flat[d + p] * inv
                flat[d + p] = x
                mult[p] = x
            o = d + width - 1  # A[j, j + 1]; A[j + 1, j + 1] at o + 1
            ajc = flat[o]
            nxt = flat[o + 1] - mult[1] * ajc
            flat[o + 1] = nxt
            if ajc != 0.0:
                for p in range(2, bw + 1):
                    flat[o + p] -= mult[p] * ajc
            for q in range(2, bw + 1):
                o = (j + q) * width + kv - q  # A[j, j + q]
                ajc = flat[o]
                if ajc != 0.0:
                    for p in range(1, bw + 1):
                        flat[o + p] -= mult[p] * ajc
            pivot = nxt
        else:  # the last bw columns
            km = n - 1 - j
            for p in range(1, km + 1):
                x = flat[d + p] * inv
                flat[d + p] = x
                mult[p] = x
            for q in range(1, km + 1):
                o = (j + q) * width + kv - q
                ajc = flat[o]
                if ajc != 0.0:
                    for p in range(1, km + 1):
                        flat[o + p] -= mult[p] * ajc
            if j + 1 < n:
                pivot = flat[d + width]
    return 0


@njit(cache=True, nogil=True, fastmath=FAST, error_model="numpy")
def band_lu_nopivot(F: NDArray, band: tuple, piv: NDArray) -> int:
    """In-place LU without row interchanges of the matrix in factor storage F, half
    bandwidth ``len(band)`` (see :func:`band_shape`).

    Half the work of :func:`band_lu` (U keeps the bandwidth), for the diagonally heavy
    iteration matrices of implicit dynamics. Returns 0, or j + 1 if the pivot of column j
    falls below ``PIVOT_RATIO`` of the largest diagonal entry (F is then spoiled: assemble it
    again and use :func:`band_lu`). ``piv`` is set to the identity, so :func:`band_lu_solve`
    (with ``upper`` = bw) works on the result as well as :func:`band_solve_nopivot`.

    Written on the flat (C-ordered) storage with explicit offsets and the column's
    multipliers copied to a small buffer: the rank-one update of the trailing block runs
    without index wrap-around checks or aliasing reloads.
    """
    n = F.shape[0]
    for j in range(n):
        piv[j] = j
    return _eliminate_from(F, band, 0, n, n, PIVOT_RATIO * band_max_diagonal(F, len(band)))


@njit(cache=True, nogil=True, fastmath=FAST, error_model="numpy")
def band_lu_nopivot_from(F: NDArray, band: tuple, start: int, ref: float) -> int:
    """Refactorise from column ``start`` a matrix whose leading block (rows and columns below
    ``start``) has not changed since F was factorised by :func:`band_lu_nopivot`.

    On entry F holds the old factors in the columns below ``start`` and in the rows below
    ``start`` of the later columns (U's entries there depend on the leading block only), and
    the *new* matrix's entries in rows and columns from ``start`` on. The trailing block is
    first given the Schur-complement updates of the last ``bw`` eliminated columns, then
    eliminated as usual: the result equals a full factorisation of the new matrix to
    round-off, at a cost proportional to n - start. ``ref`` is the largest diagonal entry of
    the last full factorisation (the pivot test's scale, :func:`band_max_diagonal`). Returns
    0, or j + 1 at a small pivot (F is then spoiled, as with :func:`band_lu_nopivot`).
    """
    n = F.shape[0]
    return band_lu_nopivot_range(F, band, start, n, n, ref)


@njit(cache=True, nogil=True, fastmath=FAST, error_model="numpy")
def band_lu_nopivot_range(F: NDArray, band: tuple, start: int, stop: int, n: int,
                          ref: float) -> int:
    """:func:`band_lu_nopivot_from` on the leading ``n`` rows and columns of F, eliminating
    columns ``start`` to ``stop`` - 1 only: the rows and columns from ``stop`` on are left
    with the Schur complement of the eliminated ones (one end of :func:`twisted_schur`'s
    factorisation). With ``stop`` = ``n`` = ``F.shape[0]``, :func:`band_lu_nopivot_from`."""
    bw = len(band)
    width = F.shape[1]
    flat = F.ravel()
    kv = 2 * bw
    for k in range(max(0, start - bw), start):
        d = k * width + kv
        for q in range(start - k, bw + 1):  # columns c = k + q >= start
            c = k + q
            if c >= n:
                break
            o = c * width + kv - q  # U[k, c]
            ukc = flat[o]
            if ukc != 0.0:
                for p in range(start - k, bw + 1):  # rows k + p >= start
                    if k + p >= n:
                        break
                    flat[o + p] -= flat[d + p] * ukc
    return _eliminate_from(F, band, start, stop, n, PIVOT_RATIO * ref)


@njit(cache=True, nogil=True, fastmath=FAST, error_model="numpy", inline="always")
def _band_forward(fl: NDArray, width: int, band: tuple, b: NDArray, start: int,
                  stop: int) -> None:
    """L y = b for rows start .. stop - 1 (start >= bw), whose band is whole, the bw values
    of y a row reads carried in a tuple as in :func:`_end_backward`."""
    bw = len(band)
    kv = 2 * bw
    if stop <= start:
        return
    w = window(band)
    for p in range(bw, 0, -1):
        w = (b[start - p],) + w[:-1]
    for i in range(start, stop):
        s = 0.0
        for p in range(bw, 0, -1):
            s += fl[(i - p) * width + kv + p] * w[p - 1]
        y = b[i] - s
        b[i] = y
        w = (y,) + w[:-1]


def window(band: tuple) -> tuple:
    """A tuple of ``len(band)`` zeros [float] (compiled code only): the last unknowns of a
    substitution, carried from row to row in registers (:func:`_end_backward`)."""
    raise NotImplementedError("window() is for compiled code")


@overload(window, inline="always")
def _window(band):
    # a tuple's length is not a compile-time constant to numba's typing, so the literal is
    # written for each length met
    ns: dict = {}
    exec("def impl(band):\n    return (" + "0.0, " * band.count + ")\n", ns)
    return ns["impl"]


@njit(cache=True, nogil=True, fastmath=FAST, error_model="numpy", inline="always")
def _end_backward(fl: NDArray, width: int, band: tuple, b: NDArray, e: int) -> None:
    """U x = y for rows e - bw - 1 .. 0, whose band is whole (:func:`band_solve_nopivot`,
    and one end of :func:`twisted_solve`; the loop's start written as e - 1 - bw: given as
    m - 1 the loop ran 30 % slower).

    The bw unknowns a row reads are carried in a tuple, w[q - 1] = x[i + q], not read back
    from b: the chain of rows then waits on no store-to-load round trip (the same sums in
    the same order; 1.4 times as fast at bw = 5)."""
    bw = len(band)
    kv = 2 * bw
    if e - 1 - bw < 0:
        return
    w = window(band)
    for q in range(bw):
        w = (b[e - 1 - q],) + w[:-1]
    for i in range(e - 1 - bw, -1, -1):
        s = 0.0
        for q in range(bw, 0, -1):
            s += fl[(i + q) * width + kv - q] * w[q - 1]
        y = (b[i] - s) * fl[i * width]
        b[i] = y
        w = (y,) + w[:-1]


@njit(cache=True, nogil=True, fastmath=FAST, error_model="numpy")
def band_solve_nopivot(F, band: tuple, b: NDArray) -> None:
    """Solve A x = b in place with the factors of :func:`band_lu_nopivot` (half bandwidth
    ``len(band)``, fixed at compile time like the factorisation's).

    Both substitutions are row-oriented (each unknown one short dot product with the ones
    before it) and multiply by the reciprocal pivots the factorisation keeps in ``F[:, 0]``:
    the substitutions are a chain of dependent updates, and a division in that chain and
    the store-to-load round trips of the column-oriented form cost 1.3 times as much.
    """
    bw = len(band)
    n = F.shape[0]
    width = F.shape[1]
    flat = F.ravel()
    kv = 2 * bw
    # L y = b: y[i] = b[i] - sum_p L[i, i - p] y[i - p], L[i, c] at F[c, kv + i - c]
    for i in range(1, min(bw, n)):
        s = b[i]
        for p in range(1, i + 1):
            s -= flat[(i - p) * width + kv + p] * b[i - p]
        b[i] = s
    _band_forward(flat, width, band, b, bw, n)
    # U x = y: x[i] = (y[i] - sum_q U[i, i + q] x[i + q]) / U[i, i], U[i, c] at F[c, kv + i - c]
    for i in range(n - 1, max(n - 1 - bw, -1), -1):
        s = b[i]
        for q in range(1, n - i):
            s -= flat[(i + q) * width + kv - q] * b[i + q]
        b[i] = s * flat[i * width]
    _end_backward(flat, width, band, b, n)


@njit(cache=True, nogil=True, fastmath=FAST, error_model="numpy")
def band_lu_solve(F: NDArray, bw: int, piv: NDArray, b: NDArray, upper: int = -1) -> None:
    """Solve A x = b in place (b becomes x) with the factors of :func:`band_lu` (or of
    :func:`band_lu_nopivot` with ``upper`` = bw: U then has bw superdiagonals, not 2 bw)."""
    n = F.shape[0]
    width = F.shape[1]
    flat = F.ravel()
    kl = bw
    kv = 2 * bw
    up = kv if upper < 0 else upper
    for j in range(n - 1):
        lm = min(kl, n - 1 - j)
        p = piv[j]
        if p != j:
            tmp = b[p]
            b[p] = b[j]
            b[j] = tmp
        bj = b[j]
        if bj != 0.0:
            d = j * width + kv
            for r in range(1, lm + 1):
                b[j + r] -= flat[d + r] * bj
    for j in range(n - 1, -1, -1):
        d = j * width + kv
        bj = b[j] / flat[d]
        b[j] = bj
        if bj != 0.0:
            lo = max(0, j - up)
            for i in range(lo, j):
                b[i] -= flat[d + i - j] * bj


# Twisted factorisation: the matrix eliminated from both ends towards a middle block.
#
# The dofs split into T = [0, m), M = [m, e) and B = [e, n) with e - m = bw, so T and B do
# not couple. F holds the matrix as numbered with T's columns eliminated (its rows from e on
# are unused); G holds it in the reversed dof order, M x M set to zero, with B's columns
# eliminated (its rows from n - m on unused). Each leaves its share of the Schur complement
# of M; their sum S is factorised densely. A change in T is refactorised from its column to
# m, one in B from its column to e: each stretch between the change and the middle.


#: Weight of the latest contact change in the running mean of the refactorisation length of
#: each dof order (:func:`.integrator._refactor`, :func:`.split.split_refactor`).
ORDER_WEIGHT = 0.1
#: Another dof order is taken (with a full factorisation) when its running mean length is
#: shorter by more than this fraction of the matrix.
ORDER_MARGIN = 0.1


@njit(cache=True, nogil=True)
def twisted_length(s_num: int, s_rev: int, n: int, twist: int, twist_end: int) -> int:
    """Dofs a twisted refactorisation of ``n`` dofs about the middle block [``twist``,
    ``twist_end``) redoes for changes from dof ``s_num`` as numbered to dof ``s_rev``
    reversed: each end's stretch to the middle."""
    length = 0
    if s_num < twist_end:
        length += twist - min(s_num, twist)
    if s_rev < n - twist_end:
        length += n - twist_end - s_rev
    return length


@njit(cache=True, nogil=True, fastmath=FAST, error_model="numpy")
def twisted_schur(F: NDArray, G: NDArray, S: NDArray, band: tuple, e: int,
                  ref: float) -> int:
    """S [bw, bw] = the Schur complement of the middle block [e - bw, e) left in F (as
    numbered) and G (reversed) by :func:`band_lu_nopivot_range`, factorised in place without
    row interchanges (unit L below the diagonal, U above, the reciprocal pivots on it).
    Returns 0, or i + 1 at a pivot not above ``PIVOT_RATIO`` ``ref``."""
    bw = len(band)
    n = F.shape[0]
    kv = 2 * bw
    m = e - bw
    for j in range(bw):  # the block is bw wide: every entry lies within the band
        cj = m + j
        rj = n - 1 - cj
        for i in range(bw):
            S[i, j] = F[cj, kv + i - j] + G[rj, kv + j - i]
    tiny = PIVOT_RATIO * ref
    for k in range(bw):
        pivot = S[k, k]
        if not abs(pivot) > tiny:
            return k + 1
        inv = 1.0 / pivot
        for i in range(k + 1, bw):
            S[i, k] *= inv
        for j in range(k + 1, bw):
            ukj = S[k, j]
            if ukj != 0.0:
                for i in range(k + 1, bw):
                    S[i, j] -= S[i, k] * ukj
        S[k, k] = inv
    return 0


@njit(cache=True, nogil=True, fastmath=FAST, error_model="numpy", inline="always")
def _end_forward(fl: NDArray, width: int, band: tuple, b: NDArray, e: int) -> None:
    """One end's L y = b of :func:`twisted_solve`: rows 1 .. e - 1, columns below e - bw (b
    may be a reversed view: its indices run forwards either way)."""
    bw = len(band)
    kv = 2 * bw
    for i in range(1, min(bw, e - bw)):
        s = 0.0
        for p in range(i, 0, -1):
            s += fl[(i - p) * width + kv + p] * b[i - p]
        b[i] -= s
    _band_forward(fl, width, band, b, bw, e - bw)  # the band whole
    for i in range(max(e - bw, 1), e):  # the middle block's rows
        s = 0.0
        for p in range(min(bw, i), i - e + bw, -1):
            s += fl[(i - p) * width + kv + p] * b[i - p]
        b[i] -= s


@njit(cache=True, nogil=True, fastmath=FAST, error_model="numpy")
def twisted_solve(F: NDArray, G: NDArray, S: NDArray, band: tuple, e: int,
                  b: NDArray) -> None:
    """Solve A x = b in place with the twisted factors (F, G, S) of the middle block
    [e - bw, e) (see :func:`twisted_schur`): both ends' forward substitutions, the middle
    block, then both ends' back substitutions, row-oriented as in
    :func:`band_solve_nopivot`."""
    bw = len(band)
    m = e - bw
    n = F.shape[0]
    width = F.shape[1]
    ff = F.ravel()
    fg = G.ravel()
    nr = n - m  # G's rows in use (its columns below n - e eliminated)
    rb = b[::-1]  # B in the reversed order, as G holds it
    _end_forward(ff, width, band, b, e)
    _end_forward(fg, width, band, rb, nr)
    # the middle block
    for i in range(1, bw):
        s = 0.0
        for k in range(i):
            s += S[i, k] * b[m + k]
        b[m + i] -= s
    for i in range(bw - 1, -1, -1):
        s = 0.0
        for k in range(i + 1, bw):
            s += S[i, k] * b[m + k]
        b[m + i] = (b[m + i] - s) * S[i, i]
    # both ends' U, from the middle outwards
    _end_backward(ff, width, band, b, e)
    _end_backward(fg, width, band, rb, nr)
