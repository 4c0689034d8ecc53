"""The watch-circle figure: a polar plot of the yellow and red circles (matplotlib, lazy).

Headings follow the well frame (0 deg = +x east, counter-clockwise), radii in metres; the
current's direction of travel is an arrow, and the governing check of the yellow circle
is named per sector (consecutive headings with the same governing check).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from . import figures

if TYPE_CHECKING:  # pragma: no cover - typing only
    from ..assessments.operability import WatchCircle

#: Colours of the circles (yellow and red of a DP watch circle).
YELLOW = "#e6b800"
RED = "#d62728"
#: Short labels of the governing checks.
SHORT = {"upper_flex_joint_mean_angle": "UFJ mean", "lower_flex_joint_mean_angle": "LFJ mean",
         "upper_flex_joint_angle": "UFJ max", "lower_flex_joint_angle": "LFJ max",
         "riser_von_mises": "von Mises", "riser_effective_tension": "eff. tension",
         "top_tension": "top tension", "drillstring_compression": "DS buckling",
         "static_solve_failed": "no statics", "none_within_search_range": "none in range",
         "stroke": "stroke", "wellhead_moment": "wellhead M",
         "lmrp_connector_moment": "LMRP conn. M", "contact": "contact",
         "drillstring_von_mises": "DS von Mises"}


def sectors(governing: tuple[str, ...]) -> list[tuple[int, int, str]]:
    """Runs (first index, last index, check) of equal consecutive governing checks."""
    out: list[tuple[int, int, str]] = []
    for i, g in enumerate(governing):
        if out and out[-1][2] == g:
            out[-1] = (out[-1][0], i, g)
        else:
            out.append((i, i, g))
    if len(out) > 1 and out[0][2] == out[-1][2]:  # wrap around 360 deg
        first = out.pop(0)
        out[-1] = (out[-1][0], first[1] + len(governing), first[2])
    return out


#: Ring (radius) labels closer than this fraction of the plot's radius to a circle, along
#: the labels' angle, are left out (a label is never drawn on a curve) [-].
RING_LABEL_CLEARANCE = 0.06
#: Angle of the ring labels [deg] (between the sector labels at 0 / 90 / 180 deg).
RING_LABEL_ANGLE = 112.5


def ring_ticks(r_top: float, radii_at_label: list[float]) -> list[float]:
    """Ring radii [m] to label: round steps up to ``r_top`` [m] without those within
    :data:`RING_LABEL_CLEARANCE` x ``r_top`` of a circle's radius at the labels' angle."""
    from matplotlib.ticker import MaxNLocator  # matplotlib is optional

    ticks = [float(t) for t in MaxNLocator(6).tick_values(0.0, r_top) if 0 < t < r_top]
    gap = RING_LABEL_CLEARANCE * r_top
    return [t for t in ticks if all(abs(t - r) > gap for r in radii_at_label)]


def watch_circle_figure(path: str | Path, circle: WatchCircle, title: str) -> Path:
    """Write the polar watch-circle plot of ``circle`` to ``path`` (PNG).

    The title is the figure's (inside the image); the rings are the offset [m], labelled
    where no circle crosses; grey lines bound the sectors of equal governing check, each
    sector named inside the yellow circle (the drilling check that sets it) and outside the
    red one (the disconnect check); the legend below says what each circle is.
    """
    figures.require()
    # matplotlib is optional (figures only)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    fig = Figure(figsize=(6.6, 7.4), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(projection="polar")
    th = np.append(circle.headings, circle.headings[0] + 2 * math.pi)
    yellow = np.append(circle.drilling, circle.drilling[0])
    red = np.append(circle.red, circle.red[0])
    ax.plot(th, yellow, color=YELLOW, lw=2.2)
    ax.plot(th, red, color=RED, lw=2.2)
    r_top = max(float(np.max(yellow)), float(np.max(red)), 1.0) * 1.3
    ax.set_ylim(0, r_top)
    ax.set_rlabel_position(RING_LABEL_ANGLE)
    at = math.radians(RING_LABEL_ANGLE)
    ticks = ring_ticks(r_top, list(circle.along(at)))
    ax.set_yticks(ticks, [f"{t:g} m" for t in ticks], fontsize=7, color="0.35")
    n = circle.headings.size
    dth = 2 * math.pi / n
    box = {"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.85}
    for governing, radii, inside, colour in (
            (circle.drilling_governing, circle.drilling, True, "0.2"),
            (circle.non_drilling_governing, circle.red, False, RED)):
        runs = sectors(governing)
        for i0, i1, g in runs:
            mid = circle.headings[0] + 0.5 * (i0 + i1) * dth
            r = float(radii[(i0 + i1) // 2 % n])
            rr = 0.55 * r if inside else min(r + 0.1 * r_top, 0.93 * r_top)
            ax.text(mid, rr, SHORT.get(g, g), ha="center", va="center", fontsize=7,
                    color=colour, bbox=box)
            if len(runs) > 1:  # the boundary before this sector
                ax.plot([circle.headings[0] + (i0 - 0.5) * dth] * 2,
                        [0, r if inside else r_top], color="0.7", lw=0.7, ls="--", zorder=0)
    cx, cy = circle.surface_current
    speed = math.hypot(cx, cy)
    if speed > 0:  # an arrow in the outer ring along the current's direction of travel
        d = math.atan2(cy, cx)
        ax.annotate("", xy=(d, 0.99 * r_top), xytext=(d, 0.86 * r_top),
                    arrowprops={"arrowstyle": "-|>", "color": "tab:blue", "lw": 1.8})
        ax.text(d + 0.12, 0.9 * r_top, f"current\n{speed:.2f} m/s", color="tab:blue",
                fontsize=7, ha="center", va="center")
    ax.set_xticks(np.radians(np.arange(0, 360, 45)),
                  ["0° E", "45°", "90° N", "135°", "180° W", "225°", "270° S", "315°"])
    fig.suptitle(f"{title}: watch circle\nvessel offset [m] by heading (degrees "
                 "counter-clockwise from east)", fontsize=9)
    handles = [
        Line2D([], [], color=YELLOW, lw=2.2,
               label="yellow: drilling limit (first drilling check reached)"),
        Line2D([], [], color=RED, lw=2.2,
               label=f"red: disconnect (connected-non-drilling limit) less "
                     f"{circle.disconnect_time:g} s × {circle.drift_speed:g} m/s drift"),
        Line2D([], [], color="0.7", lw=0.7, ls="--",
               label="dashed grey: sector boundaries; a sector's label names the check that "
                     "sets the circle there (dark: yellow, red: red)"),
    ]
    used = set(circle.drilling_governing) | set(circle.non_drilling_governing)
    words = [w for keys, w in ((("upper_flex_joint_mean_angle", "lower_flex_joint_mean_angle",
                                 "upper_flex_joint_angle", "lower_flex_joint_angle"),
                                "UFJ / LFJ: upper / lower flex joint"),
                               (("drillstring_compression", "drillstring_von_mises"),
                                "DS: drillstring"))
             if used & set(keys)]
    if words:
        handles.append(Line2D([], [], color="none", label="; ".join(words)))
    fig.legend(handles=handles, loc="outside lower center", fontsize=7, frameon=False)
    return figures.save(fig, path)
