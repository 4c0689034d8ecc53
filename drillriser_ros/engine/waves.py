"""Linear (Airy) regular waves with the finite-depth dispersion relation (Eqs. 3-4).

Heights z [m] are measured up from the seabed (mudline); the free surface is at z = d.
The wave height H is crest to trough; the orbital velocity amplitude at the surface in deep
water is pi H / T, which is the paper's Eq. 3 with h_w read as the wave height.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray


def wave_number(period: float, depth: float, gravity: float = 9.81) -> float:
    """Wave number k [rad/m] solving omega^2 = g k tanh(k d) (Newton, to machine precision)."""
    if period <= 0 or depth <= 0:
        raise ValueError(f"wave period {period!r} s and depth {depth!r} m must be positive")
    omega = 2 * math.pi / period
    k0 = omega**2 / gravity  # deep-water value
    # shallow-water start when kd is small; Newton on F(k) = g k tanh(kd) - omega^2
    k = max(k0, omega / math.sqrt(gravity * depth))
    for _ in range(50):
        th = math.tanh(k * depth)
        f = gravity * k * th - omega**2
        df = gravity * th + gravity * k * depth * (1 - th**2)
        dk = f / df
        k -= dk
        if abs(dk) < 1e-15 * k:
            break
    return k


def depth_attenuation(k: float, z: NDArray, depth: float) -> NDArray:
    """cosh(k z) / sinh(k d) evaluated without overflow, for 0 <= z <= d."""
    z = np.clip(np.asarray(z, float), 0.0, depth)
    return (np.exp(k * (z - depth)) + np.exp(-k * (z + depth))) / (1 - np.exp(-2 * k * depth))


@njit(cache=True, nogil=True)
def ramp(t: float, duration: float) -> float:
    """Cosine ramp from 0 at t = 0 to 1 at t = duration [-] (compiled: the time stepper's
    substep loop calls it too)."""
    if duration <= 0 or t >= duration:
        return 1.0
    if t <= 0:
        return 0.0
    return 0.5 * (1 - math.cos(math.pi * t / duration))
