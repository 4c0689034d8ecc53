"""``drillriser drift-off CASE.yaml --out DIR``: drift-off (or drive-off) circles in time.

For each heading, the vessel drifts (thrusters off) or drives off (full thrust) from the
case's vessel offset with the weather along that heading; the point of disconnect (POD) is
the first connected-non-drilling limit reached, red is ``operability.disconnect_time``
before it and yellow ``operability.warning_time`` before red
(:mod:`drillriser_ros.assessments.vessel_drift`; docs/operability.md, "Drift-off and
drive-off"). Writes ``drift_off.csv`` (one row per heading), ``summary.json`` and, unless
``--no-figures``, ``figures/drift_off_history.png`` (the heading with the earliest POD)
and ``figures/drift_off_circle.png``. Everything is written into a temporary directory
beside ``DIR`` and moved into ``DIR`` at the end, so a failed run leaves nothing half
written.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import shutil
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from ..assessments import operability as op
from ..assessments import vessel_drift as vd
from ..assessments.limits import Limits
from ..engine.twin import Twin
from ..errors import UserError
from ..io.case_file import load_case
from ..io.drift_off_figure import drift_history_figure, drift_polar_figure
from ..io.progress import ProgressBar
from ..io.tables import write_csv, write_json
from . import common
from .watch_circle import split_overrides

NAME = "drift-off"
HELP = "drift-off / drive-off circles in time: point of disconnect, red and yellow per heading"
ORDER = 36


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``drillriser drift-off``."""
    common.add_case_arguments(parser)
    parser.add_argument("--mode", choices=vd.MODES, default="drift",
                        help="drift: thrusters off (default); drive: full thrust "
                             "(vessel.max_thrust) along each heading")
    parser.add_argument("--headings", type=int, default=None, metavar="N",
                        help="headings (default operability.headings = 36)")
    parser.add_argument("--dynamic", action="store_true",
                        help="also step a twin along the path of the heading with the "
                             "earliest POD and report its own POD (the statics along the "
                             "path are not on the safe side in a fast drive-off)")


def columns(circle: vd.DriftCircle) -> dict[str, Any]:
    """The columns of ``drift_off.csv`` (NaN times and offsets where no POD is reached)."""
    runs = circle.runs
    return {"heading_deg": np.round(np.degrees(circle.headings), 9),
            "mode": [r.mode for r in runs],
            "pod_time_s": np.array([r.pod_time for r in runs]),
            "pod_offset_m": np.array([r.pod_offset for r in runs]),
            "governing": [r.governing for r in runs],
            "red_time_s": np.array([r.red_time for r in runs]),
            "red_offset_m": np.array([r.red_offset for r in runs]),
            "yellow_time_s": np.array([r.yellow_time for r in runs]),
            "yellow_offset_m": np.array([r.yellow_offset for r in runs])}


def _finite_extreme(runs: tuple[vd.DriftOff, ...], key: str, fn) -> dict[str, float] | None:
    vals = [(getattr(r, key), r.heading) for r in runs if math.isfinite(getattr(r, key))]
    if not vals:
        return None
    v, h = fn(vals, key=lambda p: p[0])
    return {"value": float(v), "heading_deg": float(math.degrees(h))}


def drift_summary(circle: vd.DriftCircle, case) -> dict[str, Any]:
    """The ``drift_off`` entry of ``summary.json``."""
    runs = circle.runs
    gov = [r.governing for r in runs]
    worst = circle.worst()
    out: dict[str, Any] = {
        "mode": circle.mode, "start_offset_m": [float(x) for x in circle.start],
        "method": "vessel drift along each heading with the weather along it; the riser's "
                  "horizontal force and the checks from static solves on a grid along the "
                  "track (statics along the path), RK4 at a fixed step",
        "disconnect_time_s": circle.disconnect_time, "warning_time_s": circle.warning_time,
        "horizon_s": circle.horizon, "time_step_s": circle.time_step,
        "hull": {"mass_plus_added_mass_kg": circle.loads.mass,
                 "wind_factor_kg_per_m": circle.loads.wind,
                 "wind_speed_m_s": circle.loads.wind_speed,
                 "current_factor_kg_per_m": circle.loads.current,
                 "current_speed_m_s": circle.loads.current_speed,
                 "wave_drift_plus_thrust_N": circle.loads.steady,
                 "air_density_kg_m3": vd.AIR_DENSITY},
        "vessel": {k: getattr(case.vessel, k) for k in (
            "mass", "added_mass", "wind_area", "wind_coefficient", "current_area",
            "current_coefficient", "wave_drift_coefficient", "max_thrust")},
        "governing_checks": {g: gov.count(g) for g in sorted(set(gov))},
        "worst_heading_deg": float(math.degrees(worst.heading)),
        "notes": {f"{math.degrees(r.heading):g}": r.note for r in runs if r.note},
        "static_solves": circle.solves, "newton_iterations": circle.iterations,
        "grid_time_s": circle.grid_seconds, "integration_time_s": circle.integration_seconds,
        "riser_cross_track_force_ratio": circle.cross_ratio,
    }
    for key in ("pod_time", "pod_offset", "red_time", "red_offset", "yellow_time",
                "yellow_offset"):
        out[key] = {"min": _finite_extreme(runs, key, min),
                    "max": _finite_extreme(runs, key, max)}
    return out


