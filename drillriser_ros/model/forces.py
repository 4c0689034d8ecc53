"""The state-dependent force vector (Morison drag and inertia, contact) and its tangents."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .assembly import Structure
from .config import Case
from .contact import ContactResult, ContactUnits, contact_forces
from .morison import drag_force, inertia_force
from .sections import annulus_gap


@dataclass(frozen=True)
class ForceModel:
    """Per-node constants of the nonlinear loads."""

    #: 1/2 rho C_d D_h x tributary length per riser node [kg/m].
    drag_coef: NDArray
    #: rho C_m A_h x tributary length per riser node [kg].
    inertia_coef: NDArray
    #: Contact units (None for the riser alone).
    contact: ContactUnits | None
    #: Translational dof indices per node [n, 2 or 4].
    translational: NDArray
    #: Length per node the riser load is divided by to report it per metre [m] (the riser's
    #: tributary length; at the housing nodes beyond the span, the node's tributary length).
    tributary: NDArray


@dataclass
class Forces:
    """Force vector f [ndof] and translational tangent blocks df/du, df/dv [n, m, m]."""

    vector: NDArray
    d_disp: NDArray
    d_vel: NDArray
    contact: ContactResult | None
    #: Distributed hydrodynamic load on the riser [n, 2] [N/m].
    riser_load: NDArray


def force_model(case: Case, structure: Structure) -> ForceModel:
    """Constants of the load model for ``case`` on ``structure``.

    Per node: drag 1/2 rho C_d D_h and inertia rho C_m pi/4 D_h^2 times the riser's
    tributary length (zero at the housing nodes beyond the riser span), with D_h the bare
    or buoyed hydrodynamic diameter weighted by the buoyed fraction of the tributary length
    (D_h^2 weighted for inertia); contact stiffness K x tributary length and the radial gap
    of the bore at that level (``ContactUnits.gap``, an array [n] in metres).
    """
    fl = case.fluids
    trib = structure.tributary
    r_trib = structure.riser_tributary
    f = structure.buoyed if structure.buoyed is not None else np.zeros(structure.nodes)
    d_bare = structure.riser.hydrodynamic_diameter or \
        (case.riser.hydrodynamic_diameter or case.riser.outer_diameter)
    d_buoy = structure.riser_buoyed.hydrodynamic_diameter or d_bare
    d_h = (1.0 - f) * d_bare + f * d_buoy
    d_h2 = (1.0 - f) * d_bare**2 + f * d_buoy**2
    drag = 0.5 * fl.seawater_density * fl.drag_coefficient * d_h * r_trib
    inertia = fl.seawater_density * fl.inertia_coefficient * math.pi / 4 * d_h2 * r_trib
    units = None
    if structure.pipes == 2:
        ds = case.drillstring
        gap = structure.contact_gap if structure.contact_gap is not None else \
            np.full(structure.nodes, annulus_gap(case))
        units = ContactUnits(stiffness=case.contact.stiffness * trib, gap=gap,
                             friction=case.contact.friction,
                             slip_velocity=case.contact.slip_velocity,
                             surface_speed=2 * math.pi * ds.rpm / 60 * ds.outer_diameter / 2,
                             smoothing=case.contact.smoothing)
    # the riser load is reported per metre of riser (housing nodes: per metre of tributary)
    per_metre = np.where(r_trib > 0, r_trib, trib)
    return ForceModel(drag, inertia, units, structure.translational(), per_metre)


def evaluate(model: ForceModel, u: NDArray, v: NDArray, flow_vel: NDArray, flow_acc: NDArray,
             ndof: int) -> Forces:
    """Forces at displacement u and velocity v for flow velocity/acceleration [n, 2] at nodes."""
    tr = model.translational
    n, m = tr.shape
    f = np.zeros(ndof)
    jd = np.zeros((n, m, m))
    jv = np.zeros((n, m, m))
    rx, ry = tr[:, 0], tr[:, 1]
    w = flow_vel.copy()
    w[:, 0] -= v[rx]
    w[:, 1] -= v[ry]
    fd, dfdw = drag_force(model.drag_coef, w)
    load = fd + inertia_force(model.inertia_coef, flow_acc)
    jv[:, 0:2, 0:2] = -dfdw
    f[rx] = load[:, 0]
    f[ry] = load[:, 1]
    res = None
    if model.contact is not None:
        dx, dy = tr[:, 2], tr[:, 3]
        d = np.column_stack([u[rx] - u[dx], u[ry] - u[dy]])
        dd = np.column_stack([v[rx] - v[dx], v[ry] - v[dy]])
        res = contact_forces(model.contact, d, dd)
        fc = res.force
        f[rx] -= fc[:, 0]
        f[ry] -= fc[:, 1]
        f[dx] = fc[:, 0]
        f[dy] = fc[:, 1]
        a, b = res.d_disp, res.d_vel
        # f_ds = F(d), f_riser = -F(d), d = u_riser - u_ds
        jd[:, 0:2, 0:2] = -a
        jd[:, 0:2, 2:4] = a
        jd[:, 2:4, 0:2] = a
        jd[:, 2:4, 2:4] = -a
        jv[:, 0:2, 0:2] -= b
        jv[:, 0:2, 2:4] = b
        jv[:, 2:4, 0:2] = b
        jv[:, 2:4, 2:4] = -b
    load /= model.tributary[:, None]  # riser load per metre (zero at the housing nodes)
    return Forces(f, jd, jv, res, load)
