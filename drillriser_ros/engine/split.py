"""Split factors: the pipe pair's Newton iteration matrix solved pipe by pipe.

The fast Newton iteration of the pipe pair (:func:`.integrator.newton_kernel`) solves with
an approximation P of its iteration matrix A that it keeps across iterations and substeps
(modified Newton). With split factors, P is

    P = [[A_rr - C_rr,  0   ],
         [A_dr,         A_dd]]

in the riser's (r) and the drillstring's (d) dofs: the riser's block without the contact
units' share C_rr, the drillstring's block and its coupling to the riser with it, and no
coupling of the riser to the drillstring. P is solved by block forward substitution with
one banded LU per pipe (half the dofs and half bandwidth 5 against 9 for the pair). The
riser's factors then change only with the drag tangents and the substep length, never with
the contact: a unit that opens or closes refactorises the drillstring alone, from the
first node that changed, or, where the changes are spread along the string, in the twisted
order (eliminated from both ends towards a middle block, as the pair's factors can be) each
end's stretch from the change to the middle. The error P leaves is the iteration's to
remove: on the real-sea cells' iteration matrices it contracts by 0.02-0.05 per iteration at
the 6.25 and 12.5 ms substeps and 0.08 at 0.1 s (docs/model.md, "Split factors"), inside the
refactorisation ratio.

The factors live in the pair's factor storage ``Factors.F`` (the riser's, the drillstring's,
then two work vectors of the solve) and each pipe's constant band in the twisted order's
``Factors.G``, followed there by the drillstring's reversed end when its factors are
twisted (its middle block's complement in ``Factors.S``), with ``Factors.state[3]`` =
:data:`SPLIT` and the drillstring's order in ``Factors.state[6]``. The robust path and any
factorisation with row interchanges use the pair's factors as before. The node blocks P
holds go to ``Factors.blocks`` as the pair's do, so the fast Newton's linear increment
(:func:`.integrator._linear_increment`) stays exact. No ROS, file or plotting imports.
"""

from __future__ import annotations

import math

from numba import njit
from numpy.typing import NDArray

from .banded import (
    ORDER_MARGIN,
    ORDER_WEIGHT,
    band_lu_nopivot,
    band_lu_nopivot_from,
    band_lu_nopivot_range,
    band_max_diagonal,
    band_shape,
    band_solve_nopivot,
    twisted_length,
    twisted_schur,
    twisted_solve,
)
from .bundles import Factors, ForceOut, IterationMatrix, Matrices

#: ``Factors.state[3]`` of split factors (0-2 are the pair's dof orders).
SPLIT = 3
#: Half bandwidth of one pipe's matrix (four dofs per node), as :func:`.banded.band_shape`.
PIPE_BW = 5
PIPE_BAND = band_shape(PIPE_BW)
#: Row width of one pipe's factor storage.
PIPE_WIDTH = 3 * PIPE_BW + 1
#: ``Factors.state[6]`` of split factors: the drillstring's factors as numbered (0) or
#: twisted about its middle (2, the pair's codes of :func:`.integrator._refactor`).
TWISTED = 2


def fits(n: int, width: int, dofs_per_node: int) -> bool:
    """Whether split factors apply to a structure of ``n`` dofs with ``dofs_per_node`` and
    fit in its factor storages of row width ``width``: two pipes, both pipes' factors and
    the solve's two vectors within ``Factors.F``, their constant bands within ``G``."""
    return dofs_per_node == 8 and n % 8 == 0 and max(PIPE_WIDTH + 1, 2 * PIPE_BW + 1) <= width