def move_into(tmp: Path, out: Path) -> None:
    """Move the files written in ``tmp`` into ``out`` (created; each file replaced
    atomically), then remove ``tmp``."""
    if not out.exists():
        os.replace(tmp, out)
        return
    for src in sorted(tmp.rglob("*")):
        dst = out / src.relative_to(tmp)
        if src.is_dir():
            dst.mkdir(exist_ok=True)
        else:
            os.replace(src, dst)
    shutil.rmtree(tmp, ignore_errors=True)


def run(args: argparse.Namespace) -> int:
    """Compute the circles; write table, summary and figures."""
    case_ov, ops = split_overrides(args.overrides)
    if args.headings is not None:
        ops["headings"] = args.headings
    case = load_case(args.case, case_ov)
    settings = op.operability_from_dict(ops)
    common.require_figures(args.no_figures)
    existed = Path(args.out).exists()
    out = common.prepare_out(args.out)
    try:
        return _write(args, case, settings, out)
    except BaseException:
        if not existed and out.is_dir() and not any(out.iterdir()):
            out.rmdir()  # nothing of a failed run is left behind
        raise


def _write(args: argparse.Namespace, case, settings: op.Operability, out: Path) -> int:
    bar = ProgressBar(0.0, label=f"{NAME} ({args.mode}, statics per heading)")
    try:
        twin = Twin(op.circle_case(case, settings))
        circle = vd.drift_circle(twin, Limits(), settings, mode=args.mode, progress=bar)
    except common.ENGINE_FAILURES as exc:
        bar.close(summary=False)
        if not any(out.iterdir()):
            out.rmdir()
        return common.engine_failure(NAME, exc)
    except ValueError as exc:
        bar.close(summary=False)
        raise UserError(str(exc)) from None
    bar.close(summary=False)
    check = None
    if args.dynamic:
        worst = circle.worst()
        print(f"{NAME}: dynamic check along {math.degrees(worst.heading):.0f} deg "
              f"({worst.time[-1]:.0f} s of the path)", file=sys.stderr)
        try:
            check = vd.dynamic_check(op.circle_case(case, settings), worst, Limits(),
                                     circle.start)
        except common.ENGINE_FAILURES as exc:
            if not any(out.iterdir()):
                out.rmdir()
            return common.engine_failure(NAME, exc)
    tmp = Path(tempfile.mkdtemp(dir=out.resolve().parent, prefix=f".{out.name}.drift-off-"))
    try:
        written = [write_csv(tmp / "drift_off.csv", columns(circle))]
        summary = common.summary_base(NAME, case, twin)
        summary["operability"] = dataclasses.asdict(settings)
        summary["drift_off"] = drift_summary(circle, case)
        if check is not None:
            summary["drift_off"]["dynamic_check"] = {
                "heading_deg": math.degrees(check.heading), "pod_time_s": check.pod_time,
                "pod_offset_m": check.pod_offset, "governing": check.governing,
                "static_pod_time_s": check.static_pod_time,
                "largest_difference_before_the_static_pod": check.largest_difference,
                "time_steps": check.steps, "check_interval_s": check.sample}
        written.append(write_json(tmp / "summary.json", summary))
        if not args.no_figures:
            fig = common.figures_dir(tmp)
            written.append(drift_history_figure(fig / "drift_off_history.png",
                                                circle.worst(), case.name))
            written.append(drift_polar_figure(fig / "drift_off_circle.png", circle,
                                              case.name))
        move_into(tmp, out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    d = summary["drift_off"]
    n = len(circle.runs)
    reached = sum(math.isfinite(r.pod_time) for r in circle.runs)
    if reached == 0:
        text = (f"no point of disconnect within {settings.drift_horizon:g} s at any of the "
                f"{n} headings")
    else:
        text = (f"POD {d['pod_time']['min']['value']:.0f}-{d['pod_time']['max']['value']:.0f}"
                f" s at {d['pod_offset']['min']['value']:.1f}-"
                f"{d['pod_offset']['max']['value']:.1f} m "
                f"({', '.join(f'{k} {v}' for k, v in d['governing_checks'].items())}); red "
                f"{d['red_offset']['min']['value']:.1f}-{d['red_offset']['max']['value']:.1f}"
                f" m, yellow {d['yellow_offset']['min']['value']:.1f}-"
                f"{d['yellow_offset']['max']['value']:.1f} m")
        if reached < n:
            text += f"; {n - reached} of {n} headings without a POD (summary notes)"
    if check is not None:
        dyn = (f"POD {check.pod_time:.0f} s at {check.pod_offset:.1f} m ({check.governing})"
               if math.isfinite(check.pod_time) else "no POD along the path")
        text += (f"; dynamic check at {math.degrees(check.heading):.0f} deg: {dyn} against "
                 f"the static {check.static_pod_time:.0f} s")
    print(f"{NAME} ({args.mode}): {text} ({circle.solves} static solves, "
          f"{circle.grid_seconds + circle.integration_seconds:.1f} s); wrote "
          f"{len(written)} files to {out}")
    return 0
