"""Riser-drillstring spring-friction contact units across the annulus gap (Eqs. 6-7).

At each node level, with d = u_riser - u_drillstring (horizontal, [m]) and delta = |d|:
the gap closes when delta >= G; the wall then pushes the drillstring with the normal force
N n, n = d / delta, and a regularised Coulomb friction force -mu N phi(v_s) t tangential to
the wall (t = e_z x n), opposing the sliding velocity v_s = -t . d_dot - omega R_ds of the
drillstring surface on the riser wall (omega: rotary speed). The riser receives the opposite
force. phi(v) = v / sqrt(v^2 + v_eps^2).

The normal force is a spring with a rounded switch plus a dashpot on the closing speed
(Kelvin-Voigt contact, docs/model.md "Contact damping"):

    N = N_s(delta) + c s(delta) (n . d_dot),   N >= 0,

with N_s = K (delta - G) beyond the rounding and K q^2 / (4 s_w) inside it (q = delta - G +
s_w), and s(delta) = dN_s/d delta / K the same switch for the damper, so both start smoothly
from zero at first touch. A unit whose damper would pull (separating faster than the spring
relaxes) carries no force.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray


@dataclass(frozen=True)
class ContactUnits:
    """Constant data of the contact units, one per node level."""

    #: Lumped normal stiffness per node K * tributary length [N/m].
    stiffness: NDArray
    #: Radial gap G [m], one value or one per node level.
    gap: float | NDArray
    #: Friction coefficient [-].
    friction: float
    #: Regularisation velocity [m/s].
    slip_velocity: float
    #: Drillstring surface speed omega R from rotation [m/s] (positive counter-clockwise).
    surface_speed: float
    #: Half-width s of the rounding of the contact switch [m] (0: a sharp switch).
    smoothing: float = 0.0
    #: Lumped normal damping per node [N s/m] (0: none), one value or one per node level.
    damping: float | NDArray = 0.0

    def arrays(self) -> tuple[NDArray, NDArray, NDArray]:
        """(stiffness, gap, damping) as float arrays of one value per unit, for the kernel.

        Always fresh, writable, contiguous copies: a read-only view (what broadcasting an
        array of the right length gives) is another type to numba, and every kernel that
        takes it would be compiled a second time (a 20 s stall of the first step of a case
        whose arrays happen to differ)."""
        n = np.asarray(self.stiffness).size
        k = np.array(np.broadcast_to(np.asarray(self.stiffness, float), (n,)))
        g = np.array(np.broadcast_to(np.asarray(self.gap, float), (n,)))
        c = np.array(np.broadcast_to(np.asarray(self.damping, float), (n,)))
        return k, g, c


@dataclass(frozen=True)
class ContactResult:
    """Contact forces on the drillstring (the riser gets the negative) and their tangents."""

    #: Force on the drillstring [n, 2] [N].
    force: NDArray
    #: Normal force magnitude N [n] [N].
    normal: NDArray
    #: Which units are closed (carry a force) [n].
    active: NDArray
    #: d force / d d  [n, 2, 2] with d = u_riser - u_ds (None in a time step's result).
    d_disp: NDArray | None
    #: d force / d d_dot [n, 2, 2] (None in a time step's result).
    d_vel: NDArray | None


def critical_damping(stiffness: NDArray, mass: NDArray) -> NDArray:
    """Critical damping 2 sqrt(K m) [N s/m] of a unit of stiffness K [N/m] and mass m [kg]."""
    return 2.0 * np.sqrt(np.asarray(stiffness, float) * np.asarray(mass, float))


def linear_restitution(zeta: float) -> float:
    """Coefficient of restitution exp(-pi zeta / sqrt(1 - zeta^2)) of an impact on a linear
    spring-dashpot that lets go when its spring is back at zero (no no-tension clamp)."""
    if not 0.0 <= zeta < 1.0:
        raise ValueError(f"damping ratio must lie in [0, 1), got {zeta!r}")
    return math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta * zeta))


@njit(cache=True, nogil=True)
def contact_kernel(k: NDArray, gap: NDArray, c: NDArray, mu: float, v_eps: float,
                   surface_speed: float, sm: float, d: NDArray, d_dot: NDArray,
                   force: NDArray, normal: NDArray, active: NDArray, jd: NDArray,
                   jv: NDArray) -> int:
    """Forces and tangents of every unit (see the module docstring); returns the closed count.

    Inputs: per-unit stiffness ``k`` [N/m], ``gap`` [m], damping ``c`` [N s/m]; ``d``,
    ``d_dot`` [n, 2]. Outputs (overwritten): ``force`` [n, 2], ``normal`` [n], ``active`` [n],
    ``jd`` = dF/dd and ``jv`` = dF/dd_dot [n, 2, 2].
    """
    n_units = d.shape[0]
    v2 = v_eps * v_eps
    closed = 0
    for i in range(n_units):
        dx = d[i, 0]
        dy = d[i, 1]
        delta = math.sqrt(dx * dx + dy * dy)
        g = gap[i]
        on = delta > g - sm if sm > 0.0 else delta >= g
        nf = 0.0
        if on:
            dl = delta if delta > 0.0 else 1.0
            nx = dx / dl
            ny = dy / dl
            tx = -ny
            ty = nx
            pen = delta - g
            kk = k[i]
            if sm > 0.0 and pen < sm:
                q = pen + sm
                if q < 0.0:
                    q = 0.0
                ns = kk * q * q / (4.0 * sm)
                ks = kk * q / (2.0 * sm)
                sw = q / (2.0 * sm)
                dsw = 1.0 / (2.0 * sm)
            else:
                ns = kk * pen
                ks = kk
                sw = 1.0
                dsw = 0.0
            ddx = d_dot[i, 0]
            ddy = d_dot[i, 1]
            pd = nx * ddx + ny * ddy  # closing speed
            td = tx * ddx + ty * ddy
            cc = c[i]
            nf = ns + cc * sw * pd
            if nf <= 0.0:
                on = False
        if not on:
            force[i, 0] = 0.0
            force[i, 1] = 0.0
            normal[i] = 0.0
            active[i] = False
            for a in range(2):
                for b in range(2):
                    jd[i, a, b] = 0.0
                    jv[i, a, b] = 0.0
            continue
        closed += 1
        vs = -td - surface_speed
        r = math.sqrt(vs * vs + v2)
        phi = vs / r
        dphi = v2 / (r * r * r)
        # dN/dd = gn n + gt t ; dN/dd_dot = hn n
        gn = ks + cc * dsw * pd
        gt = cc * sw * td / dl
        hn = cc * sw
        # F = N n - mu N phi t
        fx = nf * nx - mu * nf * phi * tx
        fy = nf * ny - mu * nf * phi * ty
        force[i, 0] = fx
        force[i, 1] = fy
        normal[i] = nf
        active[i] = True
        # a = n - mu phi t (direction of dN contributions)
        ax = nx - mu * phi * tx
        ay = ny - mu * phi * ty
        # dF/dd = a (gn n + gt t)^T + (N/dl) t t^T - mu N dphi (pd/dl) t t^T
        #         + mu N phi / dl n t^T
        ctt = nf / dl - mu * nf * dphi * pd / dl
        cnt = mu * nf * phi / dl
        gx = gn * nx + gt * tx
        gy = gn * ny + gt * ty
        jd[i, 0, 0] = ax * gx + ctt * tx * tx + cnt * nx * tx
        jd[i, 0, 1] = ax * gy + ctt * tx * ty + cnt * nx * ty
        jd[i, 1, 0] = ay * gx + ctt * ty * tx + cnt * ny * tx
        jd[i, 1, 1] = ay * gy + ctt * ty * ty + cnt * ny * ty
        # dF/dd_dot = hn a n^T + mu N dphi t t^T
        b = mu * nf * dphi
        jv[i, 0, 0] = hn * ax * nx + b * tx * tx
        jv[i, 0, 1] = hn * ax * ny + b * tx * ty
        jv[i, 1, 0] = hn * ay * nx + b * ty * tx
        jv[i, 1, 1] = hn * ay * ny + b * ty * ty
    return closed


def contact_forces(units: ContactUnits, d: NDArray, d_dot: NDArray) -> ContactResult:
    """Forces of every unit for relative displacement d [n, 2] and velocity d_dot [n, 2].

    A thin allocating wrapper of :func:`contact_kernel` for callers outside the stepper.
    """
    n_units = d.shape[0]
    k, g, c = units.arrays()
    force = np.empty((n_units, 2))
    normal = np.empty(n_units)
    active = np.empty(n_units, dtype=np.bool_)
    jd = np.empty((n_units, 2, 2))
    jv = np.empty((n_units, 2, 2))
    contact_kernel(k, g, c, float(units.friction), float(units.slip_velocity),
                   float(units.surface_speed), float(units.smoothing),
                   np.ascontiguousarray(d, float), np.ascontiguousarray(d_dot, float),
                   force, normal, active, jd, jv)
    return ContactResult(force, normal, active, jd, jv)
