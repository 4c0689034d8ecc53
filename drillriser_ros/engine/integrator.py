"""Implicit time integration: HHT-alpha (Newmark average acceleration at alpha = 0) with Newton.

Equation of motion with Rayleigh damping C = a0 M + a1 K and state-dependent loads f(u, v, t):
    M a_{n+1} + (1 + alpha) g_{n+1} - alpha g_n = 0,   g = C v + K u - f(u, v, t),
with beta = (1 - alpha)^2 / 4 and gamma = 1/2 - alpha. Newton iterates on u_{n+1} with the
consistent tangent (drag and contact blocks included); prescribed dofs are eliminated by
zeroing their rows and columns.

The whole Newton iteration of a step runs in one compiled call (:func:`newton_kernel`): force
evaluation, residual, banded LU with partial pivoting and solve, on work arrays that live with
the integrator, so a step allocates nothing and releases the GIL. The fast path is modified
Newton (the LU is kept across iterations and steps while the residual falls at least tenfold
per iteration); the robust path (a retried step) refactors every iteration and globalises it
with a backtracking line search.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from .assembly import Structure
from .banded import (
    ORDER_MARGIN,
    ORDER_WEIGHT,
    band_lu,
    band_lu_nopivot,
    band_lu_nopivot_from,
    band_lu_nopivot_range,
    band_lu_solve,
    band_max_diagonal,
    band_shape,
    band_solve_nopivot,
    paired_rows,
    row_band,
    rows_matvec,
    rows_matvec2,
    twisted_length,
    twisted_schur,
    twisted_solve,
)
from .bundles import (
    Coefficients,
    CompiledCall,
    Factors,
    Flow,
    ForceOut,
    IterationMatrix,
    Loads,
    Matrices,
    NewtonOptions,
    NewtonWork,
    Predictor,
    Scheme,
    Slots,
    StaticWork,
    Unknowns,
)
from .forces import ForceModel, Forces, ForceWork, evaluate, forces_kernel
from .split import SPLIT, fits, split_refactor, split_solve, tangent_moved


@dataclass(frozen=True)
class State:
    """Time-step state of the discretised structure (small and copyable)."""

    #: Time [s].
    t: float
    #: Displacements and slopes [m, -].
    u: NDArray
    #: Velocities [m/s, 1/s].
    v: NDArray
    #: Accelerations [m/s^2, 1/s^2].
    a: NDArray
    #: History vector g_n = C v + K u - f at time t [N] (HHT-alpha needs it).
    g: NDArray

    def copy(self) -> State:
        """A deep copy (arrays copied)."""
        return State(self.t, self.u.copy(), self.v.copy(), self.a.copy(), self.g.copy())


@dataclass(frozen=True)
class StepInfo:
    """What one step did."""

    converged: bool
    iterations: int
    residual: float
    forces: Forces


@dataclass(frozen=True)
class SubstepSlots:
    """Per substep length dt / 2^k (k < levels) of one step length dt [s]: the LU slot of
    :func:`_refactor` (factors, pivots, state, scales, closed units and node blocks at
    factorisation) and the constant iteration matrix (values on K's padded rows, column band
    as numbered and reversed), stacked along the first axis (:class:`.bundles.Slots`)."""

    dt: float
    levels: int
    arrays: Slots


class StepFailed(RuntimeError):
    """Newton did not converge or produced non-finite values."""


def rayleigh_coefficients(ratio: float, f_low: float, f_high: float) -> tuple[float, float]:
    """(a0 [1/s], a1 [s]) giving damping ``ratio`` at the two frequencies [Hz]."""
    w1, w2 = 2 * math.pi * f_low, 2 * math.pi * f_high
    return 2 * ratio * w1 * w2 / (w1 + w2), 2 * ratio / (w1 + w2)


FlowFn = Callable[[float], tuple[NDArray, NDArray]]

#: Status codes of :func:`newton_kernel`.
CONVERGED, NOT_CONVERGED, NON_FINITE, SINGULAR, STALLED = 0, 1, 2, 3, 4
#: Consecutive static Newton iterations whose line search had to shorten the step before
#: the static solve gives up on plain Newton (an indefinite tangent: a drillstring in
#: compression not yet held by the wall) and continues pseudo-transiently.
STATIC_MAX_CUTS = 4
#: Backtracking halvings of the fast path when a correction overshoots (a unit closed hard).
MAX_BACKTRACKS = 6
#: Halvings of the robust path's line search.
MAX_LINE_SEARCH = 12
#: A Newton correction below this fraction of the largest displacement [m] (+ 1 m) is
#: round-off: the iteration has converged as far as double precision allows.
DU_ROUNDOFF = 1e-12


@njit(cache=True, nogil=True)
def _max_abs(x: NDArray) -> float:
    """max |x[i]| (0 for none), NaN if any entry is NaN: a residual or correction gone
    non-finite must fail the tests it meets, not pass them as 0."""
    m = 0.0
    for i in range(x.shape[0]):
        a = abs(x[i])
        if a > m:
            m = a
        elif a != a:
            return a
    return m


@njit(cache=True, nogil=True)
def max_abs_difference(x: NDArray, y: NDArray, index: NDArray) -> float:
    """max |x[i] - y[i]| over the indices ``index`` (0 for none), NaN if any is NaN (as
    :func:`_max_abs`)."""
    m = 0.0
    for k in range(index.shape[0]):
        i = index[k]
        a = abs(x[i] - y[i])
        if a > m:
            m = a
        elif a != a:
            return a
    return m


@njit(cache=True, nogil=True)
def _norm2(x: NDArray) -> float:
    s = 0.0
    for i in range(x.shape[0]):
        s += x[i] * x[i]
    return math.sqrt(s)


@njit(cache=True, nogil=True)
def _state_and_forces(uu: NDArray, vv: NDArray, aa: NDArray, known: Predictor,
                      coef: Coefficients, presc: NDArray, loads: Loads, flow: Flow,
                      fo: ForceOut) -> None:
    """vv, aa at displacement uu from the Newmark relations (prescribed dofs from
    ``known.pv``, ``pa`` when given), and the forces and their tangents there
    (:func:`forces_kernel`): what every residual evaluation starts with."""
    u_star, v_star = known.u_star, known.v_star
    c_a, gdt = coef.c_a, coef.gdt
    for i in range(uu.shape[0]):
        ai = (uu[i] - u_star[i]) * c_a
        aa[i] = ai
        vv[i] = v_star[i] + gdt * ai
    if known.has_pv:
        pv, pa = known.pv, known.pa
        for k in range(presc.shape[0]):
            vv[presc[k]] = pv[k]
            aa[presc[k]] = pa[k]
    forces_kernel(loads, uu, vv, flow, fo)


@njit(cache=True, nogil=True)
def _residual(uu: NDArray, vv: NDArray, aa: NDArray, kuf: NDArray, first: bool,
              known: Predictor, coef: Coefficients, mat: Matrices, loads: Loads, flow: Flow,
              keff: NDArray, work: NewtonWork, fo: ForceOut) -> float:
    """Residual ``work.r`` of the HHT equation at displacement uu; returns max|f| (the load
    scale).

    Fills vv, aa from the Newmark relations (prescribed dofs from ``known.pv``, ``pa`` when
    given) and r = M (a + op a0 v) + op (K (u + a1 v) - f) - alpha g_n (zero on prescribed
    dofs); ``kuf`` is work.

    The linear part is affine in u with the constant iteration matrix ``keff`` (values on K's
    padded rows, (c_a + op a0 gdt c_a) M + op (1 + a1 gdt c_a) K): the ``first`` call of a
    step evaluates it at u0 = uu with two products and keeps it in ``work.base``; later calls
    add keff (uu - u0), one product.
    """
    r, tmp1, tmp2, u0, base = work.r, work.tmp1, work.tmp2, work.u0, work.base
    op, alpha, a0, a1 = coef.op, coef.alpha, coef.a0, coef.a1
    width, cols, free = mat.width, mat.cols, mat.free
    g_n, f = known.g_n, fo.f
    n = uu.shape[0]
    _state_and_forces(uu, vv, aa, known, coef, mat.presc, loads, flow, fo)
    fmax = 0.0
    if first:
        opa0 = op * a0
        for i in range(n):
            tmp1[i] = uu[i] + a1 * vv[i]
            tmp2[i] = aa[i] + opa0 * vv[i]
        # kuf <- K (u + a1 v), r <- M (a + op a0 v)
        rows_matvec2(width, cols, mat.kv, mat.mv, tmp1, tmp2, kuf, r)
        for i in range(n):
            bi = r[i] + op * kuf[i]
            base[i] = bi
            u0[i] = uu[i]
            fi = f[i]
            r[i] = (bi - op * fi - alpha * g_n[i]) if free[i] else 0.0
            if abs(fi) > fmax:
                fmax = abs(fi)
        return fmax
    for i in range(n):
        tmp1[i] = uu[i] - u0[i]
    # r <- keff (u - u0) + base - op f - alpha g_n, in one pass (the sums in the order of
    # rows_matvec)
    w = len(width)
    for i in range(n):
        acc = 0.0
        for c in range(w):
            acc += keff[i, c] * tmp1[cols[i, c]]
        fi = f[i]
        r[i] = ((acc + base[i]) - op * fi - alpha * g_n[i]) if free[i] else 0.0
        if abs(fi) > fmax:
            fmax = abs(fi)
    return fmax


@njit(cache=True, nogil=True)
def _residual_lin(uu: NDArray, vv: NDArray, aa: NDArray, known: Predictor, coef: Coefficients,
                  mat: Matrices, loads: Loads, flow: Flow, work: NewtonWork,
                  fo: ForceOut) -> float:
    """:func:`_residual` with its linear part M (a + op a0 v) + op K (u + a1 v) given
    (``work.lin``, kept up to date by the fast Newton with :func:`_linear_increment`)."""
    n = uu.shape[0]
    _state_and_forces(uu, vv, aa, known, coef, mat.presc, loads, flow, fo)
    r, lin, free, f, g_n = work.r, work.lin, mat.free, fo.f, known.g_n
    op, alpha = coef.op, coef.alpha
    fmax = 0.0
    for i in range(n):
        fi = f[i]
        r[i] = (lin[i] - op * fi - alpha * g_n[i]) if free[i] else 0.0
        if abs(fi) > fmax:
            fmax = abs(fi)
    return fmax


@njit(cache=True, nogil=True)
def _assemble_factor(F, cT, bw, tr, blk_mask, jd, jv, op, cv, sigma, mdiag, record) -> None:
    """F = constant band + per-node blocks -op (jd + cv jv) (free x free) (+ sigma diag(M));
    the blocks into ``record`` (see :func:`_add_node_blocks`)."""
    n = F.shape[0]
    width = cT.shape[1]
    for j in range(n):
        for q in range(bw):
            F[j, q] = 0.0
        for q in range(width):
            F[j, bw + q] = cT[j, q]
    if sigma != 0.0:
        for j in range(n):
            F[j, 2 * bw] += sigma * mdiag[j]
    _add_node_blocks(F, bw, tr, blk_mask, jd, jv, op, cv, 0, n, record)


@njit(cache=True, nogil=True)
def _add_node_blocks(F, bw, tr, blk_mask, jd, jv, op, cv, start, end, record) -> None:
    """F += -op B_p, B_p = (jd + cv jv) (free x free), for the nodes whose translational dofs
    all lie in [``start``, ``end``); with a ``record`` [units, m, m] (empty: none) the
    blocks B_p go there too, so what the factors hold is known exactly (the fast Newton's
    :func:`_linear_increment` reads them)."""
    kv = 2 * bw
    m = tr.shape[1]
    keep = record.shape[0] > 0
    for p in range(tr.shape[0]):
        lo = tr[p, 0]
        hi = lo
        for a in range(1, m):
            lo = min(lo, tr[p, a])
            hi = max(hi, tr[p, a])
        if lo < start or hi >= end:
            continue
        for a in range(m):
            i = tr[p, a]
            for b in range(m):
                msk = blk_mask[p, a, b]
                blk = (jd[p, a, b] + cv * jv[p, a, b]) * msk
                if keep:
                    record[p, a, b] = blk
                if msk != 0.0:
                    j = tr[p, b]
                    F[j, kv + i - j] += -op * blk


@njit(cache=True, nogil=True)
def _factorise(F, cT, bw, band, tr, blk_mask, jd, jv, op, cv, sigma, mdiag, piv) -> int:
    """Assemble (:func:`_assemble_factor`) and factorise the iteration matrix: without row
    interchanges, or with them when a pivot is small. Returns the superdiagonals of U for
    :func:`_solve` (bw or 2 bw), or 0 if the matrix is singular."""
    none = np.zeros((0, tr.shape[1], tr.shape[1]))
    _assemble_factor(F, cT, bw, tr, blk_mask, jd, jv, op, cv, sigma, mdiag, none)
    if band_lu_nopivot(F, band, piv) == 0:
        return bw
    # a small pivot: factorise again with row interchanges
    _assemble_factor(F, cT, bw, tr, blk_mask, jd, jv, op, cv, sigma, mdiag, none)
    return 2 * bw if band_lu(F, bw, piv) == 0 else 0


@njit(cache=True, nogil=True)
def _solve(F, bw, band, piv, b, upper) -> None:
    """b <- A^-1 b with the factors of :func:`_factorise` (``upper`` as it returned)."""
    if upper == bw:
        band_solve_nopivot(F, band, b)
    else:
        band_lu_solve(F, bw, piv, b, upper)


@njit(cache=True, nogil=True)
def _reverse(b) -> None:
    n = b.shape[0]
    for i in range(n // 2):
        t = b[i]
        b[i] = b[n - 1 - i]
        b[n - 1 - i] = t


@njit(cache=True, nogil=True)
def _solve_factors(mat: Matrices, fac: Factors, op: float, b: NDArray) -> None:
    """b <- A^-1 b with the factors :func:`_refactor` left in ``fac``, in the dof order
    ``fac.state[3]`` (0: as numbered, 1: reversed, 2: twisted about the middle block
    [``mat.twist``, ``mat.twist_end``)), or b <- P^-1 b with split factors (3,
    :func:`.split.split_solve`; ``op`` = 1 + alpha)."""
    direction = fac.state[3]
    if direction == SPLIT:
        split_solve(mat, fac, op, b)
        return
    if direction == 2:
        twisted_solve(fac.F, fac.G, fac.S, mat.band, mat.twist_end, b)
        return
    if direction == 1:
        _reverse(b)
    _solve(fac.F, mat.bw, mat.band, fac.piv, b, fac.state[2])
    if direction == 1:
        _reverse(b)


@njit(cache=True, nogil=True)
def _assemble_range(F, cT, bw, tr, blk_mask, jd, jv, op, cv, start, end, node_end,
                    record) -> None:
    """:func:`_assemble_factor` restricted to the rows and columns in [``start``, ``end``)
    and the node blocks of the nodes whose translational dofs all lie in [``start``,
    ``node_end``); the rest of F is kept."""
    width = cT.shape[1]
    for j in range(start, end):
        for q in range(max(0, start - j + bw), min(width, end - j + bw)):
            F[j, bw + q] = cT[j, q]  # rows j - bw + q in [start, end)
    _add_node_blocks(F, bw, tr, blk_mask, jd, jv, op, cv, start, node_end, record)


#: A refactorisation also redoes the closed units whose tangent dF/dd + cv dF/dd_dot moved by
#: more than this fraction of their node's smallest constant diagonal since the factors took
#: it (the rounded spring's tangent grows with the penetration); a slow iteration with no unit
#: opened or closed and none so moved refactorises fully. docs/model.md, "Partial
#: refactorisation".
TANGENT_CHANGE = 0.2


@njit(cache=True, nogil=True)
def _refactor(mat: Matrices, itm: IterationMatrix, fac: Factors, fo: ForceOut, op: float,
              cv: float, partial: bool) -> int:
    """Factorise the iteration matrix of a step, reusing what the last factorisation allows.

    When the factors in F are valid (without row interchanges) and only some contact units
    changed state since, the leading block of the matrix up to the first changed node is
    the same up to the drag tangents (modified Newton tolerates those being older), so only
    the trailing block is assembled and factorised again (:func:`band_lu_nopivot_from`).
    The factors are kept in one of three dof orders, as numbered (bottom to top), reversed,
    or twisted (eliminated from both ends towards a middle block, :func:`_refactor_twisted`),
    so a rattle near either end, or changes spread along the string, refactorise a short
    stretch: the order is the one whose running mean length over the recent contact changes
    is shortest, taken (with a full factorisation) when it is shorter than the current one's
    by :data:`.banded.ORDER_MARGIN` of the matrix. The stretch redone also takes along every
    closed unit whose contact tangent dF/dd + cv dF/dd_dot moved by more than
    :data:`TANGENT_CHANGE` of its node's smallest constant diagonal since the factors took it
    (``fac.blocks`` [units, m, m]: the node blocks jd + cv jv the factors hold, updated here
    for the refactorised nodes), so a slow iteration with no unit opened or closed redoes the
    moved units' stretch. Otherwise (no valid factors, nothing changed or moved, another
    order is due, or ``partial`` False) a full factorisation, as :func:`_factorise`.

    ``fac.state`` [6]: (factors valid, factorisations, upper, order, partial factorisations,
    dofs refactorised by them in all); ``fac.scales`` [4]: (largest diagonal of the last full
    factorisation, mean length as numbered, reversed and twisted, as fractions of n).
    Returns ``upper`` (bw or 2 bw), or 0 if the matrix is singular.
    """
    F, piv, lu_state, lu_f, lu_active, lu_blk = (fac.F, fac.piv, fac.state, fac.scales,
                                                 fac.active, fac.blocks)
    cT, cT_rev = itm.band, itm.band_rev
    bw, band, tr, tr_rev, blk_mask = mat.bw, mat.band, mat.tr, mat.tr_rev, mat.blk_mask
    jd, jv, ca = fo.jd, fo.jv, fo.c_active
    n = F.shape[0]
    m = tr.shape[1]
    order = lu_state[3]
    start = 0
    first = -1
    last = -1
    for p in range(ca.shape[0]):
        if ca[p] != lu_active[p]:
            if first < 0:
                first = p
            last = p
    if TANGENT_CHANGE > 0.0 and m == 4:
        for p in range(ca.shape[0]):
            if not ca[p]:
                continue
            if tangent_moved(p, mat, cT, fo, cv, lu_blk, TANGENT_CHANGE):
                if first < 0 or p < first:
                    first = p
                if p > last:
                    last = p
    twist, twist_end = mat.twist, mat.twist_end
    s_num = n
    s_rev = n
    if first >= 0:
        s_num = tr[first, 0]
        s_rev = tr_rev[last, m - 1]
        for a in range(m):
            s_num = min(s_num, tr[first, a])
            s_rev = min(s_rev, tr_rev[last, a])
        w = ORDER_WEIGHT
        lu_f[1] = (1.0 - w) * lu_f[1] + w * (n - s_num) / n
        lu_f[2] = (1.0 - w) * lu_f[2] + w * (n - s_rev) / n
        if twist > 0:
            length = twisted_length(s_num, s_rev, n, twist, twist_end)
            lu_f[3] = (1.0 - w) * lu_f[3] + w * length / n
    reuse = first >= 0 and partial and lu_state[0] == 1 and lu_state[2] == bw
    best = order
    for o in range(3 if twist > 0 else 2):
        if lu_f[1 + o] < lu_f[1 + best]:
            best = o
    if best != order and lu_f[1 + best] < lu_f[1 + order] - ORDER_MARGIN:
        order = best
        reuse = False
    lu_state[3] = order
    if order == 2:
        upper = _refactor_twisted(mat, itm, fac, fo, op, cv, s_num, s_rev, reuse)
        if upper > 0:
            return upper
        order = 0  # a small pivot: the factorisations below, as numbered
        lu_state[3] = 0
    elif reuse:
        start = s_num if order == 0 else s_rev
    cTo = cT_rev if order == 1 else cT
    tro = tr_rev if order == 1 else tr
    if start > 0:
        lu_state[4] += 1
        lu_state[5] += n - start
        _assemble_range(F, cTo, bw, tro, blk_mask, jd, jv, op, cv, start, n, n, lu_blk)
        if band_lu_nopivot_from(F, band, start, lu_f[0]) == 0:
            return bw
    else:
        # (no pseudo-transient shift, so the diagonal-mass argument is not read)
        _assemble_factor(F, cTo, bw, tro, blk_mask, jd, jv, op, cv, 0.0, lu_f, lu_blk)
        lu_f[0] = band_max_diagonal(F, bw)
        if band_lu_nopivot(F, band, piv) == 0:
            return bw
    # a small pivot: factorise again with row interchanges
    _assemble_factor(F, cTo, bw, tro, blk_mask, jd, jv, op, cv, 0.0, lu_f, lu_blk)
    return 2 * bw if band_lu(F, bw, piv) == 0 else 0


def twist_block(tr: NDArray, bw: int, ndof: int) -> tuple[int, int]:
    """The middle block [e - bw, e) of the twisted order: e the first dof from the middle on
    that no node's translational dofs ``tr`` [units, k] straddle (a node's contact block then
    lies in the first end's storage, which holds the middle block too, or in the second's,
    never across). (0, 0), no twisted order, if the structure has no such dof."""
    if tr.shape[0] == 0 or ndof < 4 * bw:
        return 0, 0
    lo = tr.min(axis=1)
    hi = tr.max(axis=1)
    for e in range(ndof // 2, ndof - bw):
        if not np.any((lo < e) & (hi >= e)):
            return e - bw, e
    return 0, 0


@njit(cache=True, nogil=True)
def _refactor_twisted(mat: Matrices, itm: IterationMatrix, fac: Factors, fo: ForceOut,
                      op: float, cv: float, s_num: int, s_rev: int, reuse: bool) -> int:
    """:func:`_refactor` in the twisted order: the matrix as numbered in ``fac.F`` eliminated
    up to ``mat.twist``, in the reversed order in ``fac.G`` up to ``mat.twist_end``, the
    middle block's Schur complement in ``fac.S`` (:func:`.banded.twisted_schur`). With
    ``reuse`` only the ends with a change are redone: F from dof ``s_num`` if it lies before
    the middle block's end, G from (reversed) dof ``s_rev`` if it lies before its start.
    Returns bw, or 0 at a small pivot (the factors are then spoiled)."""
    F, G, S, lu_state, lu_f, lu_blk = fac.F, fac.G, fac.S, fac.state, fac.scales, fac.blocks
    bw, band, tr, tr_rev, blk_mask = mat.bw, mat.band, mat.tr, mat.tr_rev, mat.blk_mask
    jd, jv = fo.jd, fo.jv
    n = F.shape[0]
    t, e = mat.twist, mat.twist_end
    nb, nr = n - e, n - t
    top = min(s_num, t) if reuse else 0
    bottom = s_rev if reuse else 0
    redo_top = not reuse or s_num < e
    redo_bottom = not reuse or s_rev < nb
    if not reuse:
        lu_state[3] = 2
        _assemble_range(F, itm.band, bw, tr, blk_mask, jd, jv, op, cv, 0, e, e, lu_blk)
        _assemble_range(G, itm.band_rev, bw, tr_rev, blk_mask, jd, jv, op, cv, 0, nr, nb,
                        lu_blk)
        ref = max(band_max_diagonal(F[:e], bw), band_max_diagonal(G[:nb], bw))
        lu_f[0] = ref
    else:
        lu_state[4] += 1
        lu_state[5] += twisted_length(s_num, s_rev, n, t, e)
        if redo_top:
            _assemble_range(F, itm.band, bw, tr, blk_mask, jd, jv, op, cv, top, e, e, lu_blk)
        if redo_bottom:
            _assemble_range(G, itm.band_rev, bw, tr_rev, blk_mask, jd, jv, op, cv, bottom,
                            nr, nb, lu_blk)
    if redo_bottom:
        # the middle block's entries are F's: G starts its share of the complement at zero
        kv = 2 * bw
        for j in range(max(nb, bottom), nr):
            for i in range(max(nb, j - bw), min(nr, j + bw + 1)):
                G[j, kv + i - j] = 0.0
    ref = lu_f[0]
    if redo_top and band_lu_nopivot_range(F, band, top, t, e, ref) != 0:
        return 0
    if redo_bottom and band_lu_nopivot_range(G, band, bottom, nb, nr, ref) != 0:
        return 0
    if twisted_schur(F, G, S, band, e, ref) != 0:
        return 0
    return bw


@njit(cache=True, nogil=True)
def _linear_increment(kdu, r, lam, du, tr, lu_blk, op, free) -> None:
    """kdu = K_eff du on the free rows, for du = lam s with s = -A^-1 r from the factors of
    A = K_eff - op J (J the node blocks they hold, ``lu_blk``): A s = -r, so
    K_eff du = -lam r + op J du, node blocks instead of a product by K_eff."""
    n = kdu.shape[0]
    for i in range(n):
        kdu[i] = -lam * r[i] if free[i] else 0.0
    m = tr.shape[1]
    for p in range(tr.shape[0]):
        for a in range(m):
            i = tr[p, a]
            acc = 0.0
            for b in range(m):
                acc += lu_blk[p, a, b] * du[tr[p, b]]
            kdu[i] += op * acc


#: Newton iterations of a step in which :func:`_contact_step_limit` applies (later ones take
#: the full correction, so units taking turns cannot stall the iteration).
STEP_LIMIT_ITERATIONS = 4


@njit(cache=True, nogil=True)
def _contact_step_limit(u, du, tr, cgap, sm) -> float:
    """Largest fraction (at most 1) of the correction du that takes no contact unit across its
    rounded switch in one go: a unit that would close from open (delta < G - s) to beyond
    the middle of the rounding's lower half (delta* = G - s/2), or open from beyond it to
    fully open, stops at delta*; from there the next correction may go on.

    With the spring 18 times a node's inertia term at the substeps a rattle takes, Newton's
    correction with the unit's status of the last iterate lands it metres deep or well clear,
    and the next one back: the iteration flips the unit to and fro."""
    lam = 1.0
    if tr.shape[1] < 4 or sm <= 0.0:
        return lam
    for p in range(tr.shape[0]):
        g = cgap[p]
        dx = u[tr[p, 0]] - u[tr[p, 2]]
        dy = u[tr[p, 1]] - u[tr[p, 3]]
        ex = du[tr[p, 0]] - du[tr[p, 2]]
        ey = du[tr[p, 1]] - du[tr[p, 3]]
        d0 = math.sqrt(dx * dx + dy * dy)
        x1 = dx + ex
        y1 = dy + ey
        d1 = math.sqrt(x1 * x1 + y1 * y1)
        lo = g - sm
        mid = g - 0.5 * sm
        closing = d0 < lo and d1 > mid
        opening = d0 > mid * (1.0 + 1e-9) and d1 < lo
        if not (closing or opening):
            continue
        # |d + t e| = mid: the root on the way
        qa = ex * ex + ey * ey
        qb = 2.0 * (dx * ex + dy * ey)
        qc = d0 * d0 - mid * mid
        root = math.sqrt(max(qb * qb - 4.0 * qa * qc, 0.0))
        t = (-qb + root) / (2.0 * qa) if closing else (-qb - root) / (2.0 * qa)
        if 0.0 < t < lam:
            lam = t
    return lam


@njit(cache=True, nogil=True)
def coefficients(scheme: Scheme, h: float) -> Coefficients:
    """The HHT constants of a step of ``h`` [s] (:class:`.bundles.Coefficients`)."""
    beta, gamma = scheme.beta, scheme.gamma
    return Coefficients(1.0 / (beta * h * h), gamma * h, 1.0 + scheme.alpha, scheme.alpha,
                        scheme.a0, scheme.a1, gamma / (beta * h))


@njit(cache=True, nogil=True)
def newton_kernel(mat: Matrices, loads: Loads, flow: Flow, coef: Coefficients,
                  opts: NewtonOptions, robust: bool, fac: Factors, itm: IterationMatrix,
                  known: Predictor, x: Unknowns, work: NewtonWork, fo: ForceOut) -> int:
    """Newton iteration of one HHT step on ``x.u`` (in: initial guess with prescribed values
    set; out: the solution). ``x.v``, ``a``, ``g`` get the velocity, acceleration and history
    g = C v + K u - f.

    The factors ``fac`` are those of :func:`_refactor`, kept between steps of one length;
    ``opts.partial`` allows refactorising only a trailing block. ``itm.keff``: the constant
    iteration matrix on K's padded pattern (:func:`_residual`); the fast path keeps the
    residual's linear part in ``work.lin`` and moves it with each correction by
    :func:`_linear_increment` (``work.kdu``). ``work.out`` [2]: (iterations, residual / load
    scale). Returns a status code (CONVERGED ...).
    """
    u, v, a, g = x.u, x.v, x.a, x.g
    r, du, tmp2, u_try, lin, kdu, out = (work.r, work.du, work.tmp2, work.u_try, work.lin,
                                         work.kdu, work.out)
    base = work.base
    lu_state, lu_active = fac.state, fac.active
    ca = fo.c_active
    op, alpha, cv = coef.op, coef.alpha, coef.cv
    free, tr = mat.free, mat.tr
    g_n = known.g_n
    n = u.shape[0]
    fscale = _residual(u, v, a, g, True, known, coef, mat, loads, flow, itm.keff, work, fo)
    for i in range(n):
        lin[i] = base[i]
    res = _max_abs(r)
    prev = math.inf
    backtracks = 0
    limit = opts.max_it * 3 if robust else opts.max_it
    for i in range(n):
        du[i] = 0.0
    dmax = 0.0
    # a correction at round-off relative to the state ends the iteration: with elements of
    # 0.2 m at the flex joints the residual's own round-off (eps x |K| x |u|) can exceed
    # tol x load scale, and iterating further would only refactor on noise
    du_floor = max(1e-13, DU_ROUNDOFF * (_max_abs(u) + 1.0))
    cut = 1.0
    dprev = 0.0  # the correction before the last one (0: none that counts)
    for it in range(limit + 1):
        scale = fscale + 1.0
        out[0] = it
        out[1] = res / scale
        if not math.isfinite(res):
            out[2] = 1.0
            return NON_FINITE
        # converged: the residual is within the tolerance, the correction at round-off, or
        # (fast path) the correction below du_tol and at most half the one before it, so
        # what is left of the error is smaller still (docs/model.md "Newton tolerance")
        stop = it > 0 and (res <= opts.tol * scale or dmax <= du_floor
                           or (not robust and dmax <= opts.du_tol and dmax <= 0.5 * dprev))
        if (not stop and it == 1 and opts.carry and not robust and cut == 1.0
                and dmax <= opts.du_tol and out[2] <= 0.5):
            # one correction, contracting as the substep before did: stop unless a contact
            # unit changed (the factors' linearisation then says nothing of this one)
            stop = True
            for p in range(ca.shape[0]):
                if ca[p] != lu_active[p]:
                    stop = False
                    break
        if stop:
            if dprev > 0.0:
                out[2] = dmax / dprev
            # history g = a0 M v + K (u + a1 v) - f, from the last residual (free rows, the
            # only ones the next step reads): (1 + alpha) g = r - M a + alpha g_n
            rows_matvec(mat.width, mat.cols, mat.mv, a, tmp2)
            for i in range(n):
                g[i] = (r[i] - tmp2[i] + alpha * g_n[i]) / op if free[i] else 0.0
            return CONVERGED
        if it == limit:
            break
        if not robust and res > 4.0 * prev and backtracks < MAX_BACKTRACKS:
            # the last correction overshot (a contact unit closed hard): go half the way
            backtracks += 1
            for i in range(n):
                du[i] *= 0.5
                u[i] -= du[i]
                kdu[i] *= 0.5
                lin[i] -= kdu[i]
            fscale = _residual_lin(u, v, a, known, coef, mat, loads, flow, work, fo)
            res = _max_abs(r)
            dmax = _max_abs(du)
            dprev = 0.0  # a halved correction says nothing of convergence
            continue
        need = robust or lu_state[0] == 0
        if not need:
            if opts.on_contact_change:
                for p in range(ca.shape[0]):
                    if ca[p] != lu_active[p]:
                        need = True
                        break
            if it > 0 and not need:
                need = res > opts.refactor_ratio * prev
        if need:
            lu_state[1] += 1
            if robust:
                lu_state[0] = 0  # full Newton: the whole tangent, every iteration
            upper = 0
            if opts.split and not robust:
                # the drillstring alone from the first unit that changed or moved, both
                # pipes when none did (docs/model.md, "Split factors")
                upper = split_refactor(mat, itm, fac, fo, op, cv, not opts.partial,
                                       TANGENT_CHANGE)
            if upper == 0:
                if lu_state[3] == SPLIT:  # the pair's factors from scratch
                    lu_state[3] = 0
                    lu_state[0] = 0
                upper = _refactor(mat, itm, fac, fo, op, cv, opts.partial)
            lu_state[2] = upper
            if lu_state[2] == 0:
                lu_state[0] = 0
                out[2] = 1.0
                return SINGULAR
            lu_state[0] = 1
            for p in range(ca.shape[0]):
                lu_active[p] = ca[p]
        prev = res
        cut = 1.0
        for i in range(n):
            du[i] = -r[i]
        _solve_factors(mat, fac, op, du)
        if robust:
            norm0 = _norm2(r)
            lam = 1.0
            for _ in range(MAX_LINE_SEARCH):
                for i in range(n):
                    u_try[i] = u[i] + lam * du[i]
                fscale = _residual(u_try, v, a, g, False, known, coef, mat, loads, flow,
                                   itm.keff, work, fo)
                if _norm2(r) <= (1.0 - 1e-4 * lam) * norm0:
                    break
                lam *= 0.5
            for i in range(n):
                du[i] *= lam
                u[i] = u_try[i]
        else:
            lam = _contact_step_limit(u, du, tr, loads.gap, loads.smoothing) \
                if opts.limit_steps and it < STEP_LIMIT_ITERATIONS else 1.0
            for i in range(n):
                du[i] *= lam
                u[i] += du[i]
            cut = lam
            # the linear part moves by K_eff du, from the factors (before r is overwritten)
            _linear_increment(kdu, r, lam, du, tr, fac.blocks, op, free)
            for i in range(n):
                lin[i] += kdu[i]
            fscale = _residual_lin(u, v, a, known, coef, mat, loads, flow, work, fo)
        res = _max_abs(r)
        # the size of the whole correction: a cut one must not pass for round-off
        dprev = dmax
        dmax = _max_abs(du) / cut
    out[2] = 1.0
    return NOT_CONVERGED


@njit(cache=True, nogil=True)
def predict(u0: NDArray, v0: NDArray, a0: NDArray, dt: float, beta: float, gamma: float,
             presc: NDArray, presc_u: NDArray, u_star: NDArray, v_star: NDArray,
             u: NDArray) -> None:
    """Newmark predictors u* = u + dt v + dt^2 (1/2 - beta) a, v* = v + dt (1 - gamma) a and
    the initial guess u = u* + beta dt^2 a (a_{n+1} = a_n), prescribed dofs set."""
    c1 = dt * dt * (0.5 - beta)
    c2 = dt * (1.0 - gamma)
    c3 = beta * dt * dt
    for i in range(u0.shape[0]):
        us = u0[i] + dt * v0[i] + c1 * a0[i]
        u_star[i] = us
        v_star[i] = v0[i] + c2 * a0[i]
        u[i] = us + c3 * a0[i]
    for k in range(presc.shape[0]):
        u[presc[k]] = presc_u[k]


@njit(cache=True, nogil=True)
def _static_residual_kernel(mat: Matrices, loads: Loads, u: NDArray, zero_v: NDArray,
                            flow: Flow, r: NDArray, fo: ForceOut) -> float:
    """r = K u - f(u, 0) on the free dofs (0 on the prescribed); returns max|r|."""
    forces_kernel(loads, u, zero_v, flow, fo)
    rows_matvec(mat.width, mat.cols, mat.kv, u, r)
    free, f = mat.free, fo.f
    m = 0.0
    for i in range(u.shape[0]):
        ri = (r[i] - f[i]) if free[i] else 0.0
        r[i] = ri
        if abs(ri) > m:
            m = abs(ri)
    return m


@njit(cache=True, nogil=True)
def static_kernel(mat: Matrices, loads: Loads, cT: NDArray, flow: Flow, tol: float,
                  max_it: int, ptc: bool, sigma0: float, F: NDArray, piv: NDArray, u: NDArray,
                  work: StaticWork, fo: ForceOut) -> int:
    """Static equilibrium K u = f(u, 0) from u (in place), see :meth:`HHTIntegrator.static`.

    Plain Newton with a backtracking line search (``ptc`` False; STALLED after
    :data:`STATIC_MAX_CUTS` shortened steps in a row, or a step shortened below 1e-3), or
    pseudo-transient continuation on K_t + sigma diag(M) from ``sigma0`` [1/s^2] with switched
    evolution relaxation. ``cT``: the constrained column band of K; ``F``, ``piv``: factor
    storage. The force work arrays end at the solution. ``work.out`` [2]: iterations, last
    max|r| [N]. Returns a status code.
    """
    zero_v, r, r_try, du, u_try, out = (work.zero_v, work.r, work.r_try, work.du, work.u_try,
                                        work.out)
    bw, band, tr, blk_mask, mdiag = mat.bw, mat.band, mat.tr, mat.blk_mask, mat.mdiag
    jd, jv, f = fo.jd, fo.jv, fo.f
    n = u.shape[0]
    res = _static_residual_kernel(mat, loads, u, zero_v, flow, r, fo)
    sigma = sigma0 if ptc else 0.0
    cuts = 0
    for it in range(1, max_it + 1):
        out[0] = it
        upper = _factorise(F, cT, bw, band, tr, blk_mask, jd, jv, 1.0, 0.0, sigma, mdiag, piv)
        if upper == 0:
            return SINGULAR
        for i in range(n):
            du[i] = -r[i]
        _solve(F, bw, band, piv, du, upper)
        norm0 = _norm2(r)
        lam = 1.0
        res_try = 0.0
        for _ in range(1 if ptc else 30):
            for i in range(n):
                u_try[i] = u[i] + lam * du[i]
            res_try = _static_residual_kernel(mat, loads, u_try, zero_v, flow, r_try, fo)
            if ptc or _norm2(r_try) <= (1.0 - 1e-4 * lam) * norm0 or lam < 1e-3:
                break
            lam *= 0.5
        out[1] = res_try
        if not ptc and lam < 1e-3:
            return STALLED
        if not math.isfinite(res_try):
            return NON_FINITE
        for i in range(n):
            if not math.isfinite(u_try[i]):
                return NON_FINITE
        norm1 = _norm2(r_try)
        if ptc:
            # switched evolution relaxation: the pseudo step grows as the residual falls
            sigma = sigma * min(norm1 / max(norm0, 1e-300), 2.0)
            if sigma < 1e-10:
                sigma = 0.0
        step = lam * _max_abs(du)
        for i in range(n):
            u[i] = u_try[i]
            r[i] = r_try[i]
        res = res_try
        scale = _max_abs(f) + 1.0
        small_step = step <= 1e-12 * (_max_abs(u) + 1e-30)
        if (res <= tol * scale or small_step) and lam == 1.0 and sigma == 0.0:
            return CONVERGED
        if not ptc:
            cuts = cuts + 1 if lam < 1.0 else 0
            if cuts >= STATIC_MAX_CUTS:
                return STALLED
    out[1] = res
    return NOT_CONVERGED


class HHTIntegrator:
    """HHT-alpha / Newmark stepping of one structure with one force model."""

    def __init__(self, structure: Structure, model: ForceModel, rayleigh: tuple[float, float],
                 alpha: float = 0.0, tolerance: float = 1e-8, max_iterations: int = 30,
                 displacement_tolerance: float = 0.0) -> None:
        if not -1.0 / 3.0 - 1e-12 <= alpha <= 0.0:
            raise ValueError(f"HHT alpha must lie in [-1/3, 0], got {alpha}")
        self.s = structure
        self.model = model
        self.a0, self.a1 = rayleigh
        self.alpha = alpha
        self.beta = (1 - alpha) ** 2 / 4
        self.gamma = 0.5 - alpha
        self.tolerance = tolerance
        #: The correction size that ends the fast Newton iteration when it contracts [m]
        #: (0: the residual test alone).
        self.displacement_tolerance = displacement_tolerance
        self.max_iterations = max_iterations
        self.K = structure.stiffness
        self.M = structure.mass
        bw = structure.bandwidth
        self._bw = bw
        self._band = band_shape(bw)
        self._kR = row_band(self.K, bw)
        self._mR = row_band(self.M, bw)
        self._rows = paired_rows(self.K, self.M)
        ndof = structure.ndof
        tr = structure.translational()
        fr = structure.free[tr]
        self._block_mask = np.ascontiguousarray((fr[:, :, None] & fr[:, None, :]).astype(float))
        self._free = np.ascontiguousarray(structure.free)
        self._presc = np.ascontiguousarray(structure.prescribed, dtype=np.int64)
        self._mdiag = np.where(structure.free, self.M.diagonal(), 0.0)
        self._cache: dict[float, IterationMatrix | NDArray] = {}
        self._work = ForceWork(model, ndof)
        self._tr_rev = np.ascontiguousarray(ndof - 1 - self._work.tr)
        n_nodes = tr.shape[0]
        self._n_nodes = n_nodes
        self._m = tr.shape[1]
        #: LU of the iteration matrix per step length [s]: (factors, pivots, state, scales,
        #: closed units at factorisation; see :func:`_refactor`), so substeps of two lengths in
        #: one step each keep theirs.
        self._lu: dict[float, Factors] = {}
        #: The substep lengths of one step length as stacked arrays (:meth:`substep_slots`);
        #: their slices are the per-length LU and constant band the Python path uses too.
        self._slots: SubstepSlots | None = None
        self._slot_lu: dict[float, Factors] = {}
        self._slot_cb: dict[float, IterationMatrix] = {}
        self._retired_factorizations = 0
        self._retired_partial = [0, 0]
        #: The kernels' bundles (:mod:`.bundles`): matrices and dof sets, load constants,
        #: force outputs, the Newton iteration's work arrays.
        #: The twisted order's middle block [first dof, end) (:func:`_refactor_twisted`).
        self._twist = twist_block(self._work.tr, bw, ndof)
        self._mat = Matrices(*self._rows, bw, self._band, self._work.tr, self._tr_rev,
                             self._free, self._presc, self._block_mask, self._mdiag,
                             *self._twist)
        self._loads: Loads = self._work.loads
        self._fo: ForceOut = self._work.out
        self._newton_work = NewtonWork(*(np.zeros(ndof) for _ in range(11)),
                                       np.array([0.0, 0.0, 1.0]))
        self._out = self._newton_work.out
        self._scheme = Scheme(float(self.beta), float(self.gamma), float(self.alpha),
                              float(self.a0), float(self.a1))
        #: Refactor when an iteration reduces the residual by less than this factor.
        self.refactor_ratio = 0.1
        #: First pseudo-transient shift of the static fallback [1/s^2].
        self.ptc_sigma0 = 1.0
        contact = structure.pipes == 2 and model.contact is not None
        #: Refactorise whenever the set of closed contact units differs from the factors'.
        self.refactor_on_contact_change = contact
        #: Stop a correction where it would take a unit across its switch
        #: (:func:`_contact_step_limit`), in the first iterations of a step.
        self.limit_contact_steps = contact
        #: Refactorise only the trailing block behind the first contact unit that changed
        #: state (:func:`_refactor`); False: always the whole matrix (for tests and timing).
        self.partial_refactor = True
        #: The fast path solves the pipe pair's iteration matrix pipe by pipe, the riser's
        #: factors without the contact (:mod:`.split`); False: the pair's factors.
        self.split_factors = contact
        self._split_fits = fits(ndof, 3 * bw + 1, structure.dofs_per_node)
        #: The displacement test may end the iteration after its first correction on the
        #: contraction of the substep before, within a step (:class:`.bundles.NewtonOptions`
        #: ``carry``); False: two corrections always (for tests and timing).
        self.contraction_stop = True
        #: :func:`newton_kernel` past numba's dispatcher (:class:`.bundles.CompiledCall`):
        #: :meth:`step` builds every argument with the same types each time.
        self._newton = CompiledCall(newton_kernel)

    def forget_contraction(self) -> None:
        """Make the contraction of the substep before unknown (``NewtonWork.out[2]`` = 1), so
        that the next substep takes two corrections at least (:attr:`contraction_stop`)."""
        self._out[2] = 1.0

    @property
    def twisted_order(self) -> bool:
        """Whether :func:`_refactor` may keep the factors in the twisted order (False: as
        numbered or reversed only; for tests and timing)."""
        return self._mat.twist > 0

    @twisted_order.setter
    def twisted_order(self, on: bool) -> None:
        twist = self._twist if on else (0, 0)
        self._mat = self._mat._replace(twist=twist[0], twist_end=twist[1])
        # factors in the twisted order are not kept across the switch: the next step
        # factorises afresh, as numbered
        for lu in (*self._lu.values(), *self._slot_lu.values()):
            lu.state[0] = 0
            lu.state[3] = 0

    @property
    def scheme(self) -> Scheme:
        """The HHT constants (beta, gamma, alpha, a0, a1) as the kernels take them."""
        return self._scheme

    @property
    def options(self) -> NewtonOptions:
        """The Newton settings as the kernels take them (from the attributes now)."""
        return NewtonOptions(float(self.tolerance), float(self.displacement_tolerance),
                             int(self.max_iterations),
                             float(self.refactor_ratio), bool(self.refactor_on_contact_change),
                             bool(self.limit_contact_steps), bool(self.partial_refactor),
                             bool(self.split_factors and self._split_fits),
                             bool(self.contraction_stop))

    def _lu_states(self) -> list[NDArray]:
        states = [lu.state for lu in self._lu.values()]
        if self._slots is not None:
            states += list(self._slots.arrays.lu_state)
        return states

    @property
    def factorizations(self) -> int:
        """Number of LU factorisations so far (for benchmarks)."""
        return self._retired_factorizations + sum(int(st[1]) for st in self._lu_states())

    @property
    def partial_factorizations(self) -> tuple[int, int]:
        """(how many of :attr:`factorizations` were partial, the dofs they redid in all)
        (for benchmarks; see :func:`_refactor`)."""
        states = self._lu_states()
        count = self._retired_partial[0] + sum(int(st[4]) for st in states)
        dofs = self._retired_partial[1] + sum(int(st[5]) for st in states)
        return count, dofs

    def _retire(self, lu_state: NDArray) -> None:
        self._retired_factorizations += int(lu_state[1])
        self._retired_partial[0] += int(lu_state[4])
        self._retired_partial[1] += int(lu_state[5])

    def substep_slots(self, dt: float, levels: int) -> SubstepSlots:
        """LU slots and constant iteration-matrix parts for the substep lengths dt / 2^k,
        k < ``levels``, stacked for :func:`stepper.substep_loop`; their slices are also the
        caches :meth:`step` uses for those lengths, so both paths share the factors."""
        sl = self._slots
        if sl is not None and sl.dt == dt and sl.levels >= levels:
            return sl
        if sl is not None:
            for st in sl.arrays.lu_state:
                self._retire(st)
        n, m, units, mb = self.s.ndof, 3 * self._bw + 1, self._n_nodes, self._m
        tw = self._twist[1] - self._twist[0]
        mats = [self._constant_band(dt / (1 << k)) for k in range(levels)]
        arrays = Slots(
            np.zeros((levels, n, m)), np.zeros((levels, n), dtype=np.int64),
            np.zeros((levels, 7), dtype=np.int64), np.tile([0.0, 1.0, 1.0, 1.0], (levels, 1)),
            np.zeros((levels, units), dtype=np.bool_), np.zeros((levels, units, mb, mb)),
            np.ascontiguousarray(np.stack([c.keff for c in mats])),
            np.ascontiguousarray(np.stack([c.band for c in mats])),
            np.ascontiguousarray(np.stack([c.band_rev for c in mats])),
            np.zeros((levels, n, m)), np.zeros((levels, tw, tw)))
        sl = SubstepSlots(dt, levels, arrays)
        self._slots = sl
        self._slot_lu = {}
        self._slot_cb = {}
        for k in range(levels):
            h = dt / (1 << k)
            views = Factors(arrays.factors[k], arrays.pivots[k], arrays.lu_state[k],
                            arrays.lu_scales[k], arrays.lu_active[k], arrays.lu_blocks[k],
                            arrays.factors_rev[k], arrays.schur[k])
            old = self._lu.pop(h, None)
            if old is not None:  # the Python path's factors of this length carry over
                for dst, src in zip(views, old, strict=True):
                    dst[...] = src
            self._slot_lu[h] = views
            self._slot_cb[h] = IterationMatrix(arrays.keff[k], arrays.band[k],
                                               arrays.band_rev[k])
        return sl

    def substep_arguments(self, slots: SubstepSlots) -> tuple:
        """The integrator's leading arguments of :func:`stepper.substep_loop`: matrices, load
        constants, HHT constants, Newton settings, the stacked LU slots of ``slots``, the
        Newton work arrays and the force outputs."""
        return (self._mat, self._loads, self.scheme, self.options, slots.arrays,
                self._newton_work, self._fo)

    #: Step lengths whose LU is kept at once (the adaptive substeps use a few powers of two).
    LU_CACHE = 6

    def _lu_for(self, dt: float) -> Factors:
        lu = self._slot_lu.get(dt)
        if lu is not None:
            return lu
        lu = self._lu.get(dt)
        if lu is None:
            if len(self._lu) >= self.LU_CACHE:
                self._retire(self._lu.pop(next(iter(self._lu))).state)
            n = self.s.ndof
            tw = self._twist[1] - self._twist[0]
            lu = Factors(np.zeros((n, 3 * self._bw + 1)), np.zeros(n, dtype=np.int64),
                         np.zeros(7, dtype=np.int64), np.array([0.0, 1.0, 1.0, 1.0]),
                         np.zeros(self._n_nodes, dtype=np.bool_),
                         np.zeros((self._n_nodes, self._m, self._m)),
                         np.zeros((n, 3 * self._bw + 1)), np.zeros((tw, tw)))
            self._lu[dt] = lu
        return lu

    def _constant_band(self, dt: float) -> IterationMatrix:
        """Constant part of the iteration matrix: in column band storage, constrained, in the
        dof order as numbered and reversed; and unconstrained on K's padded rows."""
        cb = self._slot_cb.get(dt)
        if cb is None:
            cb = self._cache.get(dt)
        if cb is None:
            cv = self.gamma / (self.beta * dt)
            cm = 1.0 / (self.beta * dt * dt)
            op = 1.0 + self.alpha
            row = op * (1 + cv * self.a1) * self._kR + (cm + op * cv * self.a0) * self._mR
            band = _constrained_column_band(row, self._bw, self.s.prescribed)
            kr, mr = self._rows[2], self._rows[3]
            keff = op * (1 + cv * self.a1) * kr + (cm + op * cv * self.a0) * mr
            cb = IterationMatrix(keff, band, np.ascontiguousarray(band[::-1, ::-1]))
            if len(self._cache) > 8:
                self._cache.clear()
            self._cache[dt] = cb
        return cb

    def history(self, u: NDArray, v: NDArray, f: NDArray) -> NDArray:
        """g = C v + K u - f."""
        return self.a0 * (self.M @ v) + self.K @ (u + self.a1 * v) - f

    def initial_state(self, t: float, u: NDArray, flow: FlowFn) -> State:
        """A state at rest in shape u (velocity 0, acceleration from equilibrium not needed)."""
        v = np.zeros_like(u)
        fv, fa = flow(t)
        f = evaluate(self.model, u, v, fv, fa, self.s.ndof)
        return State(t, u.copy(), v, np.zeros_like(u), self.history(u, v, f.vector))

    def step(self, state: State, dt: float,
             prescribed: NDArray | tuple[NDArray, NDArray, NDArray], flow: FlowFn,
             robust: bool = False) -> tuple[State, StepInfo]:
        """Advance ``state`` by ``dt`` [s] with prescribed dof values at the new time.

        ``prescribed`` holds the displacements of the prescribed dofs, or a tuple
        (displacement, velocity, acceleration); with only displacements, their velocity and
        acceleration follow from the Newmark relations.

        The fast path is modified Newton on a cached LU. ``robust`` (used when a step is
        retried) refactors every iteration (full Newton) and globalises it with a backtracking
        line search on the residual norm, for steps where contact units open and close.

        Raises
        ------
        StepFailed
            If Newton does not converge within ``max_iterations`` (three times as many when
            robust) or values become non-finite.
        """
        t1 = state.t + dt
        pv = pa = None
        if isinstance(prescribed, tuple):
            prescribed, pv, pa = prescribed
        n = state.u.shape[0]
        work = self._newton_work
        u = np.empty(n)
        # Newmark predictors, and the initial guess a_{n+1} = a_n with prescribed values set
        pu = np.asarray(prescribed, float)
        if pu.shape != self._presc.shape:
            pu = np.ascontiguousarray(np.broadcast_to(pu, self._presc.shape))
        predict(state.u, state.v, state.a, dt, self.beta, self.gamma, self._presc, pu,
                work.u_star, work.v_star, u)
        fv, fa = flow(t1)
        has_pv = pv is not None
        if not has_pv:
            pv = pa = np.zeros(self._presc.size)
        x = Unknowns(u, np.empty(n), np.empty(n), np.empty(n))
        # (contiguous float arrays and exact Python scalars: the types self._newton was
        # first called with)
        known = Predictor(work.u_star, work.v_star, np.ascontiguousarray(state.g, float),
                          np.ascontiguousarray(pv, float), np.ascontiguousarray(pa, float),
                          bool(has_pv))
        lu = self._lu_for(dt)
        status = self._newton(
            self._mat, self._loads, Flow(np.ascontiguousarray(fv, float),
                                         np.ascontiguousarray(fa, float)),
            coefficients(self.scheme, dt), self.options, bool(robust), lu,
            self._constant_band(dt), known, x, work, self._fo)
        its, rel = int(self._out[0]), float(self._out[1])
        if status == NON_FINITE:
            lu.state[0] = 0
            raise StepFailed(f"non-finite residual at t = {t1:.3f} s")
        if status == SINGULAR:
            raise StepFailed("singular iteration matrix (zero pivot in the banded LU)")
        if status != CONVERGED:
            raise StepFailed(f"Newton did not converge at t = {t1:.3f} s (residual "
                             f"{rel:.3e} of the load scale after {its} iterations)")
        return State(t1, *x), StepInfo(True, its, rel,
                                       self._work.result(self.model, tangents=False))

    def static(self, u0: NDArray, prescribed: NDArray, flow_vel: NDArray,
               max_iterations: int = 60) -> tuple[NDArray, Forces, int]:
        """Static equilibrium K u = f(u, 0) from ``u0``: (u, forces, iterations).

        Newton with backtracking first; if that stalls (a drillstring in compression makes the
        tangent indefinite until contact holds it), pseudo-transient continuation: Newton on
        (K_t + sigma M_diag) with sigma shrinking as the residual falls (switched evolution
        relaxation), which follows a heavily damped path to the same equilibrium.
        """
        try:
            return self._static_solve(u0, prescribed, flow_vel, max_iterations, ptc=False)
        except StepFailed:
            return self._static_solve(u0, prescribed, flow_vel, 40 * max_iterations, ptc=True)

    def _static_solve(self, u0: NDArray, prescribed: NDArray, flow_vel: NDArray,
                      max_iterations: int, ptc: bool) -> tuple[NDArray, Forces, int]:
        w = self._work
        u = np.array(u0, float)
        u[self._presc] = prescribed
        n = self.s.ndof
        flow_vel = np.ascontiguousarray(flow_vel, float)
        work = StaticWork(np.zeros(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n),
                          np.zeros(2))
        out = work.out
        status = static_kernel(
            self._mat, self._loads, self._static_band(), Flow(flow_vel, np.zeros_like(flow_vel)),
            self.tolerance, max_iterations, ptc, self.ptc_sigma0 if ptc else 0.0,
            np.empty((n, 3 * self._bw + 1)), np.zeros(n, dtype=np.int64), u, work, self._fo)
        if status == CONVERGED:
            return u, w.result(self.model), int(out[0])
        if status == SINGULAR:
            raise StepFailed("singular stiffness matrix (zero pivot in the banded LU)")
        if status == NON_FINITE:
            raise StepFailed("static solve produced non-finite values")
        if status == STALLED:
            raise StepFailed("static Newton stalled in its line search")
        raise StepFailed(f"static solve did not converge (residual {out[1]:.3e} N)")

    def _static_band(self) -> NDArray:
        cb = self._cache.get(0.0)
        if cb is None:
            cb = _constrained_column_band(self._kR, self._bw, self.s.prescribed)
            self._cache[0.0] = cb
        return cb


def _constrained_column_band(row: NDArray, bw: int, prescribed: NDArray) -> NDArray:
    """Column band C[j, bw + i - j] of a symmetric row-band matrix with the prescribed rows and
    columns zeroed and a diagonal of the free rows' scale.

    The prescribed rows' residual and correction are zero, so any nonzero diagonal gives the
    same solution; a unit diagonal beside free diagonals of 1e10 N/m would sit below
    :data:`.banded.PIVOT_RATIO` of the largest and send every factorisation without row
    interchanges back to the pivoting one (which is what the first compiled stepper did).
    """
    n = row.shape[0]
    col = np.zeros_like(row)
    # symmetric: A[i, j] = A[j, i] = row[j, bw + i - j]
    col[:] = row
    free = np.ones(n, dtype=bool)
    free[prescribed] = False
    diag = np.abs(row[free, bw])
    scale = float(np.median(diag[diag > 0])) if np.any(diag > 0) else 1.0
    for i in prescribed:
        col[i, :] = 0.0  # column i
        j = np.arange(max(0, i - bw), min(n, i + bw + 1))
        col[j, bw + i - j] = 0.0  # row i
        col[i, bw] = scale
    return np.ascontiguousarray(col)
