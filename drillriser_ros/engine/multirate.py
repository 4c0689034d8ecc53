"""Multi-rate steps: the slow structure takes the whole step, the top region its substeps.

Where a surging vessel makes the drillstring rattle against the riser, the local error
estimate asks for 8-16 substeps in the top few hundred metres of the drillstring only; the
riser and the rest of the string would take 1-1.3 (docs/model.md, "Multi-rate steps"). A
multi-rate step therefore

1. takes the step for the whole structure at once (the *coarse* step), with the contact
   units above the interface node left out: whatever the region does in it is taken again
   below, and without its impacts the coarse Newton converges as in a calm sea;
2. accepts it only if the local error estimate below the interface (the interface node
   included) is within the tolerance and no contact unit there opened or closed;
3. takes the region above the interface (both pipes, every node level from
   :data:`FINE_FRACTION` of the water depth below the surface up) in adaptive substeps, in
   one compiled call (:func:`.stepper.substep_loop`), its bottom node following the coarse
   step (:class:`.bundles.Interface`: cubic Hermite in time) and its top the vessel, exactly
   as the whole structure's substeps would move it;
4. joins the two: the region's state, forces and history rows above the interface, the
   coarse step's at and below it, the interface node's history rows formed again.

A refused step is taken with the whole structure's substeps (:class:`.dynamics.Dynamics`
decides when to try; docs/model.md says when it does not).

:class:`FineRegion` holds the region's structure (rows and columns of the whole one), its
loads, its integrator and the coarse integrator. No ROS, file or plotting imports.
"""

from __future__ import annotations

import dataclasses
from collections import Counter
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .assembly import Structure
from .bundles import CompiledCall, Excitation, Interface, Sea
from .contact import ContactResult
from .forces import ForceModel, Forces
from .integrator import HHTIntegrator
from .stepper import loop_arrays, substep_loop

#: Depth of the fine region's bottom below the surface, as a fraction of the water depth
#: (the top 500 m of the paper's 2000 m case, where its drillstring rattles in a surge).
FINE_FRACTION = 0.25
#: Model time [s] the twin takes whole-structure steps for after a start or a resync, and
#: after two contact changes below the interface less than this apart; also the longest
#: wait after refused multi-rate steps.
RETRY_AFTER = 2.0
#: Wait [s] after a refused multi-rate step (the error below the interface too large, a
#: contact change there, a Newton failure), doubled at each refusal that follows up to
#: :data:`RETRY_AFTER`, and back to this after an accepted one.
RETRY_FIRST = 0.2
#: Fewest node levels below the interface for a multi-rate step to pay.
MIN_SLOW_LEVELS = 8


@dataclass
class FineRegion:
    """The region above the interface node ``k0`` as a structure of its own.

    The region's dofs are the whole structure's from ``d0`` = ``k0`` x dofs per node on; its
    prescribed dofs are the interface node's (all of them) and the whole structure's
    prescribed dofs above it (the vessel's).
    """

    #: Interface node level and its first dof in the whole structure.
    k0: int
    d0: int
    dofs_per_node: int
    structure: Structure
    forces_model: ForceModel
    integrator: HHTIntegrator
    #: The whole structure's integrator for the coarse step (no contact above ``k0``).
    coarse: HHTIntegrator
    #: Positions in the region's prescribed dofs of the interface node's dofs [dofs per node].
    interface_idx: NDArray
    #: Positions of the vessel's (x, y) dofs in the region's prescribed dofs [k, 2].
    vessel_idx: NDArray
    #: Free translational dofs of the region (local) and of the whole structure below the
    #: interface, the interface node included (global): where each error is measured.
    error_dofs: NDArray
    slow_error_dofs: NDArray
    #: The region's substeps per step, carried over, and its calm time [s].
    n: int = 1
    calm: float = 0.0
    #: Model time [s] before which no multi-rate step is tried.
    retry_at: float = -np.inf
    #: The wait after the next refusal [s] (see :data:`RETRY_FIRST`).
    backoff: float = RETRY_FIRST
    #: Model time [s] of the last contact change at or below the interface (a start or a
    #: resync counts as one).
    slow_changed: float = -np.inf
    #: Which contact units at and below the interface were closed after the last step.
    slow_closed: NDArray | None = None

    def __post_init__(self) -> None:
        #: Multi-rate steps refused, by reason (for benchmarks and tests).
        self.refused: Counter[str] = Counter()
        self.loop = CompiledCall(substep_loop)
        s = self.structure
        self.work, self.buffers = loop_arrays(s.ndof, s.prescribed.size, s.nodes)
        rows = slice(self.d0, self.d0 + self.dofs_per_node)
        self._k_rows = self.coarse.K[rows].tocsr()
        self._m_rows = self.coarse.M[rows].tocsr()

    def refuse(self, reason: str) -> None:
        """Count a refused multi-rate step (see :attr:`refused`); returns None."""
        self.refused[reason] += 1

    def joined_forces(self, coarse: Forces) -> Forces:
        """The forces of the joined state: the coarse step's at and below the interface node
        (a node's drag and contact depend on its own dofs only), the region's last substep's
        above it."""
        k0, d0, dpn, lw = self.k0, self.d0, self.dofs_per_node, self.work
        f = coarse.vector.copy()
        f[d0 + dpn:] = lw.acc_f[dpn:]
        load = coarse.riser_load.copy()
        load[k0 + 1:] = lw.acc_load[1:] / self.forces_model.tributary[1:, None]
        contact = None
        c = coarse.contact
        if c is not None:
            force, normal, active = c.force.copy(), c.normal.copy(), c.active.copy()
            force[k0 + 1:] = lw.acc_cf[1:]
            normal[k0 + 1:] = lw.acc_cn[1:]
            active[k0 + 1:] = lw.acc_ca[1:]
            contact = ContactResult(force, normal, active, None, None)
        return Forces(f, None, None, contact, load)

    def interface_history(self, g: NDArray, u: NDArray, v: NDArray, f: NDArray) -> None:
        """Set the interface node's rows of the history vector ``g`` from its definition,
        a0 M v + K (u + a1 v) - f (:meth:`.integrator.HHTIntegrator.history`)."""
        ii = slice(self.d0, self.d0 + self.dofs_per_node)
        a0, a1 = self.integrator.a0, self.integrator.a1
        g[ii] = a0 * (self._m_rows @ v) + self._k_rows @ (u + a1 * v) - f[ii]

    def interface(self, u0: NDArray, v0: NDArray, a0: NDArray, u1: NDArray, v1: NDArray,
                  a1: NDArray, t0: float, dt: float) -> Interface:
        """The interface node's motion over the step [t0, t0 + dt] from the whole structure's
        states at its ends (global vectors)."""
        ii = slice(self.d0, self.d0 + self.dofs_per_node)
        return Interface(self.interface_idx, u0[ii].copy(), v0[ii].copy(), a0[ii].copy(),
                         u1[ii].copy(), v1[ii].copy(), a1[ii].copy(), float(t0), float(dt))

    def sea(self, whole: Sea) -> Sea:
        """The whole structure's sea bundle on the region's node levels."""
        k0 = self.k0
        return whole._replace(current=np.ascontiguousarray(whole.current[k0:]),
                              attenuation=np.ascontiguousarray(whole.attenuation[k0:]))

    def excitation(self, whole: Excitation) -> Excitation:
        """The whole structure's support motion on the region: the vessel's (the bit is
        below the interface)."""
        return whole._replace(vessel_idx=self.vessel_idx,
                              bit_idx=np.zeros((0, 2), dtype=np.int64))


