"""Multi-rate steps: the slow middle takes the whole step, the ends of the string their substeps.

Where a surging vessel makes the drillstring rattle against the riser, the local error
estimate asks for 8-16 substeps in the top few hundred metres of the drillstring; a strong
or oblique current adds contact that opens and closes in the lowest few hundred metres and
in the stack's bores. The riser and the middle of the string would take 1-1.3 substeps
(docs/model.md, "Multi-rate steps"). A multi-rate step therefore

1. takes the step for the whole structure at once (the *coarse* step), with the contact
   units inside the fine regions left out: whatever a region does in it is taken again
   below, and without its impacts the coarse Newton converges as in a calm sea;
2. accepts it only if the local error estimate of the slow middle (both interface nodes
   included) is within the tolerance and no contact unit there opened or closed;
3. takes each fine region in adaptive substeps of its own, in one compiled call each
   (:func:`.stepper.substep_loop`), its interface node following the coarse step
   (:class:`.bundles.Interface`: cubic Hermite in time) and its far end its supports (the
   vessel at the top; the wellhead, the casing and the bit at the bottom), exactly as the
   whole structure's substeps would move them. The *top* region holds every node level from
   :data:`FINE_FRACTION` of the water depth below the riser's top up, the *bottom* region
   every level from the drillstring's end up to :data:`FINE_FRACTION` of the water depth
   above the riser's foot (both pipes). The bottom region is taken only while contact below
   the riser's foot (in the stack's and the well's bores) opens and closes: for
   :data:`RETRY_AFTER` after a change there. Otherwise that end is part of the coarse step,
   which costs less than a region's Newton where its contact is light. Where a steep surge
   makes the rattle reach below the top region's interface, the *deep* top region (every
   level from :data:`DEEP_FRACTION` of the water depth below the riser's top up) takes the
   top region's place, for :data:`RETRY_AFTER` after a contact change between the two
   interfaces;
4. joins them: each region's state, forces and history rows beyond its interface, the coarse
   step's in the middle, the interface nodes' history rows formed again.

A refused step is taken with the whole structure's substeps (:class:`.dynamics.Dynamics`
decides when to try; docs/model.md says when it does not).

:class:`FineRegion` holds one region's structure (rows and columns of the whole one), its
loads and its integrator; :class:`MultiRate` the regions, the coarse integrator and when to
try. No ROS, file or plotting imports.
"""

from __future__ import annotations

import dataclasses
from collections import Counter
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numba import njit
from numpy.typing import NDArray

from .assembly import Structure
from .bundles import CompiledCall, Excitation, Interface, Sea
from .contact import ContactResult
from .forces import ForceModel, Forces
from .integrator import HHTIntegrator
from .stepper import loop_arrays, substep_loop

#: Extent of each fine region from its end of the riser, as a fraction of the water depth: the
#: top and the bottom 500 m of the paper's 2000 m case (where its drillstring rattles in a
#: surge; and the stack's and the well's bores, where a strong current presses it in and its
#: contact opens and closes). The bottom region's interface that far from the bores keeps the
#: coarse step, which leaves the bores' contact out, from moving it (docs/model.md).
FINE_FRACTION = 0.25
#: Extent of the deep top region, as a fraction of the water depth below the riser's top: in
#: a 3 m surge at 8 or 9 s the contact also opens and closes 500-750 m below the paper 2000 m
#: case's top (docs/model.md, "Multi-rate steps").
DEEP_FRACTION = 0.35
#: Model time [s] the twin takes whole-structure steps for after a start or a resync, and
#: after two contact changes in the slow middle less than this apart; also the longest wait
#: after refused multi-rate steps.
RETRY_AFTER = 2.0
#: Wait [s] after a refused multi-rate step (the error in the middle too large, a contact
#: change there, a Newton failure), doubled at each refusal that follows up to
#: :data:`RETRY_AFTER`, and back to this after an accepted one.
RETRY_FIRST = 0.2
#: Fewest node levels in the slow middle for a multi-rate step to pay.
MIN_SLOW_LEVELS = 8
#: Fewest node levels in a fine region (fewer: that end stays in the coarse step).
MIN_REGION_LEVELS = 4
#: Largest share of the node levels both fine regions together may hold; beyond it the
#: bottom region is left out. Its substeps then cost about what the whole structure's do, on
#: top of the coarse step: the paper 2000 m case holds 0.68 of its levels in the two regions;
#: on a 50 m mesh it would hold 0.83, and there an offset step took 23.5 Newton iterations a
#: step with both regions against 18.0 for the whole structure (the paper 1000 m case: 0.81).
MAX_FINE_SHARE = 0.75


