"""Post-processing: bending moments, shear, tensions, von Mises stress and flex-joint angles."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from ..case.schema import Case
from .assembly import DISP, DRILLSTRING, RISER, SLOPE, Structure, X, Y
from .forces import Forces
from .sections import Section
from .tension import TensionProfile, hydrostatic_pressure, true_wall_tension


@dataclass(frozen=True)
class PipeResponse:
    """Response of one pipe at every node level (arrays of length n, or [n, 2] for vectors)."""

    #: Lateral position (east, north) of the centre line [m] [n, 2].
    position: NDArray
    #: Slope dw/dz (x, y) [-] [n, 2].
    slope: NDArray
    #: Bending moment components (about the curvature in xz and yz planes) [N m] [n, 2].
    moment: NDArray
    #: Shear force components [N] [n, 2].
    shear: NDArray
    #: Effective tension [N] [n].
    effective_tension: NDArray
    #: True wall tension [N] [n].
    wall_tension: NDArray
    #: Maximum von Mises stress over the outer fibre [Pa] [n].
    von_mises: NDArray

    @property
    def deflection(self) -> NDArray:
        """Magnitude of the lateral displacement [m] [n]."""
        return np.hypot(self.position[:, 0], self.position[:, 1])

    @property
    def moment_magnitude(self) -> NDArray:
        """Magnitude of the bending moment [N m] [n]."""
        return np.hypot(self.moment[:, 0], self.moment[:, 1])

    @property
    def rotation(self) -> NDArray:
        """Inclination of the axis from vertical [rad] [n]."""
        return np.arctan(np.hypot(self.slope[:, 0], self.slope[:, 1]))


@dataclass(frozen=True)
class Snapshot:
    """The twin's state at one instant, in engineering quantities."""

    #: Time [s].
    t: float
    #: Node heights above the mudline [m].
    z: NDArray
    riser: PipeResponse
    #: None for the riser-alone model.
    drillstring: PipeResponse | None
    #: Contact normal force per node [N] [n].
    contact_force: NDArray
    #: Hydrodynamic load on the riser per length (east, north) [N/m] [n, 2].
    riser_load: NDArray
    #: Upper / lower flex joint inclination components (x, y) [rad].
    upper_joint: NDArray
    lower_joint: NDArray
    #: Upper / lower flex joint stiffness [N m/rad].
    upper_joint_stiffness: float
    lower_joint_stiffness: float
    #: Vessel offset applied at the riser top (east, north) [m].
    vessel_offset: NDArray
    #: Indices of the node levels at the lower (z = 0) and upper (z = L) flex joint. Levels
    #: below / above them exist with the rig drillstring ends: there the riser arrays
    #: describe the rigid housings (BOP stack at rest; diverter with the vessel; zero
    #: stress) and the contact force is the drillstring bearing on those bores.
    riser_first: int = 0
    riser_last: int = -1

    @property
    def riser_span(self) -> slice:
        """Slice of the node levels on the riser span [0, L]."""
        return slice(self.riser_first, self.riser_last % self.z.size + 1)

    @property
    def upper_joint_angle(self) -> float:
        """Upper flex joint angle: inclination of the riser axis from vertical at the top [rad]."""
        return float(math.atan(math.hypot(*self.upper_joint)))

    @property
    def lower_joint_angle(self) -> float:
        """Lower flex joint angle: inclination from vertical at the lower flex joint [rad]."""
        return float(math.atan(math.hypot(*self.lower_joint)))

    @property
    def upper_joint_moment(self) -> float:
        """Moment carried by the upper flex joint [N m]."""
        return self.upper_joint_stiffness * self.upper_joint_angle

    @property
    def lower_joint_moment(self) -> float:
        """Moment carried by the lower flex joint [N m]."""
        return self.lower_joint_stiffness * self.lower_joint_angle


