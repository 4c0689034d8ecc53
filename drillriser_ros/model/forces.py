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
                             surface_speed=2 * math.pi * ds.rpm / 60 * ds.outer_diameter / 2)
    return ForceModel(drag, inertia, units, structure.translational(), trib)


def evaluate(model: ForceModel, u: NDArray, v: NDArray, flow_vel: NDArray, flow_acc: NDArray,
             ndof: int) -> Forces:
    """Forces at displacement u and velocity v for flow velocity/acceleration [n, 2] at nodes."""
    tr = model.translational
    m = tr.shape[1]
    n = tr.shape[0]
    ut = u[tr]
    vt = v[tr]
    f = np.zeros(ndof)
    jd = np.zeros((n, m, m))
    jv = np.zeros((n, m, m))
    w = flow_vel - vt[:, 0:2]
    fd, dfdw = drag_force(model.drag_coef, w)
    fi = inertia_force(model.inertia_coef, flow_acc)
    f_r = fd + fi
    jv[:, 0:2, 0:2] -= dfdw
    res = None
    if model.contact is not None:
        d = ut[:, 0:2] - ut[:, 2:4]
        dd = vt[:, 0:2] - vt[:, 2:4]
        res = contact_forces(model.contact, d, dd)
        f_r = f_r - res.force
        f_ds = res.force
        f[tr[:, 2]] = f_ds[:, 0]
        f[tr[:, 3]] = f_ds[:, 1]
        a, b = res.d_disp, res.d_vel
        # f_ds = F(d), f_r = -F(d), d = u_r - u_ds
        jd[:, 0:2, 0:2] -= a
        jd[:, 0:2, 2:4] += a
        jd[:, 2:4, 0:2] += a
        jd[:, 2:4, 2:4] -= a
        jv[:, 0:2, 0:2] -= b
        jv[:, 0:2, 2:4] += b
        jv[:, 2:4, 0:2] += b
        jv[:, 2:4, 2:4] -= b
    f[tr[:, 0]] = f_r[:, 0]
    f[tr[:, 1]] = f_r[:, 1]
    load = (fd + fi) / model.tributary[:, None]
    return Forces(f, jd, jv, res, load)
