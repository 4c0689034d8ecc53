"""Figures of the offline analyses (PNG, matplotlib's Agg renderer, no display needed).

matplotlib is optional: it is imported only when a figure is drawn, through
:func:`require`, which raises :class:`FiguresUnavailable` with an installation hint.
No pyplot state is used: every figure is a :class:`matplotlib.figure.Figure` on an Agg canvas.

Axis convention for every profile: the vertical axis is the depth below the sea surface
[m], 0 at the top and increasing downward, with the mudline (wellhead, z = 0) drawn and
labelled at depth = water depth. Deflections in m, moments in kN m, stresses in MPa,
tensions in kN, angles in degrees.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..assessments.limits import (
    DRILLING_MAX_FLEX_JOINT_ANGLE,
    DRILLING_MEAN_FLEX_JOINT_ANGLE,
    DRILLING_VON_MISES_FRACTION,
    DRILLSTRING_VON_MISES_FRACTION,
)

if TYPE_CHECKING:  # pragma: no cover - typing only
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ..engine.analysis import SimulationResult
    from ..engine.modal import Modes
    from ..engine.postpro import Snapshot

#: Colours: riser, drillstring, riser-alone model (matplotlib's tab10 entries).
RISER_COLOUR = "tab:blue"
DS_COLOUR = "tab:orange"
ALONE_COLOUR = "tab:red"
#: Resolution of the PNG files [dots per inch].
DPI = 120
#: Number of mode shapes in the modes figure.
MODE_SHAPES_SHOWN = 6
#: Colours of the limit lines: the mean (API RP 16Q 2 deg) and the maximum / allowable.
MEAN_LIMIT_COLOUR = "tab:purple"
LIMIT_COLOUR = "tab:red"

Drawer = Callable[["Axes"], None]


class FiguresUnavailable(RuntimeError):
    """matplotlib is missing (figures are optional)."""


def require() -> None:
    """Raise :class:`FiguresUnavailable` unless matplotlib can be imported."""
    try:
        import matplotlib  # noqa: F401 - matplotlib is optional: only probed here
    except ImportError:
        raise FiguresUnavailable(
            "figures need matplotlib: pip install matplotlib (or pass --no-figures)") from None


def new_figure(rows: int = 1, cols: int = 1, size: tuple[float, float] = (5.0, 6.0)
               ) -> tuple[Figure, NDArray]:
    """A figure on an Agg canvas and its axes as a [rows, cols] object array."""
    require()
    # matplotlib is optional (figures only)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    axes = np.asarray(fig.subplots(rows, cols, squeeze=False))
    return fig, axes


def save(fig: Figure, path: str | Path) -> Path:
    """Write ``fig`` as PNG to ``path``."""
    p = Path(path)
    fig.savefig(p, dpi=DPI, format="png")
    return p


def depth_axis(ax: Axes, water_depth: float) -> None:
    """Depth below the surface downward, sea surface and mudline marked and labelled."""
    from matplotlib.transforms import blended_transform_factory  # matplotlib is optional

    ax.set_ylim(water_depth * 1.05, -water_depth * 0.02)
    ax.set_ylabel("depth below sea surface [m]")
    tr = blended_transform_factory(ax.transAxes, ax.transData)
    ax.axhline(water_depth, color="0.25", lw=1.2)
    ax.text(0.98, water_depth, f"mudline ({water_depth:g} m)", transform=tr, ha="right",
            va="top", fontsize=7, color="0.25")
    ax.axhline(0.0, color="tab:cyan", lw=0.8, ls=":")
    ax.text(0.98, 0.0, "sea surface", transform=tr, ha="right", va="top", fontsize=7,
            color="tab:cyan")
    ax.grid(True, lw=0.4, alpha=0.5)


def draw_envelope(ax: Axes, depth: NDArray, env: dict[str, NDArray], *, scale: float = 1.0,
                  colour: str = RISER_COLOUR, label: str = "") -> None:
    """Min-max band and mean line of an envelope along depth (values times ``scale``)."""
    ax.fill_betweenx(depth, env["min"] * scale, env["max"] * scale, color=colour, alpha=0.25,
                     lw=0, label=f"{label} min–max".strip())
    ax.plot(env["mean"] * scale, depth, color=colour, lw=1.4, label=f"{label} mean".strip())


def draw_profile(ax: Axes, depth: NDArray, values: NDArray, *, scale: float = 1.0,
                 colour: str = RISER_COLOUR, label: str = "", style: str = "-") -> None:
    """One quantity along depth (values times ``scale``)."""
    ax.plot(np.asarray(values) * scale, depth, style, color=colour, lw=1.4, label=label)


def draw_allowable(ax: Axes, allowable: float, label: str, *, scale: float = 1e-6,
                   style: str = "--") -> None:
    """A vertical line at an allowable stress [Pa] (drawn times ``scale``), in the legend."""
    ax.axvline(allowable * scale, color=LIMIT_COLOUR, ls=style, lw=1.0, label=label)


def allowables(case: Any) -> dict[str, float]:
    """The drilling alarms' allowable von Mises stress [Pa] per pipe: 0.4 x the riser's yield
    (API RP 16Q) and 0.9 x the drill pipe's (API RP 7G)."""
    return {"riser": DRILLING_VON_MISES_FRACTION * case.riser.yield_strength,
            "drillstring": DRILLSTRING_VON_MISES_FRACTION * case.drillstring.yield_strength}