@dataclass
class FineRegion:
    """The node levels ``lo`` .. ``hi`` (inclusive) as a structure of their own, the interface
    node at level ``edge`` (``lo`` for the top region, ``hi`` for the bottom one).

    The region's dofs are the whole structure's ``lo`` x dofs per node to ``(hi + 1)`` x dofs
    per node; its prescribed dofs are the interface node's (all of them) and the whole
    structure's prescribed dofs in the region (the vessel's at the top; the wellhead's, the
    casing's and the bit's at the bottom).
    """

    lo: int
    hi: int
    edge: int
    dofs_per_node: int
    structure: Structure
    forces_model: ForceModel
    integrator: HHTIntegrator
    #: Positions in the region's prescribed dofs of the interface node's dofs [dofs per node].
    interface_idx: NDArray
    #: Positions of the vessel's (x, y) dofs and of the bit's in the region's prescribed dofs
    #: [k, 2] (empty where the region has none).
    vessel_idx: NDArray
    bit_idx: NDArray
    #: Free translational dofs of the region (local): where its error is measured.
    error_dofs: NDArray
    #: Rows of the interface node in the whole structure's stiffness and mass [CSR].
    k_rows: sp.csr_matrix
    m_rows: sp.csr_matrix
    #: The region's substeps per step, carried over, and its calm time [s].
    n: int = 1
    calm: float = 0.0

    def __post_init__(self) -> None:
        self.loop = CompiledCall(substep_loop)
        s, dpn, lo = self.structure, self.dofs_per_node, self.lo
        self.work, self.buffers = loop_arrays(s.ndof, s.prescribed.size, s.nodes)
        #: The node levels of the whole structure the region's substeps set (all but the
        #: interface node), in the whole structure's levels and in the region's, and as dofs.
        self.own = slice(lo + 1, self.hi + 1) if self.edge == lo else slice(lo, self.hi)
        self.own_local = slice(self.own.start - lo, self.own.stop - lo)
        self.own_dofs = slice(self.own.start * dpn, self.own.stop * dpn)
        self.own_local_dofs = slice(self.own_local.start * dpn, self.own_local.stop * dpn)
        #: The region's dofs and its interface node's, in the whole structure.
        self.dofs = slice(lo * dpn, (self.hi + 1) * dpn)
        self.interface_dofs = slice(self.edge * dpn, (self.edge + 1) * dpn)

    def join_forces(self, f: NDArray, load: NDArray, contact: ContactResult | None) -> None:
        """Set the region's own rows of the joined forces (copies of the coarse step's) from its
        last substep: a node's drag and contact depend on its own dofs only."""
        lw = self.work
        f[self.own_dofs] = lw.acc_f[self.own_local_dofs]
        own, local = self.own, self.own_local
        load[own] = lw.acc_load[local] / self.forces_model.tributary[local, None]
        if contact is not None:
            contact.force[own] = lw.acc_cf[local]
            contact.normal[own] = lw.acc_cn[local]
            contact.active[own] = lw.acc_ca[local]

    def interface_history(self, g: NDArray, u: NDArray, v: NDArray, f: NDArray) -> None:
        """Set the interface node's rows of the history vector ``g`` from its definition,
        a0 M v + K (u + a1 v) - f (:meth:`.integrator.HHTIntegrator.history`)."""
        k, m = self.k_rows, self.m_rows
        _history_rows(g, self.interface_dofs.start, m.indptr, m.indices, m.data, k.indptr,
                      k.indices, k.data, u, v, f, float(self.integrator.a0),
                      float(self.integrator.a1))

    def interface(self, u0: NDArray, v0: NDArray, a0: NDArray, u1: NDArray, v1: NDArray,
                  a1: NDArray, t0: float, dt: float) -> Interface:
        """The interface node's motion over the step [t0, t0 + dt] from the whole structure's
        states at its ends (global vectors)."""
        ii = self.interface_dofs
        return Interface(self.interface_idx, u0[ii].copy(), v0[ii].copy(), a0[ii].copy(),
                         u1[ii].copy(), v1[ii].copy(), a1[ii].copy(), float(t0), float(dt))

    def sea(self, whole: Sea) -> Sea:
        """The whole structure's sea bundle on the region's node levels."""
        lv = slice(self.lo, self.hi + 1)
        return whole._replace(current=np.ascontiguousarray(whole.current[lv]),
                              attenuation=np.ascontiguousarray(whole.attenuation[lv]))

    def excitation(self, whole: Excitation) -> Excitation:
        """The whole structure's support motion on the region: the vessel's at the top, the
        bit's at the bottom."""
        return whole._replace(vessel_idx=self.vessel_idx, bit_idx=self.bit_idx)


