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
    #: Tributary length per node [m].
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
    """Constants of the load model for ``case`` on ``structure``."""
    fl = case.fluids
    d_h = case.riser.hydrodynamic_diameter or case.riser.outer_diameter
    trib = structure.tributary
    drag = 0.5 * fl.seawater_density * fl.drag_coefficient * d_h * trib
    inertia = fl.seawater_density * fl.inertia_coefficient * math.pi / 4 * d_h**2 * trib
    units = None
    if structure.pipes == 2:
        ds = case.drillstring
        units = ContactUnits(stiffness=case.contact.stiffness * trib, gap=annulus_gap(case),
                             friction=case.contact.friction,
                             slip_velocity=case.contact.slip_velocity,
                             surface_speed=2 * math.pi * ds.rpm / 60 * ds.outer_diameter / 2,
                             smoothing=case.contact.smoothing)
    return ForceModel(drag, inertia, units, structure.translational(), trib)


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
    load /= model.tributary[:, None]
    return Forces(f, jd, jv, res, load)
