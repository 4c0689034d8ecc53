"""Drift-off: where the vessel is relative to a watch circle and how soon it reaches red.

The time to red is the distance from the present offset to the red circle along the
present heading over the present drift speed (docs/operability.md); the drift speed comes
from a first-order filter of the offset samples (:class:`DriftFilter`). Numpy only.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .operability import WatchCircle


def time_to_reach(distance: float, speed: float) -> float:
    """Time [s] to cover ``distance`` [m] at ``speed`` [m/s]: 0 when already there, inf at
    zero speed."""
    if distance <= 0.0:
        return 0.0
    if not speed > 0.0:
        return math.inf
    return distance / speed


@dataclass(frozen=True)
class CirclePosition:
    """Where the vessel is relative to a watch circle."""

    #: Heading [rad] and magnitude [m] of the present offset.
    heading: float
    offset: float
    #: Radii of the yellow and red circles along that heading [m].
    yellow: float
    red: float
    #: Distances to them along the heading [m] (negative beyond).
    to_yellow: float
    to_red: float
    #: Drift speed [m/s] and time to red at that speed [s] (inf when not drifting).
    drift_speed: float
    time_to_red: float
    #: offset / yellow radius [-] (inf for a zero yellow radius and a non-zero offset).
    yellow_fraction: float


def circle_position(circle: WatchCircle, offset: NDArray | Sequence[float],
                    drift_speed: float) -> CirclePosition:
    """Heading, distances to the circles and time to red of an offset (east, north) [m].

    The time to red is the distance to the red circle along the present heading over the
    present drift speed (the speed magnitude: conservative when the drift is not radial).
    """
    off = np.asarray(offset, float).reshape(2)
    mag = float(np.hypot(*off))
    heading = math.atan2(off[1], off[0]) if mag > 0 else 0.0
    yellow, red = circle.along(heading)
    frac = mag / yellow if yellow > 0 else (0.0 if mag == 0 else math.inf)
    return CirclePosition(heading, mag, yellow, red, yellow - mag, red - mag,
                          float(drift_speed), time_to_reach(red - mag, drift_speed), frac)


class DriftFilter:
    """First-order filter of the vessel offset rate from offset samples [m/s].

    ``update(t, offset)`` with node time [s] and offset (east, north) [m]; ``speed`` is the
    magnitude of the filtered rate. Samples with non-increasing time are ignored.
    """

    def __init__(self, time_constant: float) -> None:
        self.time_constant = float(time_constant)
        self._last: tuple[float, NDArray] | None = None
        self.rate = np.zeros(2)

    def update(self, t: float, offset: NDArray | Sequence[float]) -> None:
        off = np.asarray(offset, float).reshape(2)
        if self._last is not None:
            t0, o0 = self._last
            dt = t - t0
            if dt <= 0:
                return
            raw = (off - o0) / dt
            a = 1.0 - math.exp(-dt / max(self.time_constant, 1e-9))
            self.rate = self.rate + a * (raw - self.rate)
        self._last = (t, off)

    @property
    def speed(self) -> float:
        """Magnitude of the filtered offset rate [m/s]."""
        return float(np.hypot(*self.rate))
