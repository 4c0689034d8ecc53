"""The watch circle in Rerun: on the sea surface of the true-scale 3D view and as a polar
(plan-view) panel, drawn from a ``riser/watch_circle`` MarkerArray.

Works from the message alone (``ns`` ``watch_circle/yellow``, ``/red``, ``/vessel``,
``/trail``, ``/sector``; see :mod:`drillriser_ros.messages.watch_circle`), so the live node
and a recording draw the same. Each sector of equal governing check is labelled on its circle
with the check's short name (:func:`sector_labels`, shared with the markers). The panel is
a 2D view with north up (its y is -north, as 2D views point y down).
"""

from __future__ import annotations

import logging
import math
from typing import Any

import numpy as np

from ..watch_circle_figure import SHORT, sectors

#: Entity paths: the circles on the sea surface (true scale) and the plan-view panel.
SURFACE = "well/true_scale/watch_circle"
POLAR = "watch_circle"
COLORS = {"yellow": (230, 184, 0), "red": (214, 39, 40), "trail": (80, 150, 255),
          "vessel": (180, 180, 180)}

logger = logging.getLogger(__name__)
#: visualization_msgs/Marker TEXT_VIEW_FACING (the type of the sector labels' markers).
TEXT_VIEW_FACING = 9
#: Entity path (under :data:`POLAR` and :data:`SURFACE`) of the sector labels.
SECTOR_LABELS = "sectors"


def sector_labels(circle: Any) -> list[tuple[str, float, float, str]]:
    """(circle, east [m], north [m], label) at the middle of every sector of the yellow
    (``circle.drilling_governing``) and red (``non_drilling_governing``) circles of a
    :class:`~drillriser_ros.assessments.operability.WatchCircle`: one per run of equal
    governing check (:func:`.watch_circle_figure.sectors`, wrapping at 360 deg), on the
    circle (linear between the headings), named by its short name (``SHORT``)."""
    headings = np.asarray(circle.headings, float)
    n = headings.size
    step = 2 * math.pi / n
    out = []
    for name, radii, governing in (("yellow", circle.drilling, circle.drilling_governing),
                                   ("red", circle.red, circle.non_drilling_governing)):
        r = np.asarray(radii, float)
        for i0, i1, check in sectors(tuple(governing)):
            mid = 0.5 * (i0 + i1)
            k = math.floor(mid)
            w = mid - k
            radius = float(r[k % n] * (1.0 - w) + r[(k + 1) % n] * w)
            th = float(headings[0] + mid * step)
            out.append((name, radius * math.cos(th), radius * math.sin(th),
                        SHORT.get(check, check)))
    return out


def watch_circle_view() -> Any:
    """The blueprint view of the plan-view panel."""
    import rerun.blueprint as rrb  # rerun is optional

    return rrb.Spatial2DView(origin=POLAR, name="watch circle, plan view [m] (north up)")


def log_watch_circle_markers(rec: Any, t: float, msg: Any, timeline: str = "sim_time"
                             ) -> None:
    """Log a ``riser/watch_circle`` MarkerArray at model time ``t`` [s] on ``rec``."""
    import rerun as rr  # rerun is optional

    rec.set_time(timeline, duration=float(t))
    texts = [m for m in msg.markers if m.type == TEXT_VIEW_FACING and m.action == 0]
    if texts:  # the sector labels, drawn as one set (older recordings have none)
        xyz = [(m.pose.position.x, m.pose.position.y, m.pose.position.z) for m in texts]
        colors = [tuple(int(round(255 * c)) for c in (m.color.r, m.color.g, m.color.b))
                  for m in texts]
        log_sector_labels(rec, xyz, [str(m.text) for m in texts], colors)
    for m in msg.markers:
        name = str(m.ns).rsplit("/", 1)[-1]
        if name == "sector":
            continue
        color = COLORS.get(name, (200, 200, 200))
        if name == "vessel":
            p = m.pose.position
            rec.log(f"{SURFACE}/vessel", rr.Points3D([(p.x, p.y, p.z)], colors=[color],
                                                     radii=[max(m.scale.x / 2, 0.5)]))
            rec.log(f"{POLAR}/vessel", rr.Points2D([(p.x, -p.y)], colors=[color],
                                                   radii=[max(m.scale.x / 2, 0.5)]))
            continue
        pts = [(p.x, p.y, p.z) for p in m.points]
        if len(pts) < 2:
            rec.log(f"{SURFACE}/{name}", rr.Clear(recursive=False))
            rec.log(f"{POLAR}/{name}", rr.Clear(recursive=False))
            continue
        radius = max(float(m.scale.x) / 2, 0.1)
        rec.log(f"{SURFACE}/{name}", rr.LineStrips3D([pts], colors=[color], radii=[radius]))
        rec.log(f"{POLAR}/{name}", rr.LineStrips2D([[(x, -y) for x, y, _ in pts]],
                                                  colors=[color], radii=[radius]))


