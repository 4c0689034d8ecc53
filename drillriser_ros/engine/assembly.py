"""Mesh, degree-of-freedom map, global matrices and boundary conditions.

Both pipes share node levels z_i (node-to-node contact pairs). Per node the degrees of freedom
are ordered ``[riser w_x, riser w_x', riser w_y, riser w_y', ds w_x, ds w_x', ds w_y, ds w_y']``
(the drillstring four only when it is enabled), which keeps every matrix banded with half
bandwidth ``dofs_per_node + 1``. Matrices are kept in LAPACK band storage for the solver and as
CSR for products.

The node levels span the modelled drillstring (:func:`drillriser_ros.engine.ends.node_levels`):
with the rig ends they run below the lower flex joint (z < 0: BOP stack, wellhead, casing)
and above the upper one (z > L: diverter, rotary table). The riser's beam elements are only
those on [0, L] (nodes ``riser_first`` .. ``riser_last``); at the other levels the riser dofs
are prescribed and stand for the rigid housings around the drillstring (stack: at rest;
diverter and rotary table: with the vessel), so the contact units there are the drillstring
bearing on those bores.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from ..case.schema import Case
from . import beam
from .ends import DrillstringPath, contact_gaps, drillstring_path, node_levels
from .sections import Section, annulus_gap, buoyed_fraction, drillstring_section, riser_section
from .tension import TensionProfile, drillstring_tension, riser_tension

RISER, DRILLSTRING = 0, 1
X, Y = 0, 1
DISP, SLOPE = 0, 1


def node_heights(case: Case) -> NDArray:
    """Node heights [m]: the riser span [0, L] graded to the flex joints, plus the drillstring's
    extensions beyond them (see :func:`drillriser_ros.engine.ends.node_levels`)."""
    return node_levels(case)[0]


def tributary_lengths(z: NDArray) -> NDArray:
    """Length of pipe [m] each node stands for (half of each neighbouring element)."""
    h = np.diff(z)
    trib = np.zeros_like(z)
    trib[:-1] += h / 2
    trib[1:] += h / 2
    return trib


@dataclass(frozen=True)
class Structure:
    """The discretised pipe-in-pipe structure (constant between tension changes)."""

    #: Node heights [m].
    z: NDArray
    #: Tributary length per node [m].
    tributary: NDArray
    #: Number of pipes modelled (1: riser alone, 2: riser and drillstring).
    pipes: int
    #: Riser and drillstring sections (drillstring None when disabled).
    riser: Section
    drillstring: Section | None
    #: Riser section where buoyancy modules are fitted.
    riser_buoyed: Section
    #: Effective tension profiles [N].
    riser_tension: TensionProfile
    drillstring_tension: TensionProfile | None
    #: Stiffness (bending + geometric + flex joints) [CSR, N/m and consistent units].
    stiffness: sp.csr_matrix
    #: Consistent mass (structure + contents + added mass) [CSR, kg].
    mass: sp.csr_matrix
    #: Indices of prescribed degrees of freedom.
    prescribed: NDArray
    #: Boolean mask of free degrees of freedom.
    free: NDArray
    #: Radial annulus gap in the riser [m].
    gap: float
    #: Index of the node at the lower flex joint (z = 0) and at the upper one (z = L).
    riser_first: int = 0
    riser_last: int = -1
    #: Radial gap per node between the bore there and the drillstring [m] (riser annulus on
    #: [0, L], stack / casing / diverter bores beyond; inf without drillstring).
    contact_gap: NDArray | None = None
    #: Extent of the modelled drillstring.
    path: DrillstringPath | None = None
    #: Fraction of each riser node's tributary length fitted with buoyancy modules [-].
    buoyed: NDArray | None = None

    @property
    def riser_span(self) -> slice:
        """Slice of the node levels on the riser span [0, L]."""
        return slice(self.riser_first, self.riser_last % self.nodes + 1)

    @property
    def riser_tributary(self) -> NDArray:
        """Tributary length of riser pipe per node [m] (0 outside [0, L])."""
        t = np.zeros(self.nodes)
        sl = self.riser_span
        t[sl] = tributary_lengths(self.z[sl])
        return t

    @property
    def nodes(self) -> int:
        """Number of node levels."""
        return self.z.size

    @property
    def dofs_per_node(self) -> int:
        """Degrees of freedom per node level."""
        return 4 * self.pipes

    @property
    def ndof(self) -> int:
        """Total number of degrees of freedom."""
        return self.nodes * self.dofs_per_node

    @property
    def bandwidth(self) -> int:
        """Half bandwidth of every global matrix."""
        return self.dofs_per_node + 1

    def dof(self, pipe: int, comp: int, kind: int) -> NDArray:
        """Global indices over all nodes of one pipe / direction / kind (DISP or SLOPE)."""
        return np.arange(self.nodes) * self.dofs_per_node + 4 * pipe + 2 * comp + kind

    def translational(self) -> NDArray:
        """Per-node translational indices [n, 2 * pipes]: riser x, y (, ds x, y)."""
        base = np.arange(self.nodes)[:, None] * self.dofs_per_node
        offs = [0, 2] if self.pipes == 1 else [0, 2, 4, 6]
        return base + np.array(offs)[None, :]


def _element_dofs(n_nodes: int, ndn: int, pipe: int, comp: int) -> NDArray:
    e = np.arange(n_nodes - 1)
    b = 4 * pipe + 2 * comp
    return np.stack([e * ndn + b, e * ndn + b + 1, (e + 1) * ndn + b, (e + 1) * ndn + b + 1], 1)


def _scatter(rows: list, cols: list, vals: list, dofs: NDArray, mats: NDArray) -> None:
    rows.append(np.repeat(dofs, 4, axis=1).ravel())
    cols.append(np.tile(dofs, (1, 4)).ravel())
    vals.append(mats.ravel())


def assemble(case: Case, riser_top_tension_ratio: float | None = None,
             drillstring_top_tension_ratio: float | None = None,
             weight_on_bit: float | None = None, riser_top_tension: float | None = None,
             drillstring_top_tension: float | None = None) -> Structure:
    """Build the structure of ``case``; the optional arguments override the case's values.

    ``riser_top_tension`` [N] and ``drillstring_top_tension`` (hook load off bottom) [N],
    when given and > 0, win over the ratios (see :func:`drillriser_ros.engine.tension.top_tension`).
    """
    z, i0, i1 = node_levels(case)
    n = z.size
    pipes = 2 if case.drillstring.enabled else 1
    ndn = 4 * pipes
    h = np.diff(z)
    zm = z[:-1]
    rs = riser_section(case)
    rsb = riser_section(case, buoyed=True)
    rt = riser_tension(case, riser_top_tension_ratio, riser_top_tension)
    ds = drillstring_section(case) if pipes == 2 else None
    dt = drillstring_tension(case, drillstring_top_tension_ratio, weight_on_bit,
                             drillstring_top_tension) if pipes == 2 else None
    rows: list = []
    cols: list = []
    kv: list = []
    mrows: list = []
    mcols: list = []
    mv: list = []
    # riser elements on [0, L] only; buoyed elements carry the modules' mass
    r_el = np.arange(i0, i1)
    f_el = buoyed_fraction(case, z[i0:i1], z[i0 + 1:i1 + 1])
    r_mass = (1.0 - f_el) * rs.mass_per_length + f_el * rsb.mass_per_length
    d_el = np.arange(n - 1)
    specs = [(RISER, rs, rt, r_el, r_mass)]
    if pipes == 2:
        specs.append((DRILLSTRING, ds, dt, d_el, np.full(n - 1, ds.mass_per_length)))
    for pipe, sec, ten, el, mpl in specs:
        ke = beam.bending_stiffness(np.full(el.size, sec.bending_stiffness), h[el]) + \
            beam.geometric_stiffness(zm[el], h[el], ten)
        me = beam.consistent_mass(mpl, h[el])
        for comp in (X, Y):
            dofs = _element_dofs(n, ndn, pipe, comp)[el]
            _scatter(rows, cols, kv, dofs, ke)
            _scatter(mrows, mcols, mv, dofs, me)
    # flex joints: rotational springs on the riser slope at both ends (Eq. 9)
    for comp in (X, Y):
        for node, k in ((i0, case.riser.lower_joint_stiffness),
                        (i1, case.riser.upper_joint_stiffness)):
            i = node * ndn + 2 * comp + SLOPE
            rows.append(np.array([i]))
            cols.append(np.array([i]))
            kv.append(np.array([k]))
    ndof = n * ndn
    stiff = sp.csr_matrix((np.concatenate(kv), (np.concatenate(rows), np.concatenate(cols))),
                          shape=(ndof, ndof))
    mass = sp.csr_matrix((np.concatenate(mv), (np.concatenate(mrows), np.concatenate(mcols))),
                         shape=(ndof, ndof))
    # riser: position at both flex joints; all four dofs at the housings beyond them
    presc = [i0 * ndn + 0, i0 * ndn + 2, i1 * ndn + 0, i1 * ndn + 2]
    for node in [*range(i0), *range(i1 + 1, n)]:
        presc += [node * ndn + k for k in range(4)]
    if pipes == 2:
        # drillstring: position and slope at both far ends
        for node in (0, n - 1):
            presc += [node * ndn + 4 + k for k in range(4)]
    prescribed = np.array(sorted(presc))
    free = np.ones(ndof, bool)
    free[prescribed] = False
    gap = annulus_gap(case) if pipes == 2 else math.inf
    gaps = contact_gaps(case, z) if pipes == 2 else np.full(n, math.inf)
    trib = tributary_lengths(z)
    lo = np.concatenate([[z[0]], 0.5 * (z[:-1] + z[1:])])
    hi = np.concatenate([0.5 * (z[:-1] + z[1:]), [z[-1]]])
    lo, hi = np.clip(lo, 0.0, case.water_depth), np.clip(hi, 0.0, case.water_depth)
    buoyed = buoyed_fraction(case, lo, hi)
    return Structure(z, trib, pipes, rs, ds, rsb, rt, dt, stiff, mass, prescribed, free, gap,
                     i0, i1, gaps, drillstring_path(case), buoyed)


def to_band(matrix: sp.spmatrix, bandwidth: int) -> NDArray:
    """LAPACK band storage ab[bw + i - j, j] = A[i, j] of a banded sparse matrix."""
    coo = matrix.tocoo()
    n = matrix.shape[0]
    ab = np.zeros((2 * bandwidth + 1, n))
    if np.any(np.abs(coo.row - coo.col) > bandwidth):
        raise ValueError("matrix is wider than the given bandwidth")
    np.add.at(ab, (bandwidth + coo.row - coo.col, coo.col), coo.data)
    return ab


def constrain_band(ab: NDArray, prescribed: NDArray, bandwidth: int) -> None:
    """Zero the rows and columns of prescribed dofs in band storage and put 1 on the diagonal."""
    n = ab.shape[1]
    for i in prescribed:
        # column i: rows i-bw..i+bw -> ab[:, i]
        ab[:, i] = 0.0
        # row i: entries A[i, j] for j in [i-bw, i+bw] -> ab[bw + i - j, j]
        j = np.arange(max(0, i - bandwidth), min(n, i + bandwidth + 1))
        ab[bandwidth + i - j, j] = 0.0
        ab[bandwidth, i] = 1.0


def block_band_index(structure: Structure) -> tuple[NDArray, NDArray]:
    """Band-storage (row, col) indices [n, m, m] of each node's translational block."""
    tr = structure.translational()
    r = tr[:, :, None]
    c = tr[:, None, :]
    bw = structure.bandwidth
    return np.broadcast_to(bw + r - c, (tr.shape[0], tr.shape[1], tr.shape[1])), \
        np.broadcast_to(c, (tr.shape[0], tr.shape[1], tr.shape[1]))