@dataclass
class Mode:
    """One way of taking a multi-rate step: the fine regions it takes (the top one first),
    its coarse integrator (no contact in those regions) and the node levels its coarse step
    is checked on (the rest, the interface nodes included), with their free translational
    dofs (global)."""

    regions: list[FineRegion]
    coarse: HHTIntegrator
    checked: slice
    error_dofs: NDArray


@dataclass
class MultiRate:
    """The fine regions of a structure, the ways of stepping with them (:class:`Mode`) and the
    state of the rules that say when a multi-rate step is tried and with which regions
    (:class:`.dynamics.Dynamics`)."""

    #: The top region only, the bottom in the coarse step.
    top_only: Mode
    #: The top and the bottom region (None: the structure has no bottom region).
    both: Mode | None
    #: Node levels of the slow middle: where two contact changes less than
    #: :data:`RETRY_AFTER` apart hold the steps whole (the top region's interface and every
    #: level below it, down to the riser's foot where there is a bottom region; after a step
    #: with both regions, down to the bottom region's interface); :meth:`watch` leaves
    #: :attr:`band` out of it.
    slow: slice
    #: Node levels below the riser's foot (empty without a bottom region): a contact change
    #: there has the next steps take the bottom region.
    bottom: slice
    #: The deep top region alone (None: the structure has none).
    deep: Mode | None = None
    #: Node levels above the deep top region's interface up to the top region's (empty
    #: without a deep top region): a contact change there has the next steps take it.
    band: slice = dataclasses.field(default_factory=lambda: slice(0, 0))
    #: Model time [s] before which no multi-rate step is tried.
    retry_at: float = -np.inf
    #: The wait after the next refusal [s] (see :data:`RETRY_FIRST`).
    backoff: float = RETRY_FIRST
    #: Model time [s] of the last contact change in the slow middle (a start or a resync
    #: counts as one).
    slow_changed: float = -np.inf
    #: Model time [s] until which the steps take the bottom region.
    bottom_until: float = -np.inf
    #: Model time [s] until which the steps take the deep top region (where the bottom
    #: region is not wanted).
    deep_until: float = -np.inf
    #: Which contact units were closed after the last step, from the top region's interface
    #: down.
    closed: NDArray | None = None

    def __post_init__(self) -> None:
        #: Multi-rate steps refused, by reason (for benchmarks and tests).
        self.refused: Counter[str] = Counter()
        #: The way the last multi-rate step was taken (None: none since the last reset).
        self.last_mode: Mode | None = None

    @property
    def last(self) -> list[FineRegion]:
        """The regions of the last multi-rate step (empty: none since the last reset)."""
        return self.last_mode.regions if self.last_mode is not None else []

    @property
    def top(self) -> FineRegion:
        """The top region (the one the vessel moves)."""
        return self.top_only.regions[0]

    @property
    def modes(self) -> list[Mode]:
        """Every way of taking a multi-rate step."""
        return [m for m in (self.top_only, self.both, self.deep) if m is not None]

    @property
    def regions(self) -> list[FineRegion]:
        """Every fine region (the top one first)."""
        out: list[FineRegion] = []
        for m in self.modes:
            out += [r for r in m.regions if all(r is not o for o in out)]
        return out

    @property
    def n(self) -> int:
        """The most substeps per step a region of the last multi-rate step carries over."""
        return max((r.n for r in self.last or self.top_only.regions), default=1)

    def mode(self, t: float) -> Mode:
        """The regions a multi-rate step at model time ``t`` [s] takes: the bottom region's
        wanted first (the bores), then the deep top region."""
        if self.both is not None and t < self.bottom_until:
            return self.both
        if self.deep is not None and t < self.deep_until:
            return self.deep
        return self.top_only

    def refuse(self, reason: str) -> None:
        """Count a refused multi-rate step (see :attr:`refused`); returns None."""
        self.refused[reason] += 1

    def reset(self, t: float) -> None:
        """A start or a resync at model time ``t`` [s]: the contact is not known quiet yet, so
        no multi-rate step before ``t`` + :data:`RETRY_AFTER`."""
        for r in self.regions:
            r.n, r.calm = 1, 0.0
        self.last_mode = None
        self.retry_at = t + RETRY_AFTER
        self.closed = None
        self.slow_changed = t
        self.bottom_until = self.deep_until = -np.inf

    def watch(self, active: NDArray, t: float, mode: Mode | None = None) -> None:
        """After a step ending at model time ``t`` [s] with the contact units ``active``
        closed (``mode``: the way a multi-rate step was taken; None: a whole step): a unit of
        the slow middle that opened or closed within :data:`RETRY_AFTER` of the change there
        before holds the steps whole for that long (there the intermittent contact needs the
        substeps the whole structure's error control gives it; an isolated change does not
        stop them); a unit below the riser's foot that did has the steps take the bottom
        region for that long, one between the deep and the top region's interfaces the deep
        top region."""
        closed = active[:self.slow.stop].copy()
        last, self.closed = self.closed, closed
        if last is None:
            return
        changed = closed != last
        b, d = self.bottom, self.band
        if b.stop > b.start and changed[b].any():
            self.bottom_until = t + RETRY_AFTER
        s = self.both.checked if mode is not None and mode is self.both else self.slow
        if d.stop > d.start:
            if changed[d].any():
                self.deep_until = t + RETRY_AFTER
            s = slice(s.start, min(s.stop, d.start))
        if changed[s].any():
            self.refused["contact changed in the middle"] += 1
            if t - self.slow_changed < RETRY_AFTER:  # not an isolated change: intermittent
                self.retry_at = t + RETRY_AFTER
            self.slow_changed = t

    @staticmethod
    def joined_forces(mode: Mode, coarse: Forces) -> Forces:
        """The forces of the joined state: the coarse step's where it is checked, each
        region's last substep's beyond its interface. ``coarse`` is a step's own result
        (:meth:`.forces.ForceWork.result`: copies of the work arrays, without tangents) and
        is joined in place."""
        for r in mode.regions:
            r.join_forces(coarse.vector, coarse.riser_load, coarse.contact)
        return coarse


