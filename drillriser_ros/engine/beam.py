"""Hermite-cubic Euler-Bernoulli beam elements in one bending plane, vectorised over elements.

Local degrees of freedom of an element of length h: ``[w1, w1', w2, w2']`` (lateral
displacement [m] and slope dw/dz [-] at both ends). Shape functions on xi = (z - z1)/h in
[0, 1]; the tension term integrates the effective tension T(z) with 3-point Gauss quadrature,
exact for a tension that is linear over the element (or piecewise, to quadrature accuracy).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

GAUSS3_XI = np.array([0.5 - np.sqrt(15) / 10, 0.5, 0.5 + np.sqrt(15) / 10])
GAUSS3_W = np.array([5.0, 8.0, 5.0]) / 18.0


def shape(xi: NDArray, h: NDArray | float) -> NDArray:
    """Hermite shape functions N [..., 4] at xi (broadcast against h)."""
    xi = np.asarray(xi, dtype=float)
    h = np.broadcast_to(h, xi.shape)
    return np.stack([1 - 3 * xi**2 + 2 * xi**3, h * (xi - 2 * xi**2 + xi**3),
                     3 * xi**2 - 2 * xi**3, h * (-(xi**2) + xi**3)], axis=-1)


def shape_dz(xi: NDArray, h: NDArray | float) -> NDArray:
    """dN/dz [..., 4] at xi."""
    xi = np.asarray(xi, dtype=float)
    h = np.broadcast_to(h, xi.shape)
    return np.stack([(-6 * xi + 6 * xi**2) / h, 1 - 4 * xi + 3 * xi**2,
                     (6 * xi - 6 * xi**2) / h, -2 * xi + 3 * xi**2], axis=-1)


def shape_dz2(xi: NDArray, h: NDArray | float) -> NDArray:
    """d2N/dz2 [..., 4] at xi."""
    xi = np.asarray(xi, dtype=float)
    h = np.broadcast_to(h, xi.shape)
    return np.stack([(-6 + 12 * xi) / h**2, (-4 + 6 * xi) / h,
                     (6 - 12 * xi) / h**2, (-2 + 6 * xi) / h], axis=-1)


def shape_dz3(h: NDArray | float) -> NDArray:
    """d3N/dz3 [..., 4] (constant over the element)."""
    h = np.asarray(h, dtype=float)
    return np.stack([12 / h**3, 6 / h**2, -12 / h**3, 6 / h**2], axis=-1)


def bending_stiffness(ei: NDArray, h: NDArray) -> NDArray:
    """Element bending stiffness matrices [n_el, 4, 4] for EI [N m^2] and length h [m]."""
    ei = np.asarray(ei, float)[:, None, None]
    h = np.asarray(h, float)[:, None, None]
    one = np.ones_like(h)
    k = np.block([[12 * one, 6 * h, -12 * one, 6 * h],
                  [6 * h, 4 * h**2, -6 * h, 2 * h**2],
                  [-12 * one, -6 * h, 12 * one, -6 * h],
                  [6 * h, 2 * h**2, -6 * h, 4 * h**2]])
    return ei / h**3 * k


def geometric_stiffness(z1: NDArray, h: NDArray, tension: Callable[[NDArray], NDArray]
                        ) -> NDArray:
    """Element geometric stiffness int T(z) N'^T N' dz [n_el, 4, 4].

    ``tension(z)`` gives the effective tension [N] (positive in tension) at heights z [m].
    """
    z1 = np.asarray(z1, float)
    h = np.asarray(h, float)
    kg = np.zeros((z1.size, 4, 4))
    for xi, w in zip(GAUSS3_XI, GAUSS3_W, strict=True):
        b = shape_dz(np.full(z1.shape, xi), h)  # [n_el, 4]
        t = tension(z1 + xi * h)
        kg += (w * h * t)[:, None, None] * b[:, :, None] * b[:, None, :]
    return kg


def consistent_mass(m: NDArray, h: NDArray) -> NDArray:
    """Element consistent mass matrices [n_el, 4, 4] for mass per length m [kg/m]."""
    m = np.asarray(m, float)[:, None, None]
    h = np.asarray(h, float)[:, None, None]
    one = np.ones_like(h)
    mm = np.block([[156 * one, 22 * h, 54 * one, -13 * h],
                   [22 * h, 4 * h**2, 13 * h, -3 * h**2],
                   [54 * one, 13 * h, 156 * one, -22 * h],
                   [-13 * h, -3 * h**2, -22 * h, 4 * h**2]])
    return m * h / 420.0 * mm
