"""The twin against the riser's measurements in Rerun: each measured flex-joint angle beside
the model's at the same instant, and the fitted surface current beside the one the twin runs
on (docs/assimilation.md).

The node's sink calls :func:`log_measured` for every ``riser/measured/residuals`` message
(one per measured sample taken in) and :func:`log_estimate` for every
``sea_state/current_estimate``; both log :class:`rerun.Scalars` on the ``sim_time`` timeline.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from .blueprint import CURRENT_ESTIMATE, MEASURED

#: Colours of the measured and modelled series.
COLORS = {"measured": (255, 127, 14), "model": (31, 119, 180)}


def log_styles(rec: Any, names: Sequence[str]) -> None:
    """The series' names and colours (static)."""
    import rerun as rr  # rerun is optional

    for name in names:
        for kind, color in COLORS.items():
            rec.log(f"{MEASURED}/{name}/{kind}",
                    rr.SeriesLines(names=f"{name} {kind}", colors=[color], widths=2.0),
                    static=True)
    for kind, color in (("estimate", COLORS["measured"]), ("model", COLORS["model"])):
        rec.log(f"{CURRENT_ESTIMATE}/{kind}",
                rr.SeriesLines(names=f"surface current, {kind}", colors=[color], widths=2.0),
                static=True)


def log_measured(rec: Any, t: float, names: Sequence[str], measured_rad: Sequence[float],
                 model_rad: Sequence[float]) -> None:
    """Log each named angle, measured and modelled [rad], at model time ``t`` [s] in
    degrees (NaN angles, not measured, are left out)."""
    import rerun as rr  # rerun is optional

    rec.set_time("sim_time", duration=float(t))
    for name, m, mod in zip(names, measured_rad, model_rad, strict=True):
        if math.isfinite(m):
            rec.log(f"{MEASURED}/{name}/measured", rr.Scalars(math.degrees(float(m))))
            rec.log(f"{MEASURED}/{name}/model", rr.Scalars(math.degrees(float(mod))))


def log_estimate(rec: Any, t: float, estimate: tuple[float, float],
                 model: tuple[float, float]) -> None:
    """Log the fitted surface current's speed and the twin's [m/s] at model time ``t`` [s]."""
    import rerun as rr  # rerun is optional

    rec.set_time("sim_time", duration=float(t))
    rec.log(f"{CURRENT_ESTIMATE}/estimate", rr.Scalars(math.hypot(*estimate)))
    rec.log(f"{CURRENT_ESTIMATE}/model", rr.Scalars(math.hypot(*model)))
