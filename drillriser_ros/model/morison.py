"""Morison loads on the riser with the relative-velocity drag (Eq. 5).

Per unit length: f = 1/2 rho C_d D |w| w + rho C_m A a_w, with w = u_flow - v (structure
velocity) in the horizontal plane; the added mass rho (C_m - 1) A sits in the mass matrix.
Loads are lumped to nodes with their tributary lengths.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def drag_force(coef: NDArray, w: NDArray) -> tuple[NDArray, NDArray]:
    """Drag force [n, 2] and its derivative d f / d w [n, 2, 2] for relative velocity w [n, 2].

    ``coef`` [n] is 1/2 rho C_d D times the tributary length [kg/m]; f = coef |w| w and
    d f / d w = coef (|w| I + w w^T / |w|) (zero where w = 0).
    """
    wx, wy = w[:, 0], w[:, 1]
    speed = np.sqrt(wx * wx + wy * wy)
    cs = coef * speed
    f = np.empty_like(w)
    f[:, 0] = cs * wx
    f[:, 1] = cs * wy
    c = coef / np.where(speed > 0, speed, 1.0)
    jac = np.empty((w.shape[0], 2, 2))
    jac[:, 0, 0] = cs + c * wx * wx
    jac[:, 1, 1] = cs + c * wy * wy
    jac[:, 0, 1] = jac[:, 1, 0] = c * wx * wy
    return f, jac


def inertia_force(coef: NDArray, acc: NDArray) -> NDArray:
    """Froude-Krylov + added-mass force rho C_m A l a_w [n, 2]; ``coef`` = rho C_m A l [kg]."""
    return coef[:, None] * acc
