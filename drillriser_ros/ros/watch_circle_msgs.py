"""``riser/watch_circle`` as a visualization_msgs/MarkerArray (pure function of its inputs).

Markers in the ``well`` frame on the sea surface (z = water depth), in true metres (unlike
``riser/markers``, whose lateral positions are exaggerated): ``watch_circle/yellow`` (id 0)
and ``watch_circle/red`` (id 1) closed LINE_STRIPs, ``watch_circle/vessel`` (id 2) a
CYLINDER at the present offset, ``watch_circle/trail`` (id 3) a LINE_STRIP of the recent
offsets (DELETE while it has fewer than two points).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from ..model.operability import WatchCircle

NS = "watch_circle"
#: Colours (r, g, b, a) of the circles, vessel and trail.
YELLOW = (1.0, 0.85, 0.0, 1.0)
RED = (0.9, 0.1, 0.1, 1.0)
VESSEL = (0.7, 0.7, 0.7, 0.9)
TRAIL = (0.3, 0.6, 1.0, 0.8)


def _color(c: tuple[float, float, float, float]) -> ColorRGBA:
    return ColorRGBA(r=float(c[0]), g=float(c[1]), b=float(c[2]), a=float(c[3]))


def circle_points(headings: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Closed polygon [n + 1, 2] (east, north) [m] of radii per heading [rad]."""
    x = radii * np.cos(headings)
    y = radii * np.sin(headings)
    return np.vstack([np.c_[x, y], [[x[0], y[0]]]])


def watch_circle_markers(circle: WatchCircle, offset: Sequence[float],
                         trail: Sequence[Sequence[float]], hdr: Header, sea_surface_z: float
                         ) -> MarkerArray:
    """The MarkerArray of ``circle`` with the vessel at ``offset`` and its ``trail``.

    ``sea_surface_z`` is the height of the sea surface above the wellhead [m] (the water
    depth); line widths scale with the circle (0.5 % of the largest radius, at least 0.2 m).
    """
    r_max = float(max(np.max(circle.drilling), np.max(circle.red), 1.0))
    width = max(0.005 * r_max, 0.2)
    out = MarkerArray()

    def base(name: str, mid: int, kind: int, color: tuple) -> Marker:
        m = Marker()
        m.header = hdr
        m.ns = f"{NS}/{name}"
        m.id = mid
        m.type = kind
        m.action = Marker.ADD
        m.pose.orientation.w = 1.0
        m.frame_locked = False
        m.color = _color(color)
        return m

    def pts(xy: np.ndarray) -> list[Point]:
        return [Point(x=float(a), y=float(b), z=float(sea_surface_z)) for a, b in xy]

    for mid, name, radii, color in ((0, "yellow", circle.drilling, YELLOW),
                                    (1, "red", circle.red, RED)):
        m = base(name, mid, Marker.LINE_STRIP, color)
        m.scale.x = width
        m.points = pts(circle_points(circle.headings, np.asarray(radii, float)))
        out.markers.append(m)
    v = base("vessel", 2, Marker.CYLINDER, VESSEL)
    v.pose.position.x, v.pose.position.y = float(offset[0]), float(offset[1])
    v.pose.position.z = float(sea_surface_z)
    v.scale.x = v.scale.y = 8 * width
    v.scale.z = 2 * width
    out.markers.append(v)
    t = base("trail", 3, Marker.LINE_STRIP, TRAIL)
    t.scale.x = 0.5 * width
    if len(trail) >= 2:
        t.points = pts(np.asarray(trail, float).reshape(-1, 2))
    else:
        t.action = Marker.DELETE
    out.markers.append(t)
    return out


def polar_radius(msg_points: Sequence[Point]) -> np.ndarray:
    """Radii [m] of a LINE_STRIP's points from the well (used by readers and tests)."""
    return np.array([math.hypot(p.x, p.y) for p in msg_points])
