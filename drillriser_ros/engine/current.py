"""Current velocity profile: the paper's Eqs. 1-2, or a measured table.

Eq. 1 as used here (depth below surface s = L - z):
u_c(z) = K_w U_w (H_c - s)/H_c [for s <= H_c, along the wind] + v_t (z/L)^(1/7) [along the
current direction], with the Ekman friction depth H_c = 7.6 U_w / sqrt(sin phi) (Eq. 2).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray


def friction_depth(wind_speed: float, latitude_deg: float) -> float:
    """Ekman friction depth H_c = 7.6 U_w / sqrt(sin phi) [m] (Eq. 2)."""
    return 7.6 * wind_speed / math.sqrt(math.sin(math.radians(latitude_deg)))


def law_profile(z: NDArray, depth: float, tidal_velocity: tuple[float, float],
                wind_velocity: tuple[float, float], wind_factor: float, latitude_deg: float
                ) -> NDArray:
    """Current velocity [n, 2] (east, north) [m/s] at heights z [m] above the mudline.

    ``tidal_velocity`` is the surface velocity of the power-law part v_t; ``wind_velocity``
    the wind at 10 m, whose drift current K_w U_w decays linearly over the friction depth.
    """
    z = np.clip(np.asarray(z, float), 0.0, depth)
    out = np.zeros((z.size, 2))
    out += np.outer((z / depth) ** (1.0 / 7.0), tidal_velocity)
    wind_speed = math.hypot(*wind_velocity)
    if wind_speed > 0 and wind_factor > 0:
        h_c = friction_depth(wind_speed, latitude_deg)
        s = depth - z
        shape = np.clip((h_c - s) / h_c, 0.0, None)
        out += np.outer(wind_factor * shape, wind_velocity)
    return out


def table_profile(z: NDArray, depth: float, table: NDArray) -> NDArray:
    """Current velocity [n, 2] from rows (depth below surface [m], east, north [m/s]).

    Linear interpolation in depth; held constant above the shallowest and below the deepest row.
    """
    table = np.asarray(table, float)
    if table.ndim != 2 or table.shape[1] != 3 or table.shape[0] < 1:
        raise ValueError("a current profile needs rows (depth_m, east_m_s, north_m_s)")
    order = np.argsort(table[:, 0])
    d, e, n = table[order].T
    s = depth - np.asarray(z, float)
    return np.column_stack([np.interp(s, d, e), np.interp(s, d, n)])
