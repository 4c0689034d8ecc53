"""Where the drillstring runs beyond the riser span, the bores that confine it, and the mesh.

Heights z [m] are measured up from the lower flex joint (z = 0, the riser's foot, which the
paper puts at the mudline) to the upper flex joint (z = L, the sea surface). With the rig
ends (``drillstring.end_condition = "rig"``, the default) the drillstring is modelled further:

* below the lower flex joint, through the BOP stack and wellhead (``stack_height``, bore
  ``stack_bore``) and on into the casing (``casing_length``, bore ``casing_bore``), to a far
  end at z = -(stack_height + casing_length) where it is centred and vertical in the casing
  (the drill-bit excitation of Eq. 12 is applied there);
* above the upper flex joint, through the diverter housing to the rotary table
  (``floor_height``, bore ``diverter_bore``), to a far end at z = L + floor_height where it
  is held on the derrick axis by the rotary table and top drive (position = vessel offset,
  vertical).

The riser itself stays on [0, L]; the housings beside the extensions (stack, diverter) are
rigid and move with the wellhead or the vessel. With ``end_condition = "paper"`` the
drillstring ends at the flex joints, clamped vertical (Eq. 12 read literally). Reasons for
each choice: docs/model.md, "Drillstring ends".

The mesh is graded towards the flex joints: the element length grows linearly with the
distance d from the nearest joint, h(d) = min(h_0 + growth d, h_core), with h_0 =
``mesh.joint_element_fraction`` x (L / elements) and h_core chosen so that the riser span
keeps exactly ``elements`` elements (the node count of the uniform mesh).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..case.schema import Case

#: Half the length of the zone about each flex joint whose contact counts as "bearing on the
#: flex-joint bore" [m] (a flex joint's body with its adapters is 2-4 m long).
FLEX_JOINT_BORE_HALF_LENGTH = 2.0


@dataclass(frozen=True)
class DrillstringPath:
    """Heights of the modelled drillstring's far ends and the bores along it."""

    #: ``"rig"`` or ``"paper"``.
    end_condition: str
    #: Riser span length L [m] (lower flex joint at 0, upper at L).
    span: float
    #: Height of the lower far end (<= 0) and of the upper far end (>= L) [m].
    bottom: float
    top: float
    #: Height of the wellhead (bottom of the BOP stack) [m] (<= 0).
    wellhead: float

    @property
    def length(self) -> float:
        """Modelled drillstring length [m]."""
        return self.top - self.bottom


def drillstring_path(case: Case) -> DrillstringPath:
    """The modelled drillstring's extent for ``case`` (the riser span alone for ``paper``)."""
    ds = case.drillstring
    L = case.water_depth
    if not ds.enabled or ds.end_condition == "paper":
        return DrillstringPath(ds.end_condition, L, 0.0, L, 0.0)
    return DrillstringPath(ds.end_condition, L, -(ds.stack_height + ds.casing_length),
                           L + ds.floor_height, -ds.stack_height)


def bore_diameter(case: Case, z: NDArray) -> NDArray:
    """Inner diameter [m] of the conduit around the drillstring at heights ``z``.

    Riser bore on [0, L], BOP stack and wellhead on [-stack_height, 0), casing below, diverter
    housing and rotary table above L.
    """
    z = np.asarray(z, float)
    r = case.riser
    ds = case.drillstring
    out = np.full(z.shape, r.outer_diameter - 2.0 * r.wall_thickness)
    if ds.end_condition == "rig":
        out[z < 0.0] = ds.stack_bore
        out[z < -ds.stack_height] = ds.casing_bore
        out[z > case.water_depth] = ds.diverter_bore
    return out


def contact_gaps(case: Case, z: NDArray) -> NDArray:
    """Radial gap [m] between the bore and the drillstring's outer surface at ``z`` (Eq. 6)."""
    return (bore_diameter(case, z) - case.drillstring.outer_diameter) / 2.0


def joint_zone(z: NDArray, z_joint: float,
               half_length: float = FLEX_JOINT_BORE_HALF_LENGTH) -> NDArray:
    """Boolean mask of the nodes within ``half_length`` [m] of a flex joint at ``z_joint``."""
    return np.abs(np.asarray(z, float) - z_joint) <= half_length + 1e-9


# ---------------------------------------------------------------- graded mesh
def _grading(h0: float, growth: float, h_core: float) -> tuple[float, float]:
    """(elements c*, distance d*) where h(d) = h0 + growth d reaches h_core."""
    d_star = (h_core - h0) / growth
    return math.log(h_core / h0) / growth, d_star