@njit(cache=True, nogil=True)
def bending_kernel(u: NDArray, dofs: NDArray, z: NDArray, lo: int, hi: int, ei: float,
                   pos: NDArray, slope: NDArray, moment: NDArray, shear: NDArray) -> None:
    """Positions, slopes, moments EI w" and shears -EI w"' [n, 2] of one pipe at the nodes:
    the Hermite interpolant's second and third derivatives at the nodes, interior values the
    average of the two adjacent elements' end values (``test/model/numpy_reference.py`` keeps
    the numpy formula this must equal).

    ``dofs`` [4, n]: displacement and slope dofs of x, then of y; the beam is the node range
    lo <= i < hi (slopes, moments and shears are zero outside it, positions set everywhere).
    """
    n = z.shape[0]
    for c in range(2):
        dd = dofs[2 * c]
        ds = dofs[2 * c + 1]
        for i in range(n):
            pos[i, c] = u[dd[i]]
            slope[i, c] = 0.0
            moment[i, c] = 0.0
            shear[i, c] = 0.0
        for i in range(lo, hi):
            slope[i, c] = u[ds[i]]
        for i in range(lo, hi - 1):
            h = z[i + 1] - z[i]
            w1 = u[dd[i]]
            w2 = u[dd[i + 1]]
            t1 = h * u[ds[i]]
            t2 = h * u[ds[i + 1]]
            k0 = (6.0 * (w2 - w1) - 4.0 * t1 - 2.0 * t2) / (h * h)
            k1 = (6.0 * (w1 - w2) + 2.0 * t1 + 4.0 * t2) / (h * h)
            d3 = (12.0 * (w1 - w2) + 6.0 * (t1 + t2)) / (h * h * h)
            moment[i, c] += k0
            moment[i + 1, c] += k1
            shear[i, c] += d3
            shear[i + 1, c] += d3
        for i in range(lo, hi):
            f = 0.5 if lo < i < hi - 1 else 1.0
            moment[i, c] *= f * ei
            shear[i, c] *= -f * ei


@njit(cache=True, nogil=True)
def von_mises_kernel(moment: NDArray, r_out: float, second_moment: float, axial: NDArray,
                     hoop: NDArray, radial: NDArray, lo: int, hi: int, out: NDArray) -> None:
    """Largest von Mises stress [Pa] on the outer fibre (both sides of the bending axis) of
    the bending stress |M| r_out / I (``r_out`` [m], ``I`` [m^4]) from the moments [n, 2] on
    the node range lo <= i < hi, zero outside it, into ``out`` [n]. Axial stress = axial +/-
    bending; hoop stress from Lame's thick-wall solution at r_out (:func:`hoop_stress_outer`);
    radial stress -p_out; shear from torsion neglected. ``axial``, ``hoop``, ``radial`` [Pa]
    per node. The numpy form in test/model/numpy_reference.py gives the same numbers to the
    bit (a test holds them equal)."""
    n = out.shape[0]
    for i in range(n):
        out[i] = 0.0
    for i in range(lo, hi):
        bending = math.hypot(moment[i, 0], moment[i, 1]) * r_out / second_moment
        h = hoop[i]
        r = radial[i]
        best = 0.0
        for sign in (1.0, -1.0):
            sz = axial[i] + sign * bending
            vm = math.sqrt(0.5 * ((sz - h) ** 2 + (h - r) ** 2 + (r - sz) ** 2))
            if vm > best:
                best = vm
        out[i] = best


def hoop_stress_outer(p_in: NDArray, p_out: NDArray, r_in: float, r_out: float) -> NDArray:
    """Hoop stress at the outer fibre from Lame's thick-wall solution [Pa]."""
    ri2, ro2 = r_in**2, r_out**2
    return (2 * p_in * ri2 - p_out * (ro2 + ri2)) / (ro2 - ri2)