@njit(cache=True, nogil=True)
def _history_rows(g: NDArray, first: int, m_ptr: NDArray, m_idx: NDArray, m_val: NDArray,
                  k_ptr: NDArray, k_idx: NDArray, k_val: NDArray, u: NDArray, v: NDArray,
                  f: NDArray, a0: float, a1: float) -> None:
    """g[first + r] = a0 (M v)_r + (K (u + a1 v))_r - f[first + r] for the rows r of the
    CSR row blocks of M and K given (products summed in their stored order, as scipy's)."""
    for r in range(m_ptr.shape[0] - 1):
        mv = 0.0
        for q in range(m_ptr[r], m_ptr[r + 1]):
            mv += m_val[q] * v[m_idx[q]]
        kv = 0.0
        for q in range(k_ptr[r], k_ptr[r + 1]):
            j = k_idx[q]
            kv += k_val[q] * (u[j] + a1 * v[j])
        g[first + r] = a0 * mv + kv - f[first + r]


def _integrator_like(integrator: HHTIntegrator, structure: Structure,
                     model: ForceModel, split: bool) -> HHTIntegrator:
    """An integrator of ``structure`` under ``model`` with ``integrator``'s damping and
    Newton settings, on split factors (:mod:`.split`) if ``split``, else on the pair's: the
    fine regions' substeps take split factors, the coarse step the pair's, whose light
    contact in the middle took more Newton iterations on split factors than their cheaper
    factorisations saved (docs/model.md, "Split factors")."""
    out = HHTIntegrator(structure, model, (integrator.a0, integrator.a1),
                        alpha=integrator.alpha, tolerance=integrator.tolerance,
                        max_iterations=integrator.max_iterations,
                        displacement_tolerance=integrator.displacement_tolerance)
    out.split_factors = split and integrator.split_factors
    out.contraction_stop = integrator.contraction_stop
    return out


