"""Bending moments of the wellhead and the LMRP connector from the riser's loads (numpy).

The BOP stack is a rigid, vertical body below the lower flex joint: the LMRP (height h_L,
the LMRP connector at its foot) on the lower BOP (height h_B, the wellhead connector at
its foot). At a section a height h below the lower flex joint the bending moment is

    M(h) = k_b theta_b n + H h + f h^2 / 2

as a vector in the plane of the riser's lean (every term "tipping the stack towards" its
direction):

* k_b theta_b: the lower flex joint's moment, its rotational stiffness times the riser's
  angle there, along the riser's lean n = slope / |slope|;
* H = T_e(0) x'(0) + V(0): the horizontal force the riser exerts on the stack at the flex
  joint (the effective tension's horizontal part plus the beam shear -EI w''', as the
  engine's post-processing gives them);
* f: the current's drag per metre of stack, 1/2 rho_w C_d,stack W u|u| (uniform), with u|u|
  read from the riser's own drag per metre over its lowest h_L + h_B metres
  (:func:`stack_drag_per_length`), so the same formula serves a static solve and the live
  twin (whose current is not in the snapshot).

The wellhead moment is M(h_L + h_B), the LMRP connector's M(h_L); each is checked against
its capacity (``stack.wellhead_capacity``, ``stack.lmrp_connector_capacity``). The stack's
own weight is axial on a vertical stack and adds no moment; the wellhead's and
conductor's own flexibility (the stack tilting) is not modelled. Sources and
interpretation: docs/operability.md, "Wellhead and LMRP-connector moments".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..case.schema import Case, Stack
from ..engine.postpro import Snapshot
from ..engine.sections import riser_section

#: Density of the stack's steel for its weight in seawater [kg/m^3] (structural steel).
STACK_STEEL_DENSITY = 7850.0


def riser_drag_at_lower_joint(case: Case) -> float:
    """1/2 rho_w C_d D_h [kg/m^2] of the riser at the lower flex joint, the factor of u|u| in
    the engine's drag per metre there (bare or buoyed joint as the case has it at z = 0)."""
    r = case.riser
    buoyed = r.buoyancy_factor > 0 and r.buoyancy_bottom <= 0.0 < r.buoyancy_top
    d_h = riser_section(case, buoyed=buoyed).hydrodynamic_diameter
    return 0.5 * case.fluids.seawater_density * case.fluids.drag_coefficient * d_h


@dataclass(frozen=True)
class StackReference:
    """What the stack's loads of a snapshot need besides it (one case, one mesh)."""

    #: Node levels of the riser span (a snapshot's ``riser_span``).
    span: slice
    #: Averaging weights [-] over the span's levels of the riser's lowest
    #: ``lmrp_height + bop_height`` metres (sum 1; zero above).
    weights: NDArray
    #: Stack drag per metre over the riser's drag per metre at the joint [-]:
    #: C_d,stack W / (C_d D_h); 0 when the riser has no drag to read the current from.
    drag_ratio: float
    #: The stack's settings.
    stack: Stack


def stack_reference(case: Case, z: NDArray, span: slice) -> StackReference:
    """The :class:`StackReference` of ``case`` at node heights ``z`` [m] whose levels
    ``span`` are the riser's."""
    st = case.stack
    zs = np.asarray(z, float)[span]
    height = max(st.lmrp_height + st.bop_height, float(zs[0]))
    weights = np.zeros(zs.size)
    inside = int(np.searchsorted(zs, zs[0] + height + 1e-9, side="right"))
    if inside >= 2 and zs[inside - 1] > zs[0]:
        dz = np.diff(zs[:inside])
        weights[:inside - 1] += 0.5 * dz
        weights[1:inside] += 0.5 * dz
        weights /= zs[inside - 1] - zs[0]
    else:
        weights[0] = 1.0
    riser = riser_drag_at_lower_joint(case)
    stack = 0.5 * case.fluids.seawater_density * st.drag_coefficient * st.width
    return StackReference(span, weights, stack / riser if riser > 0 else 0.0, st)


def stack_drag_per_length(ref: StackReference, riser_load: NDArray) -> NDArray:
    """Current drag per metre of stack (east, north) [N/m]: 1/2 rho_w C_d,stack W u|u|.

    The engine puts the lower flex joint at the mudline, so the water the stack stands in is
    where the model has the riser's lowest ``lmrp_height + bop_height`` metres: u|u| is the
    mean there of the riser's hydrodynamic load per metre ``riser_load`` [n, 2] [N/m] (the
    span's levels) over its 1/2 rho_w C_d D_h at the joint (:class:`StackReference`).
    """
    return np.dot(ref.weights, riser_load) * ref.drag_ratio


