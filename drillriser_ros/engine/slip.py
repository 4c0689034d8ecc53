"""Slip speed of the drillstring against the riser wall at every contact node (compiled).

The speed at which the rotating drillstring's surface slides over the riser's bore: the
tangential relative velocity of the two pipes plus the surface speed of the rotation; the
wear-energy check of :mod:`drillriser_ros.monitors.safety` integrates it with the contact
force (:func:`drillriser_ros.assessments.limits.wear_energy_increment`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray


def twin_slip_speeds(twin: Any) -> NDArray | None:
    """Sliding speed of the drillstring on the riser wall per node of a twin [m/s].

    ``twin`` is a :class:`drillriser_ros.engine.twin.Twin`; None without a drillstring.
    """
    s = twin.structure
    units = twin.forces_model.contact
    if s.pipes != 2 or units is None:
        return None
    out = np.empty(s.nodes)
    # the force model's copy of s.translational(), made once (not at every step)
    slip_speed_kernel(twin.state.u, twin.state.v, twin.forces_model.translational,
                      float(units.surface_speed), out)
    return out


@njit(cache=True, nogil=True)
def slip_speed_kernel(u: NDArray, v: NDArray, translational: NDArray, surface_speed: float,
                      out: NDArray) -> None:
    """:func:`slip_speed` per node of the pipe-in-pipe displacement and velocity vectors
    ``u``, ``v`` into ``out`` [m/s], with ``translational`` the structure's per-node riser x,
    y and drillstring x, y dofs [n, 4] (``Structure.translational()``): the same operations
    in the same order (a test holds them equal)."""
    for i in range(out.shape[0]):
        rx, ry, dx_, dy_ = (translational[i, 0], translational[i, 1], translational[i, 2],
                            translational[i, 3])
        dx = u[rx] - u[dx_]
        dy = u[ry] - u[dy_]
        vx = v[rx] - v[dx_]
        vy = v[ry] - v[dy_]
        delta = math.hypot(dx, dy)
        safe = delta if delta > 0 else 1.0
        tx = -dy / safe
        ty = dx / safe
        out[i] = abs(-(tx * vx + ty * vy) - surface_speed)
