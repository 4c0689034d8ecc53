"""``riser/watch_circle`` as a visualization_msgs/MarkerArray (pure function of its inputs).

Markers in the ``well`` frame on the sea surface (z = water depth), in true metres (unlike
``riser/markers``, whose lateral positions are exaggerated): ``watch_circle/yellow`` (id 0)
and ``watch_circle/red`` (id 1) closed LINE_STRIPs, ``watch_circle/vessel`` (id 2) a
CYLINDER at the present offset, ``watch_circle/trail`` (id 3) a LINE_STRIP of the recent
offsets (DELETE while it has fewer than two points); ``watch_circle/sector`` TEXT_VIEW_FACING
markers (ids 0, 1, ...) naming the governing check at the middle of each sector of the yellow
and red circles (:func:`.io.rerun.watch_circle.sector_labels`: one per run of equal governing
check), after a DELETEALL of that namespace first in the array, so that labels of an earlier
circle with more sectors do not stay.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from geometry_msgs.msg import Point, Pose
from std_msgs.msg import Header
from visualization_msgs.msg import Marker, MarkerArray

from ..assessments.operability import WatchCircle
from ..io.mcap.drafts import Draft, PackedStructs
from ..io.rerun.watch_circle import sector_labels
from .conversions import color_rgba, vector3

NS = "watch_circle"
#: Colours (r, g, b, a) of the circles, vessel and trail.
YELLOW = (1.0, 0.85, 0.0, 1.0)
RED = (0.9, 0.1, 0.1, 1.0)
VESSEL = (0.7, 0.7, 0.7, 0.9)
TRAIL = (0.3, 0.6, 1.0, 0.8)
#: Height of the sector labels' text as a fraction of the largest radius [-].
TEXT_HEIGHT = 0.04


def circle_points(headings: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Closed polygon [n + 1, 2] (east, north) [m] of radii per heading [rad]."""
    x = radii * np.cos(headings)
    y = radii * np.sin(headings)
    return np.vstack([np.c_[x, y], [[x[0], y[0]]]])


def watch_circle_markers_draft(circle: WatchCircle, offset: Sequence[float],
                               trail: Sequence[Sequence[float]], hdr: Any,
                               sea_surface_z: float) -> Draft:
    """:func:`watch_circle_markers` as a :class:`~drillriser_ros.io.mcap.drafts.Draft` whose
    points are arrays (what the replay encodes straight to CDR; the bytes are those of the
    message)."""
    r_max = float(max(np.max(circle.drilling), np.max(circle.red), 1.0))
    width = max(0.005 * r_max, 0.2)

    def base(name: str, mid: int, kind: int, color: tuple, **fields: Any) -> Draft:
        # pose: the default (identity orientation, w = 1); frame_locked False
        return Draft(Marker, header=hdr, ns=f"{NS}/{name}", id=mid, type=kind,
                     action=fields.pop("action", Marker.ADD), color=color_rgba(*color),
                     **fields)

    def pts(xy: np.ndarray) -> PackedStructs:
        xyz = np.empty((xy.shape[0], 3))
        xyz[:, :2] = xy
        xyz[:, 2] = float(sea_surface_z)
        return PackedStructs(Point, xyz)

    # first: RViz drops the sector labels of the last circle (DELETEALL of the namespace)
    markers = [base("sector", 0, Marker.TEXT_VIEW_FACING, RED, action=Marker.DELETEALL)]
    markers += [base(name, mid, Marker.LINE_STRIP, color, scale=vector3(width),
                     points=pts(circle_points(circle.headings, np.asarray(radii, float))))
                for mid, name, radii, color in ((0, "yellow", circle.drilling, YELLOW),
                                                (1, "red", circle.red, RED))]
    position = Draft(Point, x=float(offset[0]), y=float(offset[1]), z=float(sea_surface_z))
    markers.append(base("vessel", 2, Marker.CYLINDER, VESSEL,
                        pose=Draft(Pose, position=position),
                        scale=vector3(8 * width, 8 * width, 2 * width)))
    if len(trail) >= 2:
        markers.append(base("trail", 3, Marker.LINE_STRIP, TRAIL, scale=vector3(0.5 * width),
                            points=pts(np.asarray(trail, float).reshape(-1, 2))))
    else:
        markers.append(base("trail", 3, Marker.LINE_STRIP, TRAIL, scale=vector3(0.5 * width),
                            action=Marker.DELETE))
    for k, (name, x, y, text) in enumerate(sector_labels(circle)):
        at = Draft(Point, x=float(x), y=float(y), z=float(sea_surface_z))
        markers.append(base("sector", k, Marker.TEXT_VIEW_FACING,
                            YELLOW if name == "yellow" else RED,
                            pose=Draft(Pose, position=at),
                            scale=vector3(0.0, 0.0, TEXT_HEIGHT * r_max), text=text))
    return Draft(MarkerArray, markers=markers)


def watch_circle_markers(circle: WatchCircle, offset: Sequence[float],
                         trail: Sequence[Sequence[float]], hdr: Header, sea_surface_z: float
                         ) -> MarkerArray:
    """The MarkerArray of ``circle`` with the vessel at ``offset`` and its ``trail``.

    ``sea_surface_z`` is the height of the sea surface above the wellhead [m] (the water
    depth); line widths scale with the circle (0.5 % of the largest radius, at least 0.2 m).
    """
    return watch_circle_markers_draft(circle, offset, trail, hdr, sea_surface_z).to_msg()


def polar_radius(msg_points: Sequence[Point]) -> np.ndarray:
    """Radii [m] of a LINE_STRIP's points from the well (used by readers and tests)."""
    return np.array([math.hypot(p.x, p.y) for p in msg_points])
