"""``drillriser watch-circle CASE.yaml --out DIR``: the operability envelope of a case.

Writes ``DIR/watch_circle.csv`` (one row per heading), ``DIR/summary.json`` and, unless
``--no-figures``, ``DIR/figures/watch_circle.png``. ``--set operability.KEY=VALUE`` sets
the circle's own settings (:class:`~drillriser_ros.assessments.operability.Operability`); every
other ``--set`` key overrides the case. Definitions: docs/operability.md.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time
from typing import Any

import numpy as np

from ..assessments import operability as op
from ..assessments import tension_advice as ta
from ..assessments import vessel_drift as vd
from ..assessments.limits import MODES, Limits
from ..case.schema import Case
from ..engine.twin import Twin
from ..errors import UserError
from ..io.case_file import check_override, load_case, parse_set_options
from ..io.tables import write_csv, write_json
from ..io.watch_circle_figure import watch_circle_figure
from ..monitors.watch_circle import centre_text
from . import common

NAME = "watch-circle"
HELP = "watch circle: drilling (yellow) and disconnect (red) limit offsets per heading"
ORDER = 35
PREFIX = "operability."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``drillriser watch-circle``."""
    common.add_case_arguments(parser)
    parser.add_argument("--headings", type=int, default=None, metavar="N",
                        help="headings per circle (default operability.headings = 36)")


def split_overrides(items: list[str]) -> tuple[dict[str, Any], dict[str, Any]]:
    """(case overrides, operability settings) of the ``--set`` items."""
    case_ov, ops = {}, {}
    overrides, typed = parse_set_options(items)
    for key, value in overrides.items():
        if key.startswith(PREFIX):
            ops[key[len(PREFIX):]] = value
        else:
            check_override(key, value, typed[key])
            case_ov[key] = value
    return case_ov, ops


def columns(circle: op.WatchCircle, drift: vd.DriftCircle | None = None) -> dict[str, Any]:
    """The columns of ``watch_circle.csv``; ``red_time_s`` and ``yellow_time_s`` are the
    times from the start of a drift-off at each heading (``drift``; NaN without it or where
    no point of disconnect is reached: ``summary.json`` says why)."""
    nan = np.full(circle.headings.size, np.nan)
    return {"heading_deg": np.round(np.degrees(circle.headings), 9),
            "drilling_limit_offset_m": circle.drilling,
            "drilling_governing": list(circle.drilling_governing),
            "non_drilling_limit_offset_m": circle.non_drilling,
            "non_drilling_governing": list(circle.non_drilling_governing),
            "red_offset_m": circle.red,
            "red_time_s": nan if drift is None else np.array([r.red_time for r in drift.runs]),
            "yellow_time_s": nan if drift is None else
            np.array([r.yellow_time for r in drift.runs])}


def _extreme(values: np.ndarray, headings: np.ndarray, fn) -> dict[str, float]:
    i = int(fn(values))
    return {"offset_m": float(values[i]), "heading_deg": float(math.degrees(headings[i]))}


def circle_summary(circle: op.WatchCircle) -> dict[str, Any]:
    """Summary entries of a circle: extremes, governing checks, zero-offset utilisation."""
    out: dict[str, Any] = {}
    for key, values, gov in (("drilling", circle.drilling, circle.drilling_governing),
                             ("connected_non_drilling", circle.non_drilling,
                              circle.non_drilling_governing),
                             ("red", circle.red, None)):
        entry: dict[str, Any] = {"min": _extreme(values, circle.headings, np.argmin),
                                 "max": _extreme(values, circle.headings, np.argmax)}
        if gov is not None:
            entry["governing_checks"] = {g: gov.count(g) for g in sorted(set(gov))}
        out[key] = entry
    out["zero_offset_utilisation"] = circle.zero_offset
    failing = {m: sorted(k for k, u in circle.zero_offset[m].items() if u >= 1.0)
               for m in MODES}
    out["failing_at_zero_offset"] = failing
    out["drift_speed_m_s"] = circle.drift_speed
    out["disconnect_time_s"] = circle.disconnect_time
    out["drift_distance_m"] = circle.drift_distance
    out["surface_current_m_s"] = list(circle.surface_current)
    out["riser_top_tension_N"] = circle.riser_top_tension
    out["dynamic_allowance"] = circle.allowance
    out["static_solves"] = circle.solves
    out["newton_iterations"] = circle.iterations
    out["failed_solves"] = circle.failures
    out["compute_time_s"] = circle.seconds
    out["mesh_nodes"] = circle.nodes
    return out