def _region(s: Structure, model: ForceModel, integrator: HHTIntegrator, lo: int, hi: int,
            edge: int, vessel_idx: NDArray, bit_idx: NDArray) -> FineRegion:
    """The region of levels ``lo`` .. ``hi`` of ``s`` with its interface at ``edge``;
    ``vessel_idx`` and ``bit_idx`` are positions in the whole prescribed vector [k, 2] of
    supports inside it."""
    dpn = s.dofs_per_node
    d_lo, d_hi = lo * dpn, (hi + 1) * dpn
    gp = np.asarray(s.prescribed, dtype=np.int64)
    inside = gp[(gp >= d_lo) & (gp < d_hi)] - d_lo
    d_edge = (edge - lo) * dpn
    presc = np.unique(np.concatenate([inside, np.arange(d_edge, d_edge + dpn)]))
    ndof = d_hi - d_lo
    free = np.ones(ndof, dtype=bool)
    free[presc] = False
    lv = slice(lo, hi + 1)
    span_last = s.riser_last % s.nodes
    sub = dataclasses.replace(
        s, z=s.z[lv].copy(), tributary=s.tributary[lv].copy(),
        stiffness=s.stiffness[d_lo:d_hi, d_lo:d_hi].tocsr(),
        mass=s.mass[d_lo:d_hi, d_lo:d_hi].tocsr(),
        prescribed=presc, free=free, riser_first=max(s.riser_first % s.nodes - lo, 0),
        riser_last=min(span_last, hi) - lo,
        contact_gap=None if s.contact_gap is None else s.contact_gap[lv].copy(),
        buoyed=None if s.buoyed is None else s.buoyed[lv].copy())
    c = model.contact
    k, g, damping = c.arrays()
    units = dataclasses.replace(c, stiffness=k[lv].copy(), gap=g[lv].copy(),
                                damping=damping[lv].copy())
    sub_model = ForceModel(model.drag_coef[lv].copy(), model.inertia_coef[lv].copy(), units,
                           sub.translational(), model.tributary[lv].copy())
    fine = _integrator_like(integrator, sub, sub_model, True)

    def local(idx: NDArray) -> NDArray:
        idx = np.asarray(idx, dtype=np.int64).reshape(-1, 2)
        return np.ascontiguousarray(np.searchsorted(presc, gp[idx] - d_lo).astype(np.int64))

    tr = sub.translational().ravel()
    rows = slice(edge * dpn, (edge + 1) * dpn)
    return FineRegion(lo, hi, edge, dpn, sub, sub_model, fine,
                      np.searchsorted(presc, np.arange(d_edge, d_edge + dpn)).astype(np.int64),
                      local(vessel_idx), local(bit_idx), np.ascontiguousarray(tr[free[tr]]),
                      s.stiffness[rows].tocsr(), s.mass[rows].tocsr())