def _allowable_label(pipe: str, case: Any) -> str:
    frac = DRILLING_VON_MISES_FRACTION if pipe == "riser" else DRILLSTRING_VON_MISES_FRACTION
    source = "API RP 16Q" if pipe == "riser" else "API RP 7G"
    return (f"{pipe} allowable {allowables(case)[pipe] / 1e6:.0f} MPa "
            f"({frac:g} x yield, {source})")


def _finish(ax: Axes, title: str, xlabel: str, water_depth: float, legend: bool = True) -> None:
    depth_axis(ax, water_depth)
    ax.set_title(title, fontsize=10)
    ax.set_xlabel(xlabel)
    if legend:
        ax.legend(fontsize=7, loc="best")


# ---------------------------------------------------------------------- simulate
#: Envelope panels: file stem -> (quantity, title, x label, scale, colour); Fig. 3 (a)-(g).
ENVELOPE_PANELS: dict[str, tuple[str, str, str, float, str]] = {
    "riser_deflection": ("riser_deflection_m", "(a) riser deflection",
                         "lateral deflection [m]", 1.0, RISER_COLOUR),
    "riser_moment": ("riser_moment_Nm", "(b) riser bending moment", "bending moment [kN m]",
                     1e-3, RISER_COLOUR),
    "riser_von_mises": ("riser_von_mises_Pa", "(c) riser von Mises stress",
                        "von Mises stress [MPa]", 1e-6, RISER_COLOUR),
    "ds_deflection": ("ds_deflection_m", "(d) drillstring deflection",
                      "lateral deflection [m]", 1.0, DS_COLOUR),
    "ds_moment": ("ds_moment_Nm", "(e) drillstring bending moment", "bending moment [kN m]",
                  1e-3, DS_COLOUR),
    "ds_von_mises": ("ds_von_mises_Pa", "(f) drillstring von Mises stress",
                     "von Mises stress [MPa]", 1e-6, DS_COLOUR),
    "riser_rotation": ("riser_rotation_rad", "(g) riser rotation", "rotation from vertical [deg]",
                       180.0 / math.pi, RISER_COLOUR),
}


def _envelope_drawer(result: SimulationResult, stem: str) -> Drawer | None:
    quantity, title, xlabel, scale, colour = ENVELOPE_PANELS[stem]
    env = result.envelopes.get(quantity)
    if env is None:
        return None
    water_depth = result.case.water_depth
    depth = water_depth - result.z
    pipe = "drillstring" if quantity.startswith("ds_") else "riser"
    if pipe == "riser":  # the riser spans depth [0, L]; beyond are the drillstring's ends
        span = (depth >= 0) & (depth <= water_depth)
        depth, env = depth[span], {k: np.asarray(v)[span] for k, v in env.items()}

    def draw(ax: Axes) -> None:
        draw_envelope(ax, depth, env, scale=scale, colour=colour, label=pipe)
        if quantity.endswith("von_mises_Pa"):
            draw_allowable(ax, allowables(result.case)[pipe], _allowable_label(pipe,
                                                                               result.case))
        _finish(ax, title, xlabel, water_depth)
    return draw