@njit(cache=True, nogil=True, inline="always")
def _pipe_dof(d: int) -> int:
    """Index in its pipe's own numbering (four dofs per node) of dof ``d`` of the pair."""
    return (d // 8) * 4 + d % 4


@njit(cache=True, nogil=True, inline="always")
def _pair_dof(ip: int, pipe: int) -> int:
    """Dof of the pair of index ``ip`` in the numbering of ``pipe`` (0 the riser, 1 the
    drillstring): the inverse of :func:`_pipe_dof`."""
    return (ip // 4) * 8 + 4 * pipe + ip % 4


@njit(cache=True, nogil=True, inline="always")
def tangent_moved(p: int, mat: Matrices, cT: NDArray, fo: ForceOut, cv: float,
                  held: NDArray, tangent_change: float) -> bool:
    """Whether closed unit ``p``'s contact tangent on the drillstring, dF/dd + cv dF/dd_dot,
    moved by more than ``tangent_change`` of its node's smallest constant diagonal (``cT``:
    the constant column band) from what the factors hold (``held`` [units, m, m], where the
    drillstring's block of the node is -(dF/dd + cv dF/dd_dot)): the rule by which both the
    pair's factorisation (:func:`.integrator._refactor`) and :func:`split_refactor` take a
    unit along that neither opened nor closed."""
    tr, bw = mat.tr, mat.bw
    cjd, cjv = fo.c_jd, fo.c_jv
    dmin = math.inf
    for a in range(tr.shape[1]):
        dmin = min(dmin, abs(cT[tr[p, a], bw]))
    cut = tangent_change * dmin
    for a in range(2):
        for b in range(2):
            if mat.blk_mask[p, 2 + a, 2 + b] != 0.0 and abs(
                    cjd[p, a, b] + cv * cjv[p, a, b] + held[p, 2 + a, 2 + b]) > cut:
                return True
    return False


@njit(cache=True, nogil=True)
def _views(F: NDArray) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """The riser's and the drillstring's factor storage and the solve's two vectors, in the
    pair's storage ``F``."""
    half = F.shape[0] // 2
    size = half * PIPE_WIDTH
    flat = F.ravel()
    fr = flat[:size].reshape((half, PIPE_WIDTH))
    fd = flat[size:2 * size].reshape((half, PIPE_WIDTH))
    return fr, fd, flat[2 * size:2 * size + half], flat[2 * size + half:2 * size + 2 * half]


@njit(cache=True, nogil=True)
def _pipe_bands(G: NDArray) -> tuple[NDArray, NDArray]:
    """The riser's and the drillstring's constant bands in pipe column-band storage
    [half, 2 PIPE_BW + 1], kept in the twisted order's storage ``G`` (unused by split
    factors)."""
    half = G.shape[0] // 2
    w = 2 * PIPE_BW + 1
    flat = G.ravel()
    return (flat[:half * w].reshape((half, w)),
            flat[half * w:2 * half * w].reshape((half, w)))


@njit(cache=True, nogil=True)
def _twisted_views(G: NDArray, S: NDArray) -> tuple[NDArray, NDArray]:
    """The drillstring's twisted order's other end (reversed dofs) [half, PIPE_WIDTH], after
    the pipes' constant bands in ``G``, and its middle block's Schur complement
    [PIPE_BW, PIPE_BW] in ``S`` (:func:`pipe_twist` says whether they fit)."""
    half = G.shape[0] // 2
    start = 2 * half * (2 * PIPE_BW + 1)
    flat = G.ravel()
    return (flat[start:start + half * PIPE_WIDTH].reshape((half, PIPE_WIDTH)),
            S.ravel()[:PIPE_BW * PIPE_BW].reshape((PIPE_BW, PIPE_BW)))


@njit(cache=True, nogil=True)
def pipe_twist(mat: Matrices, fac: Factors) -> tuple[int, int]:
    """The drillstring's middle block [t, e) = [e - PIPE_BW, e) of its twisted order: e the
    first node boundary (four dofs) from the middle of the pipe on. (0, 0), the drillstring
    as numbered only, where the pair's twisted order is off (``mat.twist`` 0) or the
    storages cannot hold the other end and the middle block."""
    half = fac.G.shape[0] // 2
    if mat.twist <= 0 or fac.S.size < PIPE_BW * PIPE_BW or \
            fac.G.size < half * (2 * (2 * PIPE_BW + 1) + PIPE_WIDTH):
        return 0, 0
    e = 4 * ((half // 2 + 3) // 4)
    if e - PIPE_BW < 2 * PIPE_BW or half - e < 2 * PIPE_BW:
        return 0, 0
    return e - PIPE_BW, e


@njit(cache=True, nogil=True)
def _split_bands(cT: NDArray, bw: int, cr: NDArray, cd: NDArray) -> None:
    """Each pipe's block of the constant iteration matrix, from the pair's column band
    ``cT`` (half bandwidth ``bw``: cT[j, bw + i - j] = A[i, j]) into the pipes' column
    bands ``cr`` and ``cd`` (cp[j, PIPE_BW + i - j])."""
    half = cr.shape[0]
    for pipe in range(2):
        cp = cr if pipe == 0 else cd
        for jp in range(half):
            j = _pair_dof(jp, pipe)
            for qp in range(2 * PIPE_BW + 1):
                ip = jp - PIPE_BW + qp
                v = 0.0
                if 0 <= ip < half:
                    q = bw + _pair_dof(ip, pipe) - j
                    if 0 <= q <= 2 * bw:
                        v = cT[j, q]
                cp[jp, qp] = v


@njit(cache=True, nogil=True)
def _assemble_rows(fp: NDArray, cp: NDArray, start: int, end: int, lo: int, hi: int,
                   reverse: bool) -> None:
    """Rows [``lo``, ``hi``) of :func:`_assemble_pipe`, each clipped to the columns in
    [``start``, ``end``)."""
    half = cp.shape[0]
    width = cp.shape[1]
    for j in range(lo, hi):
        c = half - 1 - j if reverse else j
        for q in range(max(0, start - j + PIPE_BW), min(width, end - j + PIPE_BW)):
            # rows j - PIPE_BW + q in [start, end); reversed, the entry of the dofs
            # half - 1 - (j - PIPE_BW + q) and c
            fp[j, PIPE_BW + q] = cp[c, 2 * PIPE_BW - q] if reverse else cp[c, q]


@njit(cache=True, nogil=True)
def _assemble_pipe(fp: NDArray, cp: NDArray, start: int, end: int, reverse: bool) -> None:
    """Rows and columns [``start``, ``end``) of a pipe's constant band ``cp`` into its factor
    storage ``fp``, in the pipe's dof order or, with ``reverse``, the reversed one (dof i at
    half - 1 - i); the rest of ``fp`` is kept (:func:`.banded.band_lu_nopivot_range`).

    The rows whose whole band lies in [``start``, ``end``) copy all 2 ``PIPE_BW`` + 1 entries
    in a loop of fixed length, which the compiler unrolls: 3.0-3.7 times as fast as clipping
    every row (960 dofs, a compiled loop), the same entries."""
    half = cp.shape[0]
    if start == 0:
        for j in range(end):
            for q in range(PIPE_BW):
                fp[j, q] = 0.0
    full_lo = min(start + PIPE_BW, end)
    full_hi = max(full_lo, end - PIPE_BW)
    _assemble_rows(fp, cp, start, end, start, full_lo, reverse)
    if reverse:
        for j in range(full_lo, full_hi):
            c = half - 1 - j
            for q in range(2 * PIPE_BW + 1):
                fp[j, PIPE_BW + q] = cp[c, 2 * PIPE_BW - q]
    else:
        for j in range(full_lo, full_hi):
            for q in range(2 * PIPE_BW + 1):
                fp[j, PIPE_BW + q] = cp[j, q]
    _assemble_rows(fp, cp, start, end, full_hi, end, reverse)


@njit(cache=True, nogil=True)
def _add_blocks(fr: NDArray, fd: NDArray, gd: NDArray, mat: Matrices, fo: ForceOut,
                op: float, cv: float, riser: bool, start: int, e: int, bottom: int,
                record: NDArray) -> None:
    """Add -op B to the pipes' factor storage for the node blocks B = jd + cv jv that P
    holds: the riser's without the contact (when ``riser``), the drillstring's of the nodes
    whose drillstring dofs lie in [``start``, ``e``) into ``fd`` and, twisted (``e`` below
    the pipe's dofs), of the nodes beyond ``e`` whose reversed dofs lie from ``bottom`` on
    into ``gd``. ``record`` [units, 4, 4] gets what the factors hold, and the coupling blocks
    A_dr of every node (used by the solve, in no factor); the riser's coupling to the
    drillstring is zero in P."""
    kv = 2 * PIPE_BW
    half = fd.shape[0]
    tr, blk_mask = mat.tr, mat.blk_mask
    jd, jv, ca, cjv = fo.jd, fo.jv, fo.c_active, fo.c_jv
    for p in range(tr.shape[0]):
        if riser:
            for a in range(2):
                for b in range(2):
                    msk = blk_mask[p, a, b]
                    # the riser's own block without the unit: its drag alone (jd holds the
                    # contact only; jv the drag, less the contact's damping if closed)
                    jva = jv[p, a, b] + (cjv[p, a, b] if ca[p] else 0.0)
                    blk = cv * jva * msk
                    record[p, a, b] = blk
                    record[p, a, 2 + b] = 0.0
                    if msk != 0.0:
                        i = _pipe_dof(tr[p, a])
                        j = _pipe_dof(tr[p, b])
                        fr[j, kv + i - j] += -op * blk
        node = _pipe_dof(tr[p, 2])
        far = node >= e  # in the reversed end's storage
        ours = (half - (node // 4 + 1) * 4 >= bottom) if far else node >= start
        for a in range(2):
            for b in range(2):
                record[p, 2 + a, b] = (jd[p, 2 + a, b] + cv * jv[p, 2 + a, b]) * \
                    blk_mask[p, 2 + a, b]
                if ours:
                    msk = blk_mask[p, 2 + a, 2 + b]
                    blk = (jd[p, 2 + a, 2 + b] + cv * jv[p, 2 + a, 2 + b]) * msk
                    record[p, 2 + a, 2 + b] = blk
                    if msk != 0.0:
                        i = _pipe_dof(tr[p, 2 + a])
                        j = _pipe_dof(tr[p, 2 + b])
                        if far:
                            gd[half - 1 - j, kv + j - i] += -op * blk
                        else:
                            fd[j, kv + i - j] += -op * blk


@njit(cache=True, nogil=True)
def _refactor_drillstring_twisted(fd: NDArray, gd: NDArray, sd: NDArray, cd: NDArray,
                                  mat: Matrices, fo: ForceOut, op: float, cv: float,
                                  t: int, e: int, top: int, bottom: int, record: NDArray,
                                  ref: float) -> float:
    """The drillstring's factors in the twisted order about [``t``, ``e``), as
    :func:`.integrator._refactor_twisted` makes the pair's: ``fd`` as numbered eliminated up
    to ``t`` from dof ``top``, ``gd`` reversed up to half - ``e`` from reversed dof
    ``bottom`` (an end at or beyond its middle is kept), the middle block's complement in
    ``sd``. ``ref`` < 0: a full factorisation, whose pivot scale is returned; else the scale
    of the last full one. Returns the scale, or -1 at a small pivot."""
    half = fd.shape[0]
    nb, nr = half - e, half - t
    redo_top = top < e
    redo_bottom = bottom < nb
    top = min(top, t)
    if redo_top:
        _assemble_pipe(fd, cd, top, e, False)
    if redo_bottom:
        _assemble_pipe(gd, cd, bottom, nr, True)
    _add_blocks(fd, fd, gd, mat, fo, op, cv, False, top if redo_top else e, e,
                bottom if redo_bottom else nb, record)
    if redo_bottom:
        # the middle block's entries are fd's: gd starts its share of the complement at 0
        kv = 2 * PIPE_BW
        for j in range(max(nb, bottom), nr):
            for i in range(max(nb, j - PIPE_BW), min(nr, j + PIPE_BW + 1)):
                gd[j, kv + i - j] = 0.0
    if ref < 0.0:
        ref = max(band_max_diagonal(fd[:e], PIPE_BW), band_max_diagonal(gd[:nb], PIPE_BW))
    if redo_top and band_lu_nopivot_range(fd, PIPE_BAND, top, t, e, ref) != 0:
        return -1.0
    if redo_bottom and band_lu_nopivot_range(gd, PIPE_BAND, bottom, nb, nr, ref) != 0:
        return -1.0
    if twisted_schur(fd, gd, sd, PIPE_BAND, e, ref) != 0:
        return -1.0
    return ref


@njit(cache=True, nogil=True)
def split_refactor(mat: Matrices, itm: IterationMatrix, fac: Factors, fo: ForceOut, op: float,
                   cv: float, full: bool, tangent_change: float) -> int:
    """Factorise P (see the module docstring) into ``fac``.

    Both pipes from scratch when ``full``, when the factors are not valid or not split, or
    when no contact unit opened, closed or moved its tangent by more than
    ``tangent_change`` of its node's smallest constant diagonal since the factors took it
    (a slow iteration: the drag tangents); otherwise the drillstring alone, the stretch
    from the first such node on as numbered, or in the twisted order (``fac.state[6]``,
    :func:`pipe_twist`) each end's stretch from the first or last such node to the middle.
    The order is the one whose running mean length over the recent changes
    (``fac.scales[1]`` as numbered, ``[3]`` twisted, fractions of the pipe's dofs) is
    shorter by :data:`.banded.ORDER_MARGIN`, taken with a full factorisation, as the pair's
    orders are (:func:`.integrator._refactor`). Counts a drillstring-only factorisation as
    a partial one (``fac.state[4]``, its dofs in ``fac.state[5]``). Returns the pair's half
    bandwidth, or 0 at a small pivot (the factors are then spoiled: the caller factorises
    the pair with row interchanges)."""
    F, piv, lu_state, lu_f, lu_active, lu_blk = (fac.F, fac.piv, fac.state, fac.scales,
                                                 fac.active, fac.blocks)
    cT, bw, tr = itm.band, mat.bw, mat.tr
    ca = fo.c_active
    fr, fd, _, _ = _views(F)
    half = fr.shape[0]
    cr, cd = _pipe_bands(fac.G)
    t, e = pipe_twist(mat, fac)
    if lu_state[3] != SPLIT:  # the pipes' constant bands, kept while the factors stay split
        _split_bands(cT, bw, cr, cd)
        lu_state[6] = 0
        lu_f[1] = 1.0
        lu_f[3] = 1.0
    full = full or lu_state[0] == 0 or lu_state[3] != SPLIT
    first = -1
    last = -1
    if not full:
        for p in range(ca.shape[0]):
            changed = ca[p] != lu_active[p]
            if not changed and ca[p] and tangent_change > 0.0:
                changed = tangent_moved(p, mat, cT, fo, cv, lu_blk, tangent_change)
            if changed:
                if first < 0:
                    first = p
                last = p
        full = first < 0
    order = lu_state[6] if e > 0 else 0
    s_num = half
    s_rev = half
    if first >= 0:
        s_num = (_pipe_dof(tr[first, 2]) // 4) * 4
        s_rev = half - (_pipe_dof(tr[last, 2]) // 4 + 1) * 4
        if e > 0:
            w = ORDER_WEIGHT
            lu_f[1] = (1.0 - w) * lu_f[1] + w * (half - s_num) / half
            lu_f[3] = (1.0 - w) * lu_f[3] + w * twisted_length(s_num, s_rev, half, t, e) / half
            best = TWISTED if lu_f[3] < lu_f[1] else 0
            if best != order and lu_f[1 + best] < lu_f[1 + order] - ORDER_MARGIN:
                order = best
                full = True
    lu_state[3] = SPLIT
    lu_state[6] = order
    gd, sd = _twisted_views(fac.G, fac.S) if order == TWISTED else (fd, fd)
    if full:
        _assemble_pipe(fr, cr, 0, half, False)
        if order == TWISTED:  # the riser's blocks here, the drillstring's with its ends
            _add_blocks(fr, fd, gd, mat, fo, op, cv, True, e, e, half, lu_blk)
        else:
            _assemble_pipe(fd, cd, 0, half, False)
            _add_blocks(fr, fd, fd, mat, fo, op, cv, True, 0, half, 0, lu_blk)
            lu_f[0] = band_max_diagonal(fd, PIPE_BW)
        if band_lu_nopivot(fr, PIPE_BAND, piv[:half]) != 0:
            return 0
        if order == TWISTED:
            ref = _refactor_drillstring_twisted(fd, gd, sd, cd, mat, fo, op, cv, t, e, 0, 0,
                                                lu_blk, -1.0)
            if ref < 0.0:
                return 0
            lu_f[0] = ref
            return bw
        if band_lu_nopivot(fd, PIPE_BAND, piv[half:2 * half]) != 0:
            return 0
        return bw
    lu_state[4] += 1
    if order == TWISTED:
        lu_state[5] += twisted_length(s_num, s_rev, half, t, e)
        if _refactor_drillstring_twisted(fd, gd, sd, cd, mat, fo, op, cv, t, e, s_num,
                                         s_rev, lu_blk, lu_f[0]) < 0.0:
            return 0
        return bw
    lu_state[5] += half - s_num
    _assemble_pipe(fd, cd, s_num, half, False)
    _add_blocks(fr, fd, fd, mat, fo, op, cv, False, s_num, half, 0, lu_blk)
    if band_lu_nopivot_from(fd, PIPE_BAND, s_num, lu_f[0]) != 0:
        return 0
    return bw


@njit(cache=True, nogil=True)
def split_solve(mat: Matrices, fac: Factors, op: float, b: NDArray) -> None:
    """b <- P^-1 b with the factors of :func:`split_refactor`: the riser's block, then the
    drillstring's with the coupling's share of the riser's solution moved to its side."""
    fr, fd, xr, xd = _views(fac.F)
    half = xr.shape[0]
    for ip in range(half):
        xr[ip] = b[_pair_dof(ip, 0)]
        xd[ip] = b[_pair_dof(ip, 1)]
    band_solve_nopivot(fr, PIPE_BAND, xr)
    tr, blk = mat.tr, fac.blocks
    for p in range(tr.shape[0]):
        r0 = xr[_pipe_dof(tr[p, 0])]
        r1 = xr[_pipe_dof(tr[p, 1])]
        for a in range(2):
            # P_dr = -op B_dr: the drillstring's right-hand side less P_dr x_r
            xd[_pipe_dof(tr[p, 2 + a])] += op * (blk[p, 2 + a, 0] * r0 + blk[p, 2 + a, 1] * r1)
    if fac.state[6] == TWISTED:
        gd, sd = _twisted_views(fac.G, fac.S)
        twisted_solve(fd, gd, sd, PIPE_BAND, pipe_twist(mat, fac)[1], xd)
    else:
        band_solve_nopivot(fd, PIPE_BAND, xd)
    for ip in range(half):
        b[_pair_dof(ip, 0)] = xr[ip]
        b[_pair_dof(ip, 1)] = xd[ip]