def fine_region(structure: Structure, model: ForceModel, integrator: HHTIntegrator,
                vessel_idx: NDArray, bit_idx: NDArray | None, water_depth: float
                ) -> FineRegion | None:
    """The fine region of ``structure`` (see the module docstring), or None where a
    multi-rate step does not apply: the riser alone, no contact units, the bit above the
    interface, or too few node levels on either side."""
    s = structure
    if s.pipes != 2 or model.contact is None:
        return None
    span_last = s.riser_last % s.nodes
    k0 = int(np.searchsorted(s.z, float(s.z[span_last]) - FINE_FRACTION * water_depth))
    if k0 < MIN_SLOW_LEVELS or s.nodes - k0 < 4:
        return None
    dpn = s.dofs_per_node
    d0 = k0 * dpn
    gp = np.asarray(s.prescribed, dtype=np.int64)
    if bit_idx is not None and bit_idx.size and np.any(gp[np.asarray(bit_idx)] >= d0):
        return None
    above = gp[gp >= d0] - d0
    presc = np.unique(np.concatenate([above, np.arange(dpn)]))
    free = np.ones(s.ndof - d0, dtype=bool)
    free[presc] = False
    sub = dataclasses.replace(
        s, z=s.z[k0:].copy(), tributary=s.tributary[k0:].copy(),
        stiffness=s.stiffness[d0:, d0:].tocsr(), mass=s.mass[d0:, d0:].tocsr(),
        prescribed=presc, free=free, riser_first=0, riser_last=span_last - k0,
        contact_gap=None if s.contact_gap is None else s.contact_gap[k0:].copy(),
        buoyed=None if s.buoyed is None else s.buoyed[k0:].copy())
    c = model.contact
    k, g, damping = c.arrays()
    units = dataclasses.replace(c, stiffness=k[k0:].copy(), gap=g[k0:].copy(),
                                damping=damping[k0:].copy())
    sub_model = ForceModel(model.drag_coef[k0:].copy(), model.inertia_coef[k0:].copy(), units,
                           sub.translational(), model.tributary[k0:].copy())
    settings = dict(alpha=integrator.alpha, tolerance=integrator.tolerance,
                    max_iterations=integrator.max_iterations)
    rayleigh = (integrator.a0, integrator.a1)
    fine = HHTIntegrator(sub, sub_model, rayleigh, **settings)
    g_open = g.copy()
    g_open[k0 + 1:] = np.inf  # no contact above the interface in the coarse step
    coarse_model = dataclasses.replace(
        model, contact=dataclasses.replace(c, stiffness=k, gap=g_open, damping=damping))
    coarse = HHTIntegrator(s, coarse_model, rayleigh, **settings)
    # the vessel's dofs: positions in the whole prescribed vector -> in the region's
    vessel = np.asarray(vessel_idx, dtype=np.int64).reshape(-1, 2)
    local = gp[vessel] - d0
    if np.any(local < 0):
        return None
    vessel_local = np.searchsorted(presc, local).astype(np.int64)
    tr = sub.translational().ravel()
    tr_all = s.translational().ravel()
    slow = tr_all[s.free[tr_all] & (tr_all < d0 + dpn)]
    return FineRegion(k0, d0, dpn, sub, sub_model, fine, coarse,
                      np.searchsorted(presc, np.arange(dpn)).astype(np.int64),
                      np.ascontiguousarray(vessel_local), np.ascontiguousarray(tr[free[tr]]),
                      np.ascontiguousarray(slow))
