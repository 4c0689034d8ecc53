"""``drillriser fatigue CASE.yaml --out DIR``: fatigue damage of the hot spots.

A time-domain run (:func:`drillriser_ros.assessments.fatigue_run.fatigue_analysis`) whose hot-spot
stresses are rainflow counted (fatpack) on the DNV-RP-C203 curves of ``fatigue.*``. Writes
``DIR/fatigue.csv`` (one row per node level and pipe, worst point of the circumference),
``DIR/stress_history.csv`` (the three most damaged hot spots, stress in Pa, to recount),
``DIR/summary.json`` and ``DIR/figures/fatigue.png``.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from ..assessments.fatigue_run import FatigueResult, fatigue_analysis
from ..engine.twin import Twin
from ..errors import UserError
from ..io.fatigue_figures import fatigue_figure
from ..io.progress import ProgressBar
from ..io.tables import write_csv, write_json
from . import common

NAME = "fatigue"
HELP = "fatigue damage of riser, wellhead and drillstring hot spots (rainflow, DNV-RP-C203)"
ORDER = 40


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``drillriser fatigue``."""
    common.add_case_arguments(parser)
    parser.add_argument("--duration", type=float, metavar="S",
                        help="simulated time [s] (default: time.duration_periods wave periods)")
    parser.add_argument("--skip", type=float, metavar="S",
                        help="start-up time not counted [s] (default: the wave ramp time)")


def rate_established(result: FatigueResult) -> bool:
    """The counted time covers ``fatigue.rate_window`` (the live monitor's window): only then
    is a life given (a minute of a sea state with slow cycles says nothing of a year)."""
    return result.duration >= result.case.fatigue.rate_window - 1e-9


def fatigue_columns(result: FatigueResult) -> dict[str, Any]:
    """Columns of ``fatigue.csv``: z_m, pipe, damage, damage_per_year, life_years (NaN when
    less than ``fatigue.rate_window`` was counted), curve, then depth_m, angle_deg (worst
    point), scf."""
    lv = result.levels
    life = lv.life_years if rate_established(result) else np.full(lv.z.size, np.nan)
    return {"z_m": lv.z, "pipe": [str(p) for p in lv.pipe], "damage": lv.damage,
            "damage_per_year": lv.damage_per_year, "life_years": life,
            "curve": [str(c) for c in lv.curve],
            "depth_m": result.case.water_depth - lv.z,
            "angle_deg": np.degrees(lv.angle),
            "scf": [result.spots.scf[str(p)] for p in lv.pipe]}


def history_columns(result: FatigueResult) -> dict[str, Any]:
    """Columns of ``stress_history.csv``: time_s, then one ``<pipe>_z<z>m_<angle>deg_Pa``
    per most damaged hot spot (most damaged first)."""
    cols: dict[str, Any] = {"time_s": result.time}
    sp = result.spots
    for k, i in enumerate(result.top):
        name = (f"{sp.pipe[i]}_z{sp.z[i]:.1f}m_{math.degrees(sp.angle[i]):.0f}deg_Pa")
        cols[name] = result.top_stress[:, k]
    return cols


