"""Drift-off figures (matplotlib, imported lazily: figures are optional, and a command
run with ``--no-figures`` must work without matplotlib installed).

* :func:`drift_history_figure`: offset and every check's utilisation against time for one
  heading, with the red, yellow and POD times marked;
* :func:`drift_polar_figure`: the red and yellow offsets (and the POD offsets) per heading
  as a polar plot (0 deg = +x east, counter-clockwise).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from . import figures
from .watch_circle_figure import RED, SHORT, YELLOW

if TYPE_CHECKING:  # pragma: no cover - typing only
    from ..assessments.vessel_drift import DriftCircle, DriftOff

#: Short labels of the checks added since the watch-circle figure's table.
LABELS = {**SHORT, "stroke": "stroke", "wellhead_moment": "wellhead moment",
          "lmrp_connector_moment": "LMRP connector moment"}


def drift_history_figure(path: str | Path, run: DriftOff, title: str) -> Path:
    """Offset and the checks' utilisations against time of ``run`` (PNG at ``path``)."""
    figures.require()
    # matplotlib is optional (the io extra)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.5, 6.4), layout="constrained")
    FigureCanvasAgg(fig)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    ax1.plot(run.time, run.offset, color="0.15", lw=1.8)
    ax1.set_ylabel("offset from the well [m]")
    for name, u in sorted(run.utilisation.items(), key=lambda kv: -float(np.max(kv[1]))):
        if np.all(np.isfinite(u)) and float(np.max(u)) > 0.05:
            ax2.plot(run.time, u, lw=1.3, label=LABELS.get(name, name))
    ax2.axhline(1.0, color="0.3", lw=0.8, ls="--")
    ax2.set_ylabel("utilisation (connected non-drilling) [-]")
    ax2.set_xlabel("time from the start of the drift [s]")
    ax2.set_ylim(0, 1.3)
    for ax in (ax1, ax2):
        for t, colour, label in ((run.yellow_time, YELLOW, "yellow"), (run.red_time, RED, "red"),
                                 (run.pod_time, "0.2", "POD")):
            if math.isfinite(t):
                ax.axvline(t, color=colour, lw=1.4, ls=":" if label == "POD" else "-",
                           label=label if ax is ax1 else None)
        ax.grid(True, lw=0.4, color="0.85")
    ax1.legend(loc="upper left", fontsize=8)
    ax2.legend(loc="upper left", fontsize=7, ncol=2)
    gov = LABELS.get(run.governing, run.governing)
    ax1.set_title(f"{title}: {run.mode}-off at {math.degrees(run.heading):.0f} deg, POD "
                  f"{run.pod_time:.0f} s ({gov})", fontsize=10)
    return figures.save(fig, path)


def drift_polar_figure(path: str | Path, circle: DriftCircle, title: str) -> Path:
    """The red, yellow and POD offsets per heading of ``circle`` (polar PNG at ``path``)."""
    figures.require()
    # matplotlib is optional (the io extra)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 6.4), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(projection="polar")
    th = np.append(circle.headings, circle.headings[0] + 2 * math.pi)

    def ring(values: list[float]) -> np.ndarray:
        return np.append(values, values[0])

    pod = ring([r.pod_offset for r in circle.runs])
    red = ring([r.red_offset for r in circle.runs])
    yel = ring([r.yellow_offset for r in circle.runs])
    ax.plot(th, pod, color="0.35", lw=1.2, ls=":", label="point of disconnect")
    ax.plot(th, red, color=RED, lw=2.2,
            label=f"red: {circle.disconnect_time:g} s before the POD")
    ax.plot(th, yel, color=YELLOW, lw=2.2,
            label=f"yellow: red less {circle.warning_time:g} s")
    finite = np.concatenate([v[np.isfinite(v)] for v in (pod, red, yel)])
    r_top = max(float(finite.max()) if finite.size else 1.0, 1.0) * 1.15
    ax.set_ylim(0, r_top)
    ax.set_rlabel_position(112.5)  # type: ignore[attr-defined]  # a PolarAxes
    ax.set_title(f"{title}: {circle.mode}-off from ({circle.start[0]:.0f}, "
                 f"{circle.start[1]:.0f}) m; offset [m], heading = weather direction",
                 fontsize=9)
    ax.legend(loc="lower left", bbox_to_anchor=(-0.08, -0.12), fontsize=8)
    return figures.save(fig, path)
