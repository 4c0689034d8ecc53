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
first node that changed. The error P leaves is the iteration's to remove: on the real-sea
cells' iteration matrices it contracts by 0.02-0.05 per iteration at the 6.25 and 12.5 ms
substeps and 0.08 at 0.1 s (docs/model.md, "Split factors"), inside the refactorisation
ratio.

The factors live in the pair's factor storage ``Factors.F`` (the riser's, the drillstring's,
then two work vectors of the solve) and each pipe's constant band in the twisted order's
``Factors.G``, with ``Factors.state[3]`` = :data:`SPLIT`. The robust path and any
factorisation with row interchanges use the pair's factors as before. The node blocks P
holds go to ``Factors.blocks`` as the pair's do, so the fast Newton's linear increment
(:func:`.integrator._linear_increment`) stays exact. No ROS, file or plotting imports.
"""

from __future__ import annotations

import math

from numba import njit
from numpy.typing import NDArray

from .banded import (
    band_lu_nopivot,
    band_lu_nopivot_from,
    band_max_diagonal,
    band_shape,
    band_solve_nopivot,
)
from .bundles import Factors, ForceOut, IterationMatrix, Matrices

#: ``Factors.state[3]`` of split factors (0-2 are the pair's dof orders).
SPLIT = 3
#: Half bandwidth of one pipe's matrix (four dofs per node), as :func:`.banded.band_shape`.
PIPE_BW = 5
PIPE_BAND = band_shape(PIPE_BW)
#: Row width of one pipe's factor storage.
PIPE_WIDTH = 3 * PIPE_BW + 1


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
def _assemble_pipe(fp: NDArray, cp: NDArray, start: int) -> None:
    """Rows and columns from ``start`` of a pipe's constant band ``cp`` into its factor
    storage ``fp``; the rest of ``fp`` is kept (:func:`.banded.band_lu_nopivot_from`)."""
    half = fp.shape[0]
    width = cp.shape[1]
    if start == 0:
        for j in range(half):
            for q in range(PIPE_BW):
                fp[j, q] = 0.0
    for j in range(start, half):
        for q in range(max(0, start - j + PIPE_BW), min(width, half - j + PIPE_BW)):
            fp[j, PIPE_BW + q] = cp[j, q]  # rows j - PIPE_BW + q in [start, half)


@njit(cache=True, nogil=True)
def _add_blocks(fr: NDArray, fd: NDArray, mat: Matrices, fo: ForceOut, op: float, cv: float,
                riser: bool, start: int, record: NDArray) -> None:
    """Add -op B to the pipes' factor storage for the node blocks B = jd + cv jv that P
    holds: the riser's without the contact (when ``riser``), the drillstring's of the nodes
    whose drillstring dofs lie from ``start`` on. ``record`` [units, 4, 4] gets what the
    factors hold, and the coupling blocks A_dr of every node (used by the solve, in no
    factor); the riser's coupling to the drillstring is zero in P."""
    kv = 2 * PIPE_BW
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
        ours = _pipe_dof(tr[p, 2]) >= start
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
                        fd[j, kv + i - j] += -op * blk


@njit(cache=True, nogil=True)
def split_refactor(mat: Matrices, itm: IterationMatrix, fac: Factors, fo: ForceOut, op: float,
                   cv: float, full: bool, tangent_change: float) -> int:
    """Factorise P (see the module docstring) into ``fac``.

    Both pipes from scratch when ``full``, when the factors are not valid or not split, or
    when no contact unit opened, closed or moved its tangent by more than
    ``tangent_change`` of its node's smallest constant diagonal since the factors took it
    (a slow iteration: the drag tangents); otherwise the drillstring alone, from the first
    node that did (:func:`.banded.band_lu_nopivot_from`). Counts a drillstring-only
    factorisation as a partial one (``fac.state[4]``, its dofs in ``fac.state[5]``).
    Returns the pair's half bandwidth, or 0 at a small pivot (the factors are then spoiled:
    the caller factorises the pair with row interchanges)."""
    F, piv, lu_state, lu_f, lu_active, lu_blk = (fac.F, fac.piv, fac.state, fac.scales,
                                                 fac.active, fac.blocks)
    cT, bw, tr = itm.band, mat.bw, mat.tr
    ca = fo.c_active
    fr, fd, _, _ = _views(F)
    half = fr.shape[0]
    cr, cd = _pipe_bands(fac.G)
    if lu_state[3] != SPLIT:  # the pipes' constant bands, kept while the factors stay split
        _split_bands(cT, bw, cr, cd)
    full = full or lu_state[0] == 0 or lu_state[3] != SPLIT
    start = half
    if not full:
        for p in range(ca.shape[0]):
            changed = ca[p] != lu_active[p]
            if not changed and ca[p] and tangent_change > 0.0:
                changed = tangent_moved(p, mat, cT, fo, cv, lu_blk, tangent_change)
            if changed:
                start = (_pipe_dof(tr[p, 2]) // 4) * 4
                break
        full = start >= half
    lu_state[3] = SPLIT
    if full:
        _assemble_pipe(fr, cr, 0)
        _assemble_pipe(fd, cd, 0)
        _add_blocks(fr, fd, mat, fo, op, cv, True, 0, lu_blk)
        lu_f[0] = band_max_diagonal(fd, PIPE_BW)
        if band_lu_nopivot(fr, PIPE_BAND, piv[:half]) != 0:
            return 0
        if band_lu_nopivot(fd, PIPE_BAND, piv[half:2 * half]) != 0:
            return 0
        return bw
    lu_state[4] += 1
    lu_state[5] += half - start
    _assemble_pipe(fd, cd, start)
    _add_blocks(fr, fd, mat, fo, op, cv, False, start, lu_blk)
    if band_lu_nopivot_from(fd, PIPE_BAND, start, lu_f[0]) != 0:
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
    band_solve_nopivot(fd, PIPE_BAND, xd)
    for ip in range(half):
        b[_pair_dof(ip, 0)] = xr[ip]
        b[_pair_dof(ip, 1)] = xd[ip]
