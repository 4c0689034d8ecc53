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
         "static_solve_failed": "no statics", "none_within_search_range": "none in range"}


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


def watch_circle_figure(path: str | Path, circle: WatchCircle, title: str) -> Path:
    """Write the polar watch-circle plot of ``circle`` to ``path`` (PNG)."""
    figures.require()
    # matplotlib is optional (figures only)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 6.4), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(projection="polar")
    th = np.append(circle.headings, circle.headings[0] + 2 * math.pi)
    yellow = np.append(circle.drilling, circle.drilling[0])
    red = np.append(circle.red, circle.red[0])
    ax.plot(th, yellow, color=YELLOW, lw=2.2, label="yellow: drilling limit offset")
    ax.plot(th, red, color=RED, lw=2.2,
            label=f"red: non-drilling limit - {circle.disconnect_time:g} s x "
                  f"{circle.drift_speed:g} m/s")
    r_top = max(float(np.max(yellow)), float(np.max(red)), 1.0) * 1.25
    ax.set_ylim(0, r_top)
    ax.set_rlabel_position(112.5)
    n = circle.headings.size
    dth = 2 * math.pi / n
    for i0, i1, g in sectors(circle.drilling_governing):
        mid = circle.headings[0] + 0.5 * (i0 + i1) * dth
        r = float(circle.drilling[(i0 + i1) // 2 % n])
        ax.text(mid, min(r + 0.09 * r_top, 0.95 * r_top), SHORT.get(g, g),
                ha="center", va="center", fontsize=7, color="0.2",
                bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none",
                      "alpha": 0.8})
        if len(circle.drilling_governing) > 1:
            ax.plot([circle.headings[0] + (i0 - 0.5) * dth] * 2, [0, r_top], color="0.85",
                    lw=0.6, zorder=0)
    cx, cy = circle.surface_current
    speed = math.hypot(cx, cy)
    if speed > 0:  # an arrow in the outer ring along the current's direction of travel
        d = math.atan2(cy, cx)
        ax.annotate("", xy=(d, 0.97 * r_top), xytext=(d, 0.82 * r_top),
                    arrowprops={"arrowstyle": "-|>", "color": "tab:blue", "lw": 1.8})
        ax.text(d + 0.09, 0.86 * r_top, f"current\n{speed:.2f} m/s", color="tab:blue",
                fontsize=7, ha="center", va="center")
    ax.set_title(f"{title}: watch circle [m] (heading of the offset, deg CCW from east)",
                 fontsize=9)
    ax.legend(loc="lower left", bbox_to_anchor=(-0.12, -0.14), fontsize=7, frameon=False)
    return figures.save(fig, path)
