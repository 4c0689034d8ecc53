"""Morison loads on the riser with the relative-velocity drag (Eq. 5).

Per unit length: f = 1/2 rho C_d D |w| w + rho C_m A a_w, with w = u_flow - v (structure
velocity) in the horizontal plane; the added mass rho (C_m - 1) A sits in the mass matrix.
Loads are lumped to nodes with their tributary lengths.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray


@njit(cache=True, nogil=True, inline="always")
def drag_at(coef: float, wx: float, wy: float) -> tuple[float, float, float, float, float]:
    """Drag (fx, fy) and d f / d w (j00, j01 = j10, j11) of f = coef |w| w at one node."""
    speed = math.sqrt(wx * wx + wy * wy)
    cs = coef * speed
    c = coef / speed if speed > 0.0 else 0.0
    return cs * wx, cs * wy, cs + c * wx * wx, c * wx * wy, cs + c * wy * wy


@njit(cache=True, nogil=True)
def drag_kernel(coef: NDArray, w: NDArray, f: NDArray, jac: NDArray) -> None:
    """Fill drag f [n, 2] and d f / d w [n, 2, 2] for relative velocities w [n, 2]."""
    for i in range(w.shape[0]):
        fx, fy, j00, j01, j11 = drag_at(coef[i], w[i, 0], w[i, 1])
        f[i, 0] = fx
        f[i, 1] = fy
        jac[i, 0, 0] = j00
        jac[i, 0, 1] = j01
        jac[i, 1, 0] = j01
        jac[i, 1, 1] = j11


def drag_force(coef: NDArray, w: NDArray) -> tuple[NDArray, NDArray]:
    """Drag force [n, 2] and its derivative d f / d w [n, 2, 2] for relative velocity w [n, 2].

    ``coef`` [n] is 1/2 rho C_d D times the tributary length [kg/m]; f = coef |w| w and
    d f / d w = coef (|w| I + w w^T / |w|) (zero where w = 0). An allocating wrapper of
    :func:`drag_kernel`.
    """
    w = np.ascontiguousarray(w, float)
    f = np.empty_like(w)
    jac = np.empty((w.shape[0], 2, 2))
    drag_kernel(np.ascontiguousarray(coef, float), w, f, jac)
    return f, jac