def _joint_drawer(result: SimulationResult, which: str) -> Drawer:
    key = f"{which}_flex_joint_deg"
    i0 = int(np.searchsorted(result.time, result.window_start))
    t = result.time[i0:]
    a = result.series[key][i0:]
    letter = "(h)" if which == "upper" else "(i)"

    def draw(ax: Axes) -> None:
        ax.plot(t, a, color=RISER_COLOUR, lw=1.0, label=f"{which} flex joint angle")
        ax.axhline(float(a.mean()), color="k", ls="--", lw=0.9,
                   label=f"mean {a.mean():.3f}°, max {a.max():.3f}°")
        mean_limit = math.degrees(DRILLING_MEAN_FLEX_JOINT_ANGLE)
        max_limit = math.degrees(DRILLING_MAX_FLEX_JOINT_ANGLE)
        ax.axhline(mean_limit, color=MEAN_LIMIT_COLOUR, ls="-.", lw=1.0,
                   label=f"mean limit {mean_limit:g}° (API RP 16Q, drilling)")
        ax.axhline(max_limit, color=LIMIT_COLOUR, ls="-", lw=1.0,
                   label=f"maximum limit {max_limit:g}° (API RP 16Q, drilling)")
        ax.set_title(f"{letter} {which} flex joint angle (analysis window)", fontsize=10)
        ax.set_xlabel("time [s]")
        ax.set_ylabel("angle from vertical [deg]")
        ax.ticklabel_format(axis="y", useOffset=False)
        # from 0 to above the maximum limit: the angle is read against its limits
        ax.set_ylim(0.0, max(1.1 * max_limit, 1.05 * float(a.max())))
        ax.grid(True, lw=0.4, alpha=0.5)
        ax.legend(fontsize=7, loc="center right")
    return draw


def simulation_figures(directory: str | Path, result: SimulationResult,
                       riser_alone: SimulationResult | None = None) -> list[Path]:
    """Fig. 3/4-style panels of a time-domain run, one PNG each, plus a 3 x 3 overview.

    Files: ``riser_deflection``, ``riser_moment``, ``riser_von_mises``, ``ds_deflection``,
    ``ds_moment``, ``ds_von_mises`` (drillstring ones only when it is modelled),
    ``riser_rotation``, ``flex_joints`` (upper and lower angle over the analysis window),
    ``responses`` (all panels) and, with ``riser_alone``, ``compare_riser_alone``
    (Fig. 2(c)).
    """
    d = Path(directory)
    written: list[Path] = []
    name = result.case.name
    window = float(result.time[-1] - result.window_start + (result.time[1] - result.time[0]
                                                              if result.time.size > 1 else 0.0))
    drawers: dict[str, Drawer] = {}
    for stem in ENVELOPE_PANELS:
        dr = _envelope_drawer(result, stem)
        if dr is not None:
            drawers[stem] = dr
    for stem, dr in drawers.items():
        fig, ax = new_figure(size=(4.8, 6.0))
        dr(ax[0, 0])
        fig.suptitle(f"{name}: envelope over the last {window:.0f} s", fontsize=9)
        written.append(save(fig, d / f"{stem}.png"))
    upper, lower = _joint_drawer(result, "upper"), _joint_drawer(result, "lower")
    fig, ax = new_figure(2, 1, size=(7.0, 5.5))
    upper(ax[0, 0])
    lower(ax[1, 0])
    fig.suptitle(f"{name}: flex joint angles", fontsize=9)
    written.append(save(fig, d / "flex_joints.png"))
    # overview in the paper's 3 x 3 layout
    order: Sequence[Drawer | None] = [
        drawers.get("riser_deflection"), drawers.get("riser_moment"),
        drawers.get("riser_von_mises"), drawers.get("ds_deflection"), drawers.get("ds_moment"),
        drawers.get("ds_von_mises"), drawers.get("riser_rotation"), upper, lower]
    fig, ax = new_figure(3, 3, size=(14.0, 15.0))
    for a, dr in zip(ax.ravel(), order, strict=True):
        if dr is None:
            a.set_axis_off()
            a.text(0.5, 0.5, "drillstring not modelled", ha="center", va="center",
                   transform=a.transAxes)
        else:
            dr(a)
    fig.suptitle(f"{name}: dynamic response (envelopes over the last {window:.0f} s)")
    written.append(save(fig, d / "responses.png"))
    if riser_alone is not None:
        written.append(compare_riser_alone(d / "compare_riser_alone.png", result, riser_alone))
    return written


def compare_riser_alone(path: str | Path, coupled: SimulationResult,
                        riser_alone: SimulationResult) -> Path:
    """Fig. 2(c): riser deflection with and without the drillstring (band and mean)."""
    fig, ax = new_figure(size=(5.0, 6.5))
    a = ax[0, 0]
    water_depth = coupled.case.water_depth
    for res, colour, label in ((coupled, RISER_COLOUR, "drillstring-riser"),
                               (riser_alone, ALONE_COLOUR, "riser alone")):
        env = res.envelopes["riser_deflection_m"]
        draw_envelope(a, water_depth - res.z, env, colour=colour, label=label)
    _finish(a, f"{coupled.case.name}: riser deflection with and without drillstring",
            "riser lateral deflection [m]", water_depth)
    return save(fig, path)