def log_sector_labels(rec: Any, xyz: list[tuple[float, float, float]], labels: list[str],
                      colors: list[tuple[int, int, int]]) -> None:
    """Log the sector labels at ``xyz`` (east, north, up) [m] on the sea surface and in the
    plan-view panel (north up)."""
    import rerun as rr  # rerun is optional

    rec.log(f"{SURFACE}/{SECTOR_LABELS}", rr.Points3D(xyz, labels=labels, colors=colors,
                                                       show_labels=True,
                                                       radii=rr.Radius.ui_points(2.0)))
    rec.log(f"{POLAR}/{SECTOR_LABELS}", rr.Points2D([(x, -y) for x, y, _ in xyz],
                                                     labels=labels, colors=colors,
                                                     show_labels=True,
                                                     radii=rr.Radius.ui_points(2.0)))


def circle_legend(disconnect_time: float, drift_speed: float) -> dict[str, str]:
    """What the yellow and red circles mean, in words (the labels of the panel)."""
    return {"yellow": "yellow: drilling limit",
            "red": f"red: disconnect (connected-non-drilling) limit less "
                   f"{disconnect_time:g} s x {drift_speed:g} m/s drift"}


def log_watch_circle(rec: Any, t: float, circle: Any, offset: tuple[float, float],
                     sea_surface_z: float, timeline: str = "sim_time") -> None:
    """Log a :class:`~drillriser_ros.assessments.operability.WatchCircle` and the vessel's
    ``offset`` (east, north) [m] at model time ``t`` [s] on ``rec``: what the node's
    ``riser/watch_circle`` markers draw, for recordings made without ROS (``simulate``)."""
    import rerun as rr  # rerun is optional

    rec.set_time(timeline, duration=float(t))
    h = np.append(circle.headings, circle.headings[:1])
    legend = circle_legend(circle.disconnect_time, circle.drift_speed)
    r_max = float(max(np.max(circle.drilling), np.max(circle.red), 1.0))
    radius = max(0.0025 * r_max, 0.1)
    for name, radii in (("yellow", circle.drilling), ("red", circle.red)):
        r = np.append(radii, radii[:1])
        x, y = r * np.cos(h), r * np.sin(h)
        color = COLORS[name]
        rec.log(f"{SURFACE}/{name}", rr.LineStrips3D(
            [np.c_[x, y, np.full(x.size, float(sea_surface_z))]], colors=[color],
            radii=[radius]))
        rec.log(f"{POLAR}/{name}", rr.LineStrips2D([np.c_[x, -y]], colors=[color],
                                                  radii=[radius], labels=[legend[name]],
                                                  show_labels=False))
    log_vessel(rec, t, offset, sea_surface_z, r_max, timeline)
    labels = sector_labels(circle)
    log_sector_labels(rec, [(x, y, float(sea_surface_z)) for _, x, y, _ in labels],
                      [text for *_, text in labels], [COLORS[name] for name, *_ in labels])
    # the legend as text above the circles, centred (labels on the curves would hide them)
    top = 1.3 * r_max
    rec.log(f"{POLAR}/legend", rr.Points2D(
        [(0.0, -top), (0.0, -top + 0.13 * r_max)],
        labels=[legend["yellow"], legend["red"]], colors=[COLORS["yellow"], COLORS["red"]],
        show_labels=True, radii=rr.Radius.ui_points(3.0)))


def log_vessel(rec: Any, t: float, offset: tuple[float, float], sea_surface_z: float,
               r_max: float, timeline: str = "sim_time") -> None:
    """Log the vessel's ``offset`` (east, north) [m] on the circle's panel and sea surface."""
    import rerun as rr  # rerun is optional

    rec.set_time(timeline, duration=float(t))
    x, y = float(offset[0]), float(offset[1])
    size = max(0.01 * r_max, 0.5)
    color = COLORS["vessel"]
    rec.log(f"{SURFACE}/vessel", rr.Points3D([(x, y, float(sea_surface_z))], colors=[color],
                                             radii=[size]))
    rec.log(f"{POLAR}/vessel", rr.Points2D([(x, -y)], colors=[color], radii=[size],
                                           labels=[f"vessel {math.hypot(x, y):.1f} m"]))


def log_to_sink(sink: Any, t: float, msg: Any) -> None:
    """Log to a :class:`~drillriser_ros.io.rerun.transport.RerunSink`'s recording when it has a
    viewer or file (never raises: visualisation is never fatal)."""
    if not getattr(sink, "_connected", True) or getattr(sink, "_closed", False):
        return
    try:
        log_watch_circle_markers(sink.rec, t, msg)
    except Exception as exc:  # noqa: BLE001
        logger.warning("Rerun: watch circle not drawn (%s: %s)", type(exc).__name__, exc)