@dataclass(frozen=True)
class StackMoments:
    """Loads of the stack from one riser state (vectors east, north)."""

    #: Lower flex joint moment k_b theta_b along the riser's lean [N m].
    flex_joint: NDArray
    #: Horizontal force of the riser on the stack at the flex joint [N].
    horizontal_force: NDArray
    #: Current drag per metre of stack [N/m].
    drag_per_length: NDArray
    #: Bending moment at the LMRP connector and at the wellhead connector [N m].
    lmrp_connector: NDArray
    wellhead: NDArray
    #: The stack's settings (heights, capacities).
    stack: Stack

    @property
    def wellhead_moment(self) -> float:
        """|M| at the wellhead connector [N m]."""
        return float(math.hypot(*self.wellhead))

    @property
    def lmrp_connector_moment(self) -> float:
        """|M| at the LMRP connector [N m]."""
        return float(math.hypot(*self.lmrp_connector))

    @property
    def wellhead_utilisation(self) -> float:
        """|M| / wellhead capacity [-]."""
        return self.wellhead_moment / self.stack.wellhead_capacity

    @property
    def lmrp_connector_utilisation(self) -> float:
        """|M| / LMRP connector capacity [-]."""
        return self.lmrp_connector_moment / self.stack.lmrp_connector_capacity


def moment_below_joint(flex_joint: NDArray, horizontal_force: NDArray,
                       drag_per_length: NDArray, depth: float) -> NDArray:
    """M(h) = M_fj + H h + f h^2 / 2 [N m] at ``depth`` h [m] below the lower flex joint."""
    return (np.asarray(flex_joint, float) + np.asarray(horizontal_force, float) * depth
            + np.asarray(drag_per_length, float) * (0.5 * depth * depth))


def stack_moments(case: Case, snap: Snapshot, ref: StackReference | None = None
                  ) -> StackMoments:
    """The :class:`StackMoments` of ``snap`` for ``case``'s stack (``ref``: made here when
    not given)."""
    span = snap.riser_span
    if ref is None:
        ref = stack_reference(case, snap.z, span)
    elif ref.span != span:
        raise ValueError("the stack reference was made for another mesh")
    i0 = snap.riser_first
    slope = snap.lower_joint
    s = math.hypot(slope[0], slope[1])
    m_fj = slope * (snap.lower_joint_moment / s) if s > 0 else np.zeros(2)
    riser = snap.riser
    h = riser.effective_tension[i0] * slope + riser.shear[i0]
    f = stack_drag_per_length(ref, snap.riser_load[span])
    st = ref.stack
    lmrp = moment_below_joint(m_fj, h, f, st.lmrp_height)
    wh = moment_below_joint(m_fj, h, f, st.lmrp_height + st.bop_height)
    return StackMoments(m_fj, h, f, lmrp, wh, st)


def stack_submerged_weight(case: Case) -> float:
    """Weight in seawater of the LMRP and lower BOP [N] (steel bodies)."""
    st = case.stack
    return ((st.lmrp_mass + st.bop_mass) * case.gravity
            * (1.0 - case.fluids.seawater_density / STACK_STEEL_DENSITY))


def stack_summary(case: Case, moments: StackMoments, riser_bottom_tension: float
                  ) -> dict[str, float]:
    """Summary entries of the stack's loads (SI units in the key names); the wellhead's axial
    load is the stack's weight in seawater less the riser's bottom effective tension
    ``riser_bottom_tension`` [N] (positive: compression)."""
    st = case.stack
    w = stack_submerged_weight(case)
    return {"lower_flex_joint_moment_Nm": float(math.hypot(*moments.flex_joint)),
            "horizontal_force_N": float(math.hypot(*moments.horizontal_force)),
            "stack_drag_N": float(math.hypot(*moments.drag_per_length))
            * (st.lmrp_height + st.bop_height),
            "wellhead_moment_Nm": moments.wellhead_moment,
            "wellhead_capacity_Nm": st.wellhead_capacity,
            "wellhead_utilisation": moments.wellhead_utilisation,
            "lmrp_connector_moment_Nm": moments.lmrp_connector_moment,
            "lmrp_connector_capacity_Nm": st.lmrp_connector_capacity,
            "lmrp_connector_utilisation": moments.lmrp_connector_utilisation,
            "stack_submerged_weight_N": w,
            "wellhead_axial_load_N": w - float(riser_bottom_tension)}
