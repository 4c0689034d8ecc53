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
    #: Half-width s of the rounding of the contact switch [m] (0: a sharp switch).
    smoothing: float = 0.0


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
    """Forces of every unit for relative displacement d [n, 2] and velocity d_dot [n, 2].

    Evaluated on all units at once (most are closed when the drillstring leans on the wall);
    open units get exactly zero force and tangent through the mask.
    """
    n_units = d.shape[0]
    jd = np.empty((n_units, 2, 2))
    jv = np.empty((n_units, 2, 2))
    dx, dy = d[:, 0], d[:, 1]
    delta = np.sqrt(dx * dx + dy * dy)
    sm = units.smoothing
    active = delta > units.gap - sm if sm > 0 else delta >= units.gap
    if not active.any():
        return ContactResult(np.zeros((n_units, 2)), np.zeros(n_units), active,
                             np.zeros((n_units, 2, 2)), np.zeros((n_units, 2, 2)))
    kk = np.where(active, units.stiffness, 0.0)
    dl = np.where(delta > 0, delta, 1.0)
    nx = dx / dl
    ny = dy / dl
    pen = delta - units.gap
    if sm > 0:
        q = np.clip(pen + sm, 0.0, None)
        ramp = pen < sm
        nf = np.where(ramp, kk * q * q / (4 * sm), kk * pen)
        k = np.where(ramp, kk * q / (2 * sm), kk)  # dN/d delta
    else:
        nf = kk * pen
        k = kk
    ddx = d_dot[:, 0]
    ddy = d_dot[:, 1]
    # t = (-ny, nx); v_s = -t . d_dot - omega R
    vs = ny * ddx - nx * ddy - units.surface_speed
    phi, dphi = friction_shape(vs, units.slip_velocity)
    mu = units.friction
    fr = mu * nf * phi
    force = np.empty((n_units, 2))
    force[:, 0] = nf * nx + fr * ny
    force[:, 1] = nf * ny - fr * nx
    # A = c1 nn + c2 tt - mu c3 tn + mu c5 nt  (see module docstring for the symbols)
    c1 = k
    c2 = nf / dl - mu * nf * dphi * (ddx * nx + ddy * ny) / dl
    c3 = mu * phi * k
    c5 = mu * nf * phi / dl
    nxx, nyy, nxy = nx * nx, ny * ny, nx * ny
    # nn = [[nxx, nxy], [nxy, nyy]]; tt = [[nyy, -nxy], [-nxy, nxx]]
    # tn = t n^T = [[-nxy, -nyy], [nxx, nxy]]; nt = tn^T
    jd[:, 0, 0] = c1 * nxx + c2 * nyy + (c3 - c5) * nxy
    jd[:, 0, 1] = (c1 - c2) * nxy + c3 * nyy + c5 * nxx
    jd[:, 1, 0] = (c1 - c2) * nxy - c3 * nxx - c5 * nyy
    jd[:, 1, 1] = c1 * nyy + c2 * nxx - (c3 - c5) * nxy
    b = mu * nf * dphi
    jv[:, 0, 0] = b * nyy
    jv[:, 0, 1] = -b * nxy
    jv[:, 1, 0] = -b * nxy
    jv[:, 1, 1] = b * nxx
    return ContactResult(force, nf, active, jd, jv)