def multirate_regions(structure: Structure, model: ForceModel, integrator: HHTIntegrator,
                      vessel_idx: NDArray, bit_idx: NDArray | None, water_depth: float
                      ) -> MultiRate | None:
    """The fine regions of ``structure`` (see the module docstring), or None where a
    multi-rate step does not apply: the riser alone, no contact units, the bit above the top
    region's interface, or too few node levels in the top region or the middle. The bottom
    region is left out (that end stays in the coarse step) where the bit is not in it, where
    it would leave too few levels in the middle, or where both regions would hold more than
    :data:`MAX_FINE_SHARE` of the levels; the deep top region where it would hold more, or
    leave too few levels in the middle, or hold the bit."""
    s = structure
    if s.pipes != 2 or model.contact is None:
        return None
    gp = np.asarray(s.prescribed, dtype=np.int64)
    dpn = s.dofs_per_node
    bits = np.zeros((0, 2), dtype=np.int64) if bit_idx is None or not np.size(bit_idx) else \
        np.asarray(bit_idx, dtype=np.int64).reshape(-1, 2)
    vessel = np.asarray(vessel_idx, dtype=np.int64).reshape(-1, 2)
    span_first, span_last = s.riser_first % s.nodes, s.riser_last % s.nodes
    def below_top(fraction: float) -> int:
        """The first node level at or above ``fraction`` of the depth below the riser's top."""
        return int(np.searchsorted(s.z, float(s.z[span_last]) - fraction * water_depth))

    k0 = below_top(FINE_FRACTION)
    if k0 < MIN_SLOW_LEVELS or s.nodes - k0 < MIN_REGION_LEVELS:
        return None
    if np.any(gp[bits] >= k0 * dpn) or np.any(gp[vessel] < k0 * dpn):
        return None
    k1 = int(np.searchsorted(s.z, float(s.z[span_first]) + FINE_FRACTION * water_depth))
    share = (k1 + 1 + s.nodes - k0) / s.nodes
    no_bottom = span_first < 1 or k1 < MIN_REGION_LEVELS or k0 - k1 < MIN_SLOW_LEVELS or \
        share > MAX_FINE_SHARE or bool(np.any(gp[bits] >= k1 * dpn))
    c = model.contact
    k, g, damping = c.arrays()
    tr_all = s.translational().ravel()

    def mode(regions: list[FineRegion], lo: int, hi: int = k0) -> Mode:
        g_open = g.copy()  # no contact in the regions in the coarse step
        for r in regions:
            g_open[r.own] = np.inf
        coarse_model = dataclasses.replace(
            model, contact=dataclasses.replace(c, stiffness=k, gap=g_open, damping=damping))
        coarse = _integrator_like(integrator, s, coarse_model, False)
        dofs = tr_all[s.free[tr_all] & (tr_all >= lo * dpn) & (tr_all < (hi + 1) * dpn)]
        return Mode(regions, coarse, slice(lo, hi + 1), np.ascontiguousarray(dofs))

    none = np.zeros((0, 2), dtype=np.int64)
    top = _region(s, model, integrator, k0, s.nodes - 1, k0, vessel, none)
    top_only = mode([top], 0)
    # the deep top region: where it leaves the middle enough levels and holds no bit
    kd = below_top(DEEP_FRACTION)
    deep, band = None, slice(0, 0)
    if MIN_SLOW_LEVELS <= kd < k0 and (s.nodes - kd) / s.nodes <= MAX_FINE_SHARE and \
            not np.any(gp[bits] >= kd * dpn) and \
            (no_bottom or kd - k1 >= MIN_SLOW_LEVELS):
        deep = mode([_region(s, model, integrator, kd, s.nodes - 1, kd, vessel, none)], 0, kd)
        band = slice(kd + 1, k0 + 1)
    if no_bottom:
        return MultiRate(top_only, None, slice(0, k0 + 1), slice(0, 0), deep, band)
    bottom = _region(s, model, integrator, 0, k1, k1, none, bits)
    return MultiRate(top_only, mode([top, bottom], k1), slice(span_first, k0 + 1),
                     slice(0, span_first), deep, band)