# ---------------------------------------------------------------------- static
def static_figure(path: str | Path, snap: Snapshot, water_depth: float, name: str = "",
                  case: Any = None) -> Path:
    """Static profiles along depth (2 x 3 panels): deflection, bending moment, von Mises
    stress (with the allowable stresses of ``case``'s pipes when given), effective tension and
    rotation of both pipes, and the contact force."""
    depth = water_depth - snap.z
    ds = snap.drillstring
    fig, ax = new_figure(2, 3, size=(13.0, 10.0))
    panels: list[tuple[str, str, float, Callable[[Any], NDArray]]] = [
        ("deflection", "lateral deflection [m]", 1.0, lambda p: p.deflection),
        ("bending moment", "bending moment [kN m]", 1e-3, lambda p: p.moment_magnitude),
        ("von Mises stress", "von Mises stress [MPa]", 1e-6, lambda p: p.von_mises),
        ("effective tension", "effective tension [kN]", 1e-3, lambda p: p.effective_tension),
        ("rotation", "rotation from vertical [deg]", 180.0 / math.pi, lambda p: p.rotation),
    ]
    span = snap.riser_span  # the riser spans [0, L]; beyond are the drillstring's ends
    for a, (title, xlabel, scale, get) in zip(ax.ravel(), panels, strict=False):
        draw_profile(a, depth[span], get(snap.riser)[span], scale=scale, colour=RISER_COLOUR,
                     label="riser")
        if ds is not None:
            draw_profile(a, depth, get(ds), scale=scale, colour=DS_COLOUR, label="drillstring",
                         style="--")
        if title == "von Mises stress" and case is not None:
            for pipe, style in (("riser", "--"), ("drillstring", ":")):
                if pipe == "riser" or ds is not None:
                    draw_allowable(a, allowables(case)[pipe], _allowable_label(pipe, case),
                                   style=style)
        _finish(a, title, xlabel, water_depth)
    a = ax[1, 2]
    draw_profile(a, depth, snap.contact_force, scale=1e-3, colour="tab:green",
                 label="contact force per node")
    _finish(a, "drillstring-riser contact", "contact force [kN]", water_depth)
    fig.suptitle(f"{name}: static equilibrium (mean offset and current)".lstrip(": "))
    return save(fig, path)


# ---------------------------------------------------------------------- modes
def mode_shapes_figure(path: str | Path, modes: Modes, water_depth: float, name: str = "",
                       count: int = MODE_SHAPES_SHOWN) -> Path:
    """The first ``count`` mode shapes along depth, riser solid and drillstring dashed.

    Each panel shows the lateral component (x or y) that carries the mode: modes come in
    x / y pairs of (nearly) equal frequency.
    """
    n = min(count, modes.frequency.size)
    cols = 3
    rows = max(1, math.ceil(n / cols))
    fig, ax = new_figure(rows, cols, size=(12.0, 5.5 * rows))
    depth = water_depth - modes.z
    for k, a in enumerate(ax.ravel()):
        if k >= n:
            a.set_axis_off()
            continue
        r = modes.riser_shape[k]
        d = modes.drillstring_shape[k] if modes.drillstring_shape is not None else None
        amp = np.abs(r).max(axis=0)
        if d is not None:
            amp = np.maximum(amp, np.abs(d).max(axis=0))
        comp = int(np.argmax(amp))
        axis = "xy"[comp]
        draw_profile(a, depth, r[:, comp], colour=RISER_COLOUR, label=f"riser {axis}")
        if d is not None:
            draw_profile(a, depth, d[:, comp], colour=DS_COLOUR, label=f"drillstring {axis}",
                         style="--")
        f = modes.frequency[k]
        period = f"{1 / f:.3g} s" if f > 0 else "inf"
        _finish(a, f"mode {k + 1}: f = {f:.4g} Hz, T = {period}\n"
                   f"{modes.dominant_pipe[k]} ({100 * modes.riser_energy_fraction[k]:.0f} % "
                   f"energy in riser)", "normalised displacement [-]", water_depth)
        a.set_xlim(-1.1, 1.1)
    fig.suptitle(f"{name}: first {n} mode shapes".lstrip(": "))
    return save(fig, path)
