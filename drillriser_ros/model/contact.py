"""Riser-drillstring spring-friction contact units across the annulus gap (Eqs. 6-7).

At each node level, with d = u_riser - u_drillstring (horizontal, [m]) and delta = |d|:
the gap closes when delta >= G; the wall then pushes the drillstring with the normal force
N n, N = K_node (delta - G), n = d / delta, and a regularised Coulomb friction force
-mu N phi(v_s) t tangential to the wall (t = e_z x n), opposing the sliding velocity
v_s = t . (v_ds - v_riser) - omega R_ds of the drillstring surface on the riser wall
(omega: rotary speed). The riser receives the opposite force. phi(v) = v / sqrt(v^2 + v_eps^2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class ContactUnits:
    """Constant data of the contact units, one per node level."""

    #: Lumped normal stiffness per node K * tributary length [N/m].
    stiffness: NDArray
    #: Radial gap G [m].
    gap: float
    #: Friction coefficient [-].
    friction: float
    #: Regularisation velocity [m/s].
    slip_velocity: float
    #: Drillstring surface speed omega R from rotation [m/s] (positive counter-clockwise).
    surface_speed: float


@dataclass(frozen=True)
class ContactResult:
    """Contact forces on the drillstring (the riser gets the negative) and their tangents."""

    #: Force on the drillstring [n, 2] [N].
    force: NDArray
    #: Normal force magnitude N [n] [N].
    normal: NDArray
    #: Which units are closed [n].
    active: NDArray
    #: d force / d d  [n, 2, 2] with d = u_riser - u_ds.
    d_disp: NDArray
    #: d force / d d_dot [n, 2, 2].
    d_vel: NDArray


def friction_shape(v: NDArray, v_eps: float) -> tuple[NDArray, NDArray]:
    """phi(v) = v / sqrt(v^2 + v_eps^2) and its derivative."""
    r = np.sqrt(v * v + v_eps * v_eps)
    return v / r, v_eps * v_eps / r**3


def contact_forces(units: ContactUnits, d: NDArray, d_dot: NDArray) -> ContactResult:
    """Forces of every unit for relative displacement d [n, 2] and velocity d_dot [n, 2]."""
    n_units = d.shape[0]
    force = np.zeros((n_units, 2))
    normal = np.zeros(n_units)
    jd = np.zeros((n_units, 2, 2))
    jv = np.zeros((n_units, 2, 2))
    delta = np.sqrt(d[:, 0] ** 2 + d[:, 1] ** 2)
    active = delta >= units.gap
    if not np.any(active):
        return ContactResult(force, normal, active, jd, jv)
    idx = np.nonzero(active)[0]
    k = units.stiffness[idx]
    dl = delta[idx]
    nv = d[idx] / dl[:, None]
    tv = np.column_stack([-nv[:, 1], nv[:, 0]])
    nf = k * (dl - units.gap)
    dd = d_dot[idx]
    vs = -(tv[:, 0] * dd[:, 0] + tv[:, 1] * dd[:, 1]) - units.surface_speed
    phi, dphi = friction_shape(vs, units.slip_velocity)
    mu = units.friction
    f = nf[:, None] * nv - (mu * nf * phi)[:, None] * tv
    nn = nv[:, :, None] * nv[:, None, :]
    tt = tv[:, :, None] * tv[:, None, :]
    tn = tv[:, :, None] * nv[:, None, :]
    nt = nv[:, :, None] * tv[:, None, :]
    d_dot_n = dd[:, 0] * nv[:, 0] + dd[:, 1] * nv[:, 1]
    a = (k[:, None, None] * nn + (nf / dl)[:, None, None] * tt
         - mu * ((phi * k)[:, None, None] * tn
                 + (nf * dphi * d_dot_n / dl)[:, None, None] * tt
                 - (nf * phi / dl)[:, None, None] * nt))
    b = (mu * nf * dphi)[:, None, None] * tt
    force[idx] = f
    normal[idx] = nf
    jd[idx] = a
    jv[idx] = b
    return ContactResult(force, normal, active, jd, jv)
