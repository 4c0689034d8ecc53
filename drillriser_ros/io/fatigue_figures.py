"""Figures of the fatigue and VIV screening commands (PNG; matplotlib imported lazily through
:mod:`drillriser_ros.io.figures`)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .figures import DS_COLOUR, RISER_COLOUR, depth_axis, new_figure, save

if TYPE_CHECKING:  # pragma: no cover - typing only
    from ..assessments.fatigue_run import FatigueResult
    from ..assessments.viv import VivScreening

#: Colour of the wellhead hot spot.
WELLHEAD_COLOUR = "tab:red"
#: Span of the damage-rate axis below the largest rate [-].
DYNAMIC_RANGE = 1e-10
#: Most modal frequencies drawn as vertical lines in the VIV figure.
MODE_LINES = 60


def fatigue_figure(path: str | Path, result: FatigueResult, design_life: float,
                   safety_factor: float) -> Path:
    """Damage per year along the depth (log scale), riser, wellhead and drillstring hot
    spots, with the allowable rate 1 / (design life x safety factor)."""
    lv = result.levels
    L = result.case.water_depth
    fig, axes = new_figure(1, 1, size=(5.6, 6.4))
    ax = axes[0, 0]
    top = float(np.nanmax(lv.damage_per_year)) if lv.damage_per_year.size else 0.0
    allow = 1.0 / (design_life * safety_factor)
    #: rates below DYNAMIC_RANGE x the largest one (or the allowable) sit on the left edge
    floor = max(top, allow) * DYNAMIC_RANGE
    for pipe, colour, style in (("riser", RISER_COLOUR, "-"), ("drillstring", DS_COLOUR, "o"),
                                ("wellhead", WELLHEAD_COLOUR, "s")):
        m = lv.pipe == pipe
        if not m.any():
            continue
        rate = np.maximum(lv.damage_per_year[m], floor)
        if style == "-":
            ax.plot(rate, L - lv.z[m], style, color=colour, lw=1.4, label=f"{pipe} (worst point)")
        else:
            ax.plot(rate, L - lv.z[m], style, color=colour, ms=4, label=pipe)
    ax.axvline(allow, color="k", ls="--", lw=1.0,
               label=f"allowable 1/({design_life:g} y x {safety_factor:g})")
    ax.set_xscale("log")
    ax.set_xlim(floor / 2, max(top, allow) * 5)
    ax.set_xlabel(f"fatigue damage per year [1/year] (below {floor:.0e}: at the left edge)")
    depth_axis(ax, L)
    ax.set_title(f"{result.case.name}: fatigue damage rate ({result.duration:.0f} s counted)",
                 fontsize=10)
    ax.legend(fontsize=7, loc="best")
    return save(fig, path)


def viv_figure(path: str | Path, screening: VivScreening, water_depth: float, name: str) -> Path:
    """Current profile; shedding frequency with the modal frequencies (excited ones bold,
    their lock-in bands shaded) along the depth."""
    s = screening
    depth = water_depth - s.z
    fig, axes = new_figure(1, 2, size=(9.0, 6.4))
    a0, a1 = axes[0, 0], axes[0, 1]
    a0.plot(s.speed, depth, color="tab:cyan", lw=1.6, label="current speed")
    a0.set_xlabel("current speed [m/s]")
    a0.set_title("current profile", fontsize=10)
    depth_axis(a0, water_depth)
    a0.legend(fontsize=7, loc="best")
    shown = 0
    best = set(int(j) for j in s.excited_order[:3])
    for j in range(s.frequency.size):
        f = s.frequency[j]
        if s.excited[j]:
            a1.axvline(f, color="tab:red", lw=1.0 if j in best else 0.5, alpha=0.9)
            if j in best:
                a1.plot(np.where(s.power_in_nodes[j], s.shedding_frequency, np.nan), depth,
                        color="tab:red", lw=5.0, alpha=0.3)
        elif shown < MODE_LINES:
            a1.axvline(f, color="0.6", lw=0.5, alpha=0.6)
            shown += 1
    a1.plot(s.shedding_frequency, depth, color="k", lw=1.4, label="shedding St U / D")
    top = s.excited_order[:3]
    text = ", ".join(f"{s.frequency[j]:.3f} Hz ({100 * s.power_in_fraction[j]:.0f} %)"
                     for j in top) or "none"
    a1.plot([], [], color="tab:red", lw=1.0, label="likely excited modes")
    a1.plot([], [], color="tab:red", lw=5.0, alpha=0.3,
            label=f"power-in of the best three: {text}")
    a1.plot([], [], color="0.6", lw=0.5, label="other cross-flow modes")
    fmax = max(float(s.shedding_frequency.max()) * 1.3, float(s.frequency.min()) * 2
               if s.frequency.size else 0.1, 1e-3)
    a1.set_xlim(0, fmax)
    a1.set_xlabel("frequency [Hz]")
    a1.set_title("shedding and modal frequencies", fontsize=10)
    depth_axis(a1, water_depth)
    a1.legend(fontsize=6, loc="upper left", framealpha=0.9)
    fig.suptitle(f"{name}: VIV screening", fontsize=10)
    return save(fig, path)