def _count(d: NDArray | float, h0: float, growth: float, h_core: float) -> NDArray:
    """Elements c(d) = integral of dd / h(d) from the joint to distance d [-]."""
    d = np.asarray(d, float)
    c_star, d_star = _grading(h0, growth, h_core)
    graded = np.log1p(growth * np.minimum(d, d_star) / h0) / growth
    return np.where(d <= d_star, graded, c_star + (d - d_star) / h_core)


def _distance(c: NDArray | float, h0: float, growth: float, h_core: float) -> NDArray:
    """Inverse of :func:`_count`: distance from the joint [m] after c elements."""
    c = np.asarray(c, float)
    c_star, d_star = _grading(h0, growth, h_core)
    graded = h0 * np.expm1(growth * np.minimum(c, c_star)) / growth
    return np.where(c <= c_star, graded, d_star + (c - c_star) * h_core)


def grading_parameters(length: float, elements: int, fraction: float, growth: float
                       ) -> tuple[float, float]:
    """(h_0, h_core) [m] of a span of ``length`` [m] graded symmetrically to both ends.

    h_core solves 2 c(L/2) = elements (bisection; c decreases with h_core). Where even an
    unbounded core cannot fit (a short span with few elements), h_0 is raised until the graded
    zones meet in the middle with exactly ``elements`` elements.
    """
    h_mean = length / elements
    h0 = fraction * h_mean
    if fraction >= 1.0:
        return h_mean, h_mean
    half = length / 2.0
    n_min = 2.0 * math.log1p(growth * half / h0) / growth
    if n_min > elements:
        # no room for a core: h(d) = h0 + growth d over the whole half, h0 from the count
        h0 = growth * half / math.expm1(growth * elements / 2.0)
        return h0, h0 + growth * half
    lo, hi = h0 * (1 + 1e-12), h0 + growth * half
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if 2.0 * float(_count(half, h0, growth, mid)) > elements:
            lo = mid
        else:
            hi = mid
    return h0, 0.5 * (lo + hi)


def span_nodes(length: float, elements: int, fraction: float, growth: float) -> NDArray:
    """Node heights [m] of [0, length] with ``elements`` elements graded to both ends."""
    if fraction >= 1.0:
        return np.linspace(0.0, length, elements + 1)
    h0, hc = grading_parameters(length, elements, fraction, growth)
    k = np.arange(elements + 1, dtype=float)
    lower = _distance(k, h0, growth, hc)
    upper = length - _distance(elements - k, h0, growth, hc)
    z = np.where(k <= elements / 2.0, lower, upper)
    z[0], z[-1] = 0.0, length
    return z


def extension_nodes(length: float, h0: float, growth: float, h_core: float) -> NDArray:
    """Distances [m] from a joint of the nodes of an extension of ``length`` [m].

    The grading of the span continues past the joint (same h_0, growth and h_core), scaled
    so that the last node lands on the far end exactly. Returns 0 .. length.
    """
    if length <= 0.0:
        return np.zeros(1)
    c_end = float(_count(length, h0, growth, h_core))
    m = max(1, math.ceil(c_end - 1e-9))
    d = _distance(np.arange(m + 1) * c_end / m, h0, growth, h_core)
    d[-1] = length
    return d


def node_levels(case: Case) -> tuple[NDArray, int, int]:
    """(node heights z [m], index of the lower flex joint node, index of the upper one).

    The riser span [0, L] has ``mesh.elements`` (or ceil(L / element_length)) elements,
    graded towards both flex joints; the drillstring's extensions (rig ends) continue the
    grading beyond them.
    """
    L = case.water_depth
    m = case.mesh
    n_el = m.elements or max(1, math.ceil(L / m.element_length - 1e-9))
    z = span_nodes(L, n_el, m.joint_element_fraction, m.growth)
    path = drillstring_path(case)
    below = -path.bottom
    above = path.top - L
    if below <= 0.0 and above <= 0.0:
        return z, 0, z.size - 1
    h0, hc = grading_parameters(L, n_el, m.joint_element_fraction, m.growth)
    lo = -extension_nodes(below, h0, m.growth, hc)[::-1] if below > 0 else np.zeros(1)
    hi = L + extension_nodes(above, h0, m.growth, hc) if above > 0 else np.array([L])
    full = np.concatenate([lo[:-1], z, hi[1:]])
    i0 = lo.size - 1
    return full, i0, i0 + z.size - 1