def pipe_response(case: Case, structure: Structure, u: NDArray, pipe: int, section: Section,
                  tension: TensionProfile, p_in_density: float, p_out_density: float,
                  nodes: slice | None = None, cache: dict | None = None) -> PipeResponse:
    """Engineering response of one pipe from the global displacement vector.

    ``nodes`` restricts the beam to a range of node levels (the riser's span): outside it the
    position is the prescribed one (the housings), slope, moment, shear and von Mises stress
    are zero and the tensions are those at the nearest end of the pipe. ``cache`` (a dict the
    caller keeps with ``structure``) holds what depends only on the structure, the tension
    and the fluids (dof indices, tensions, pressures), so a live twin computes it once.
    """
    z_all = structure.z
    sl = slice(0, z_all.size) if nodes is None else nodes
    n_all = z_all.size
    key = (pipe, section, tension, p_in_density, p_out_density, case.water_depth,
           case.gravity, sl.start, sl.stop)
    const = cache.get(key) if cache is not None else None
    if const is None:
        dofs = np.ascontiguousarray(np.stack([structure.dof(pipe, comp, kind)
                                              for comp in (X, Y) for kind in (DISP, SLOPE)]),
                                    dtype=np.int64)
        te = tension(z_all)
        depth = case.water_depth - z_all
        p_in = hydrostatic_pressure(p_in_density, case.gravity, depth)
        p_out = hydrostatic_pressure(p_out_density, case.gravity, depth)
        tw = true_wall_tension(te, p_in, section.inner_area, p_out, section.outer_area)
        axial = tw / section.area
        hoop = hoop_stress_outer(p_in, p_out, section.inner_diameter / 2,
                                 section.outer_diameter / 2)
        radial = -p_out
        # the tensions are handed out as they are, read-only (they depend only on the
        # structure, the tension and the fluids: every snapshot of a twin shares them)
        te.setflags(write=False)
        tw.setflags(write=False)
        const = (dofs, te, tw, axial, hoop, radial)
        if cache is not None:
            if len(cache) > 8:
                cache.clear()
            cache[key] = const
    dofs, te, tw, axial, hoop, radial = const
    pos = np.empty((n_all, 2))
    slope = np.empty((n_all, 2))
    moment = np.empty((n_all, 2))
    shear = np.empty((n_all, 2))
    vm = np.empty(n_all)
    lo, hi, _ = sl.indices(n_all)
    bending_kernel(np.ascontiguousarray(u, dtype=float), dofs, z_all, lo, hi,
                   float(section.bending_stiffness), pos, slope, moment, shear)
    von_mises_kernel(moment, float(section.outer_diameter / 2),
                     float(section.second_moment), axial, hoop, radial, lo, hi, vm)
    return PipeResponse(pos, slope, moment, shear, te, tw, vm)


def snapshot(case: Case, structure: Structure, t: float, u: NDArray,
             forces: Forces | None, cache: dict | None = None,
             contact_force: NDArray | None = None) -> Snapshot:
    """A :class:`Snapshot` of displacement vector u with the forces evaluated there.

    The arrays cover every node level of ``structure`` (the drillstring's extensions beyond
    the flex joints included); the riser's span is ``Snapshot.riser_span``. ``cache``: see
    :func:`pipe_response`. ``contact_force`` [N] per node replaces the contact force of
    ``forces`` (copied).
    """
    fl = case.fluids
    span = structure.riser_span
    riser = pipe_response(case, structure, u, RISER, structure.riser, structure.riser_tension,
                          fl.mud_density, fl.seawater_density, span, cache)
    ds = None
    if structure.pipes == 2 and structure.drillstring is not None and \
            structure.drillstring_tension is not None:
        ds = pipe_response(case, structure, u, DRILLSTRING, structure.drillstring,
                           structure.drillstring_tension, fl.mud_density, fl.mud_density,
                           cache=cache)
    n = structure.nodes
    cf = np.zeros(n)
    load = np.zeros((n, 2))
    if forces is not None:
        load = forces.riser_load
        if contact_force is None and forces.contact is not None:
            contact_force = forces.contact.normal
    if contact_force is not None:
        cf = contact_force.copy()
    i0, i1 = span.start, span.stop - 1
    return Snapshot(t, structure.z, riser, ds, cf, load, riser.slope[i1].copy(),
                    riser.slope[i0].copy(), case.riser.upper_joint_stiffness,
                    case.riser.lower_joint_stiffness, riser.position[i1].copy(), i0, i1)


class Snapshots:
    """Snapshots of one twin: :func:`snapshot` with the post-processing constants of the
    structure in use kept between calls (made anew when the structure is rebuilt)."""

    def __init__(self) -> None:
        self._structure: Structure | None = None
        self._cache: dict = {}

    def take(self, case: Case, structure: Structure, t: float, u: NDArray,
             forces: Forces | None, contact_force: NDArray | None = None) -> Snapshot:
        """:func:`snapshot` of u at model time t [s] (``contact_force`` [N] per node: see
        there)."""
        if self._structure is not structure:
            self._cache = {}
            self._structure = structure
        return snapshot(case, structure, t, u, forces, self._cache, contact_force)


def envelope(values: NDArray) -> dict[str, NDArray]:
    """min / max / mean / std over the first axis (time) of a [steps, n] array."""
    return {"min": values.min(axis=0), "max": values.max(axis=0), "mean": values.mean(axis=0),
            "std": values.std(axis=0)}