def run(args: argparse.Namespace) -> int:
    """Run the fatigue analysis and write tables, summary and figure."""
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        raise UserError(f"--duration must be a positive number of seconds, got {args.duration}")
    if args.skip is not None and not (math.isfinite(args.skip) and args.skip >= 0):
        raise UserError(f"--skip must be >= 0 s, got {args.skip}")
    case = common.load(args)
    period = case.environment.wave.period
    duration = args.duration if args.duration is not None else \
        case.time.duration_periods * period
    skip = args.skip if args.skip is not None else case.environment.wave.ramp_time
    if skip >= duration:
        raise UserError(f"--skip ({skip:g} s) must be shorter than the duration "
                        f"({duration:g} s)")
    out = common.prepare_out(args.out)
    common.require_figures(args.no_figures)
    bar = ProgressBar(case.time.step, label=NAME)
    ok = False
    try:
        twin = Twin(case)
        result = fatigue_analysis(case, duration, skip, progress=bar, twin=twin)
        ok = True
    except common.ENGINE_FAILURES as exc:
        return common.engine_failure(NAME, exc)
    finally:
        bar.close(summary=ok)
    written = [write_csv(out / "fatigue.csv", fatigue_columns(result)),
               write_csv(out / "stress_history.csv", history_columns(result))]
    lv = result.levels
    fat = case.fatigue
    summary = common.summary_base(NAME, case, twin)
    worst: dict[str, dict[str, Any]] = {}
    for pipe in ("riser", "wellhead", "drillstring"):
        m = lv.pipe == pipe
        if not m.any():
            continue
        j = int(np.argmax(lv.damage_per_year[m]))
        worst[pipe] = {"z_m": float(lv.z[m][j]),
                       "depth_m": float(case.water_depth - lv.z[m][j]),
                       "damage": float(lv.damage[m][j]),
                       "damage_per_year": float(lv.damage_per_year[m][j]),
                       "life_years": float(lv.life_years[m][j]),
                       "curve": str(lv.curve[m][j]), "scf": result.spots.scf[pipe]}
    required = fat.design_life * fat.safety_factor
    life = float(min(w["life_years"] for w in worst.values()))
    established = rate_established(result)
    if not established:  # no life from less than the rate window
        for w in worst.values():
            w["life_years"] = None
    summary["fatigue"] = {
        "counted_s": result.duration, "skip_s": skip, "duration_s": duration,
        "hot_spots": result.spots.count, "points_per_level": result.spots.points,
        "design_life_years": fat.design_life, "safety_factor": fat.safety_factor,
        "rate_window_s": fat.rate_window, "rate_established": established,
        "extrapolation": "damage per counted second x 365.25 x 86400 s (Miner's sum of the "
                         "counted time, residue as half cycles)",
        "required_life_years": required,
        "shortest_life_years": life if established else None,
        "acceptable": bool(life >= required) if established else None, "worst": worst,
        "most_damaged": [result.spots.label(int(i)) for i in result.top],
        "counting": "four-point rainflow (fatigue.rainflow_kernel, equal to fatpack 0.7.8 "
                    "find_rainflow_cycles), residue as half cycles",
    }
    wl = result.window_levels
    if wl is not None and established:  # the figure the live monitor gives at the end
        summary["fatigue"]["live_rate"] = {
            "window_s": result.window_s,
            "method": "closed-cycle damage of the last blocks covering fatigue.rate_window "
                      "x 365.25 x 86400 s / their time (FatigueMonitor)",
            "worst": {pipe: {"z_m": float(wl.z[m][j]),
                             "damage_per_year": float(wl.damage_per_year[m][j])}
                      for pipe in worst for m in [wl.pipe == pipe]
                      for j in [int(np.argmax(wl.damage_per_year[m]))]}}
    written.append(write_json(out / "summary.json", summary))
    if not args.no_figures:
        written.append(fatigue_figure(common.figures_dir(out) / "fatigue.png", result,
                                      fat.design_life, fat.safety_factor))
    where = max(worst, key=lambda p: float(worst[p]["damage_per_year"]))
    w = worst[where]
    if established:
        head = (f"shortest life {w['life_years']:.4g} years ({where} at {w['depth_m']:.1f} m "
                f"depth, {w['curve']}), required {required:g} years "
                f"({'OK' if life >= required else 'NOT met'})")
    else:
        head = (f"damage rate not established: {result.duration:.0f} s counted, less than "
                f"the {fat.rate_window:g} s rate window (fatigue.rate_window), so no life is "
                f"given; most damage {w['damage']:.3g} ({where} at {w['depth_m']:.1f} m "
                f"depth, {w['curve']})")
    print(f"fatigue: {head}; {result.spots.count} hot spots, {result.duration:.0f} s counted; "
          f"wrote {len(written)} files to {out}")
    return 0