def stroke_settings(case: Case) -> dict[str, float]:
    """The settings the circle's ``stroke``, ``wellhead_moment`` and ``lmrp_connector_moment``
    checks used (docs/operability.md, "Stroke and stack moments")."""
    s, k = case.stroke, case.stack
    return {"telescopic_joint_total_m": s.telescopic_joint, "tensioner_total_m": s.tensioner,
            "margin_m": s.margin, "available_m": 0.5 * min(s.telescopic_joint, s.tensioner)
            - s.margin, "heave_amplitude_m": case.vessel.heave_amplitude,
            "tide_m": case.environment.tide, "lmrp_height_m": k.lmrp_height,
            "bop_height_m": k.bop_height, "wellhead_capacity_Nm": k.wellhead_capacity,
            "lmrp_connector_capacity_Nm": k.lmrp_connector_capacity}


def advice_summary(a: ta.TensionAdvice) -> dict[str, Any]:
    """Summary entries of the tension advisory."""
    return {"offset_m": list(a.offset), "mud_density_kg_m3": a.mud_density,
            "api_minimum_top_tension_N": a.api_minimum,
            "api_minimum_slip_ring_tension_N": a.api_slip_ring_minimum,
            "required_top_tension_N": a.required, "required_top_tension_ratio": a.required_ratio,
            "governing": a.governing, "present_top_tension_N": a.present,
            "present_top_tension_ratio": a.present_ratio, "advised_top_tension_N": a.advised,
            "present_flex_joint_angles_deg": [math.degrees(x) for x in a.angles],
            "static_solves": a.solves}


def run(args: argparse.Namespace) -> int:
    """Compute the circle and the tension advisory; write table, summary and figure."""
    case_ov, ops = split_overrides(args.overrides)
    if args.headings is not None:
        ops["headings"] = args.headings
    case = load_case(args.case, case_ov)
    settings = op.operability_from_dict(ops)
    out = common.prepare_out(args.out)
    common.require_figures(args.no_figures)
    limits = Limits()
    circle_case = op.circle_case(case, settings)
    t0 = time.perf_counter()

    def progress(done: int, total: int) -> None:
        if done == total or done % max(1, total // 4) == 0:
            print(f"watch-circle: {done}/{total} headings, {time.perf_counter() - t0:.1f} s",
                  file=sys.stderr)

    try:
        allowance = None
        if settings.dynamic_allowance:
            print(f"watch-circle: dynamic allowance from {settings.dynamic_periods:g} wave "
                  "periods at zero offset", file=sys.stderr)
            allowance = op.dynamic_allowance(circle_case, settings.dynamic_periods)
        twin = Twin(circle_case)
        circle = op.watch_circle(twin, limits, settings, allowance=allowance,
                                 progress=progress)
        offset = (case.vessel.offset_x, case.vessel.offset_y)
        advice = ta.tension_advice(twin, limits, settings, offset,
                                   case.riser.top_tension_ratio)
        drift = vd.drift_circle(twin, limits, settings, mode="drift")
    except common.ENGINE_FAILURES as exc:
        return common.engine_failure(NAME, exc)
    except ValueError as exc:  # e.g. an out-of-range ratio in set_operating
        raise UserError(str(exc)) from None
    written = [write_csv(out / "watch_circle.csv", columns(circle, drift))]
    summary = common.summary_base(NAME, case, twin)
    summary["operability"] = dataclasses.asdict(settings)
    summary["watch_circle"] = circle_summary(circle)
    summary["watch_circle"]["stroke_and_stack"] = stroke_settings(case)
    summary["tension_advice"] = advice_summary(advice)
    summary["watch_circle"]["drift_off_times"] = {
        "mode": "drift", "disconnect_time_s": drift.disconnect_time,
        "warning_time_s": drift.warning_time, "static_solves": drift.solves,
        "notes": {f"{math.degrees(r.heading):g}": r.note for r in drift.runs if r.note},
        "see": "drillriser drift-off (docs/operability.md, 'Drift-off and drive-off')"}
    if circle_case is not case:
        summary["watch_circle"]["mesh_note"] = (
            f"circle computed on its own mesh (operability.element_length = "
            f"{settings.element_length:g} m, {circle.nodes} node levels)")
    written.append(write_json(out / "summary.json", summary))
    if not args.no_figures:
        written.append(watch_circle_figure(common.figures_dir(out) / "watch_circle.png",
                                           circle, case.name))
    d = summary["watch_circle"]
    red_gov = d["connected_non_drilling"]["governing_checks"]
    # limits exceeded at zero offset: say so first, not as a circle of 0 m
    centre = [text for mode in ("connected_non_drilling", "drilling")
              if (text := centre_text(circle, mode)) is not None]
    print(f"watch-circle: {centre[0] + '; ' if centre else ''}"
          f"yellow {d['drilling']['min']['offset_m']:.1f}-"
          f"{d['drilling']['max']['offset_m']:.1f} m, red {d['red']['min']['offset_m']:.1f}-"
          f"{d['red']['max']['offset_m']:.1f} m (non-drilling limit: "
          f"{', '.join(f'{k} {v}' for k, v in red_gov.items())}) over "
          f"{circle.headings.size} headings "
          f"({circle.solves} static solves, {circle.seconds:.1f} s); wrote {len(written)} "
          f"files to {out}")
    return 0
