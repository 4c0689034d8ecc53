"""Comparison figures of a sweep, like the paper's Fig. 3 and 4 (PNG, matplotlib Agg).

Nine panels, one line per case: (a)-(c) riser deflection, bending moment and von Mises stress
along depth, (d)-(f) the same for the drillstring, (g) riser rotation along depth (each the
maximum over the analysis window, or the static value), (h) and (i) upper and lower flex
joint angle over the analysis window (simulate sweeps; time from the window start).

matplotlib is imported lazily (through :func:`drillriser_ros.io.figures.require`). When the
cases have different water depths the vertical axis is the relative depth below the surface
(depth / water depth), so that "the top 10 % of the water column" lines up across cases;
otherwise it is the depth in metres.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from .figures import ENVELOPE_PANELS, new_figure, require

if TYPE_CHECKING:  # pragma: no cover - typing only
    from matplotlib.axes import Axes

#: Resolution of the PNG files [dots per inch] (keeps each file well under 300 KB).
DPI = 80
#: Size of the 3x3 comparison figure and of one panel [inch].
GRID_SIZE = (12.0, 12.5)
PANEL_SIZE = (5.0, 5.5)
#: The envelope panels in paper order: file stem -> letter.
PROFILE_ORDER = ("riser_deflection", "riser_moment", "riser_von_mises", "ds_deflection",
                 "ds_moment", "ds_von_mises", "riser_rotation")
#: Joint panels: file stem -> (series key, title).
JOINT_PANELS = {"upper_joint": ("upper", "(h) upper flex joint angle"),
                "lower_joint": ("lower", "(i) lower flex joint angle")}
#: Depth below the surface marking "the top 10 % of the water column" [-].
TOP_FRACTION = 0.10

__all__ = ["CaseLines", "comparison_figures", "require"]


@dataclass
class CaseLines:
    """What one case contributes to the comparison figures."""

    label: str
    #: Water depth of the case [m].
    water_depth: float
    #: Depth below the surface of each node [m].
    depth_m: NDArray
    #: Quantity (e.g. ``riser_moment_Nm``) -> value along depth (window maximum) [SI].
    profiles: dict[str, NDArray]
    #: Time from the start of the analysis window [s] (None for static sweeps).
    time_s: NDArray | None = None
    #: Upper and lower flex joint angle over the window [deg].
    upper_deg: NDArray | None = None
    lower_deg: NDArray | None = None


def _colours(n: int) -> list[str]:
    return [f"C{i % 10}" for i in range(n)]


def _relative(cases: Sequence[CaseLines]) -> bool:
    depths = {round(c.water_depth, 6) for c in cases}
    return len(depths) > 1


def _profile(ax: Axes, stem: str, cases: Sequence[CaseLines], legend: bool) -> None:
    quantity, title, xlabel, scale, _colour = ENVELOPE_PANELS[stem]
    relative = _relative(cases)
    drawn = False
    for c, colour in zip(cases, _colours(len(cases)), strict=True):
        v = c.profiles.get(quantity)
        if v is None:
            continue
        y = c.depth_m / c.water_depth if relative else c.depth_m
        v = np.asarray(v, float)
        if quantity.startswith("riser_"):  # the riser spans depth [0, L] only
            v = np.where((c.depth_m >= 0) & (c.depth_m <= c.water_depth), v, np.nan)
        ax.plot(v * scale, y, color=colour, lw=1.3, label=c.label)
        drawn = True
    deepest = 1.0 if relative else max(c.water_depth for c in cases)
    ax.set_ylim(deepest * 1.02, -deepest * 0.01)
    if relative:
        ax.set_ylabel("relative depth below surface (depth / water depth) [-]")
        ax.axhline(TOP_FRACTION, color="0.5", lw=0.8, ls=":")
    else:
        ax.set_ylabel("depth below sea surface [m]")
        ax.axhline(TOP_FRACTION * deepest, color="0.5", lw=0.8, ls=":")
    ax.set_title(title, fontsize=10)
    ax.set_xlabel(xlabel)
    ax.grid(True, lw=0.4, alpha=0.5)
    if not drawn:
        ax.text(0.5, 0.5, "not in this sweep", transform=ax.transAxes, ha="center")
    elif legend:
        ax.legend(fontsize=7, loc="best")


def _joint(ax: Axes, stem: str, cases: Sequence[CaseLines], legend: bool) -> None:
    which, title = JOINT_PANELS[stem]
    drawn = False
    for c, colour in zip(cases, _colours(len(cases)), strict=True):
        a = c.upper_deg if which == "upper" else c.lower_deg
        if c.time_s is None or a is None or len(a) < 2:
            if a is not None and len(a) == 1:  # static: one value, drawn as a level
                ax.axhline(float(a[0]), color=colour, lw=1.3, label=f"{c.label} (static)")
                drawn = True
            continue
        ax.plot(c.time_s, a, color=colour, lw=1.0, label=c.label)
        drawn = True
    ax.set_title(title, fontsize=10)
    ax.set_xlabel("time from window start [s]")
    ax.set_ylabel("angle from vertical [deg]")
    ax.grid(True, lw=0.4, alpha=0.5)
    if not drawn:
        ax.text(0.5, 0.5, "no time series (static sweep)", transform=ax.transAxes, ha="center")
    elif legend:
        ax.legend(fontsize=7, loc="best")


def _draw(ax: Axes, stem: str, cases: Sequence[CaseLines], legend: bool) -> None:
    if stem in JOINT_PANELS:
        _joint(ax, stem, cases, legend)
    else:
        _profile(ax, stem, cases, legend)


def comparison_figures(directory: str | Path, cases: Sequence[CaseLines], title: str = ""
                       ) -> list[Path]:
    """Write ``comparison.png`` (3x3, like the paper's Fig. 3/4) and one PNG per panel.

    Returns the paths written (the 3x3 figure first).
    """
    require()
    if not cases:
        raise ValueError("no finished case to draw")
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    stems = list(PROFILE_ORDER) + list(JOINT_PANELS)
    fig, axes = new_figure(3, 3, GRID_SIZE)
    for ax, stem in zip(axes.flat, stems, strict=True):
        _draw(ax, stem, cases, legend=False)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="outside lower center",
                   ncol=min(len(labels), 4), fontsize=9)
    if title:
        fig.suptitle(title, fontsize=12)
    written = [d / "comparison.png"]
    fig.savefig(written[0], dpi=DPI, format="png")
    for stem in stems:
        fig, axes = new_figure(1, 1, PANEL_SIZE)
        _draw(axes[0, 0], stem, cases, legend=True)
        p = d / f"{stem}.png"
        fig.savefig(p, dpi=DPI, format="png")
        written.append(p)
    return written

