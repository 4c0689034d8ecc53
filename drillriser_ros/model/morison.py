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
    speed = np.sqrt(w[:, 0] ** 2 + w[:, 1] ** 2)
    f = (coef * speed)[:, None] * w
    safe = np.where(speed > 0, speed, 1.0)
    jac = (coef * speed)[:, None, None] * np.eye(2)[None] + \
        (coef / safe)[:, None, None] * w[:, :, None] * w[:, None, :]
    return f, jac


def inertia_force(coef: NDArray, acc: NDArray) -> NDArray:
    """Froude-Krylov + added-mass force rho C_m A l a_w [n, 2]; ``coef`` = rho C_m A l [kg]."""
    return coef[:, None] * acc
