"""``drillriser report DIR``: the paper-style comparison of a finished sweep.

Reads the tables that ``drillriser sweep`` wrote to ``DIR`` and writes

* ``DIR/figures/comparison.png``: the nine panels (a)-(i) of the paper's Fig. 3/4, one line
  per case, and each panel on its own (``DIR/figures/<panel>.png``);
* ``DIR/report.md``: per case the maximum riser deflection and where, the maximum bending
  moment and where, the maximum von Mises stresses and the flex joint angles; for a
  ``one_at_a_time`` sweep also the change of each against the standard case.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import UserError
from ..io import report_figures
from ..io.report_figures import CaseLines
from . import common

NAME = "report"
HELP = "comparison figures and a summary table of a finished sweep"
ORDER = 41

#: Summary columns of report.md: (column, header, scale, format).
COLUMNS: tuple[tuple[str, str, float, str], ...] = (
    ("riser_deflection_max_m", "max riser deflection [m]", 1.0, ".3f"),
    ("riser_deflection_max_depth_m", "at depth [m]", 1.0, ".0f"),
    ("riser_deflection_max_over_depth", "deflection / water depth [%]", 100.0, ".2f"),
    ("riser_moment_max_Nm", "max riser moment [kN m]", 1e-3, ".1f"),
    ("riser_moment_max_depth_m", "at depth [m]", 1.0, ".0f"),
    ("riser_von_mises_max_Pa", "max riser von Mises [MPa]", 1e-6, ".1f"),
    ("riser_von_mises_max_depth_m", "at depth [m]", 1.0, ".0f"),
    ("ds_von_mises_max_Pa", "max drillstring von Mises [MPa]", 1e-6, ".1f"),
    ("upper_joint_mean_deg", "upper joint mean [deg]", 1.0, ".3f"),
    ("upper_joint_max_deg", "upper joint max [deg]", 1.0, ".3f"),
    ("lower_joint_mean_deg", "lower joint mean [deg]", 1.0, ".3f"),
    ("lower_joint_max_deg", "lower joint max [deg]", 1.0, ".3f"),
    ("lower_joint_std_deg", "lower joint std [deg]", 1.0, ".4f"),
)
#: Columns compared against the standard case of a one_at_a_time sweep.
CHANGE_COLUMNS = ("riser_deflection_max_m", "riser_moment_max_Nm", "riser_von_mises_max_Pa",
                  "ds_von_mises_max_Pa", "upper_joint_max_deg", "lower_joint_max_deg")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``drillriser report``."""
    parser.add_argument("dir", metavar="DIR", help="output directory of `drillriser sweep`")
    parser.add_argument("--no-figures", action="store_true",
                        help="write report.md only (no matplotlib needed)")


def _fmt(value: Any, scale: float, spec: str) -> str:
    try:
        v = float(value) * scale
    except (TypeError, ValueError):
        return "–"
    return "–" if not math.isfinite(v) else format(v, spec)


def _param_text(row: Any, keys: list[str], standard: Any = None) -> str:
    """``key=value, ...`` of a row; with ``standard``, only the values that differ from it."""
    parts = []
    for k in keys:
        v = row.get(k)
        if standard is not None and standard is not row and standard.get(k) == v:
            continue
        if isinstance(v, float):
            parts.append(f"{k}={v:g}")
        elif v is not None:
            parts.append(f"{k}={v}")
    return ", ".join(parts)


def markdown(meta: dict[str, Any], summary: Any) -> str:
    """The text of report.md from sweep.json and the summary table (a DataFrame)."""
    keys = list(meta.get("parameters", []))
    rows = summary.to_dict("records")
    std = rows[0] if meta.get("mode") == "one_at_a_time" and rows else None
    a = meta.get("analysis", {})
    analysis = a.get("type", "?")
    if analysis == "simulate":
        dp, wp = a.get("duration_periods"), a.get("window_periods")
        analysis += (f" ({dp:g} wave periods, last {wp:g} analysed)" if dp and wp
                     else " (the cases' own duration and window)")
    lines = [f"# Sweep `{meta.get('name', '?')}`", ""]
    if meta.get("description"):
        lines += [meta["description"].strip(), ""]
    if std is not None:
        lines += ["Parameters of the standard case in full, of the others only what differs.",
                  ""]
    lines += [f"Sweep file `{meta.get('sweep_file', '?')}`, mode `{meta.get('mode', '?')}`, "
              f"analysis {analysis}; {len(summary)} cases. Maxima are over the analysis "
              "window (static: the equilibrium); depths are below the sea surface; joint "
              "angles are inclinations from vertical.", ""]
    head = ["#", "case", "parameters", "status"] + [c[1] for c in COLUMNS] + ["wall [s]"]
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        cells = [str(r["case_index"]), str(r["label"]), _param_text(r, keys, std),
                 str(r["status"])]
        cells += [_fmt(r.get(c), s, f) for c, _h, s, f in COLUMNS]
        cells.append(_fmt(r.get("wall_time_s"), 1.0, ".1f"))
        lines.append("| " + " | ".join(cells) + " |")
    failed = [r for r in rows if r["status"] != "ok"]
    if failed:
        lines += ["", "## Failed cases", ""]
        for r in failed:
            lines.append(f"- case {r['case_index']} `{r['case_id']}` ({r['label']}; "
                         f"{_param_text(r, keys, std)}): {r['error']}")
    ok = [r for r in rows if r["status"] == "ok"]
    if std is not None and ok and ok[0]["case_index"] == 0:
        head = ["case", "max riser deflection", "max riser moment", "max riser von Mises",
                "max drillstring von Mises", "upper joint max", "lower joint max"]
        lines += ["", f"## Change against the standard case ({std['label']})", "",
                  "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for r in ok[1:]:
            cells = [str(r["label"])]
            for c in CHANGE_COLUMNS:
                try:
                    base, v = float(std[c]), float(r[c])
                    cells.append(f"{100 * (v - base) / base:+.1f} %" if base else "–")
                except (KeyError, TypeError, ValueError):
                    cells.append("–")
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def case_lines(meta: dict[str, Any], summary: Any, results: Any, series: Any) -> list[Any]:
    """One :class:`~drillriser_ros.io.report_figures.CaseLines` per finished case, in order."""
    out = []
    for r in summary.to_dict("records"):
        if r["status"] != "ok" or results is None:
            continue
        nodes = results[results["case_id"] == r["case_id"]]
        if nodes.empty:
            continue
        profiles = {c[:-4]: nodes[c].to_numpy() for c in nodes.columns if c.endswith("_max")}
        lines = CaseLines(str(r["label"]), float(r["water_depth_m"]),
                          nodes["depth_m"].to_numpy(), profiles)
        s = None if series is None else series[series["case_id"] == r["case_id"]]
        if s is not None and not s.empty and "upper_flex_joint_deg" in s:
            lines.time_s = s["window_time_s"].to_numpy()
            lines.upper_deg = s["upper_flex_joint_deg"].to_numpy()
            lines.lower_deg = s["lower_flex_joint_deg"].to_numpy()
        else:
            lines.upper_deg = np.array([float(r["upper_joint_mean_deg"])])
            lines.lower_deg = np.array([float(r["lower_joint_mean_deg"])])
        out.append(lines)
    return out


def run(args: argparse.Namespace) -> int:
    """Write report.md and the comparison figures of sweep directory ``DIR``."""
    d = Path(args.dir)
    meta_path = d / "sweep.json"
    if not meta_path.is_file():
        raise UserError(f"{d}: no sweep.json here (run `drillriser sweep ... --out {d}`)")
    try:
        # the sweep package: ~0.03 s to import, so only when a report is written
        from ..sweep.tables import read_frame
    except ImportError as exc:
        raise UserError(f"reports need pandas ({exc})") from None
    meta = json.loads(meta_path.read_text(encoding="utf-8"))
    summary = read_frame(d / "summary")
    if summary is None:
        raise UserError(f"{d}: no summary table (the sweep did not finish)")
    results, series = read_frame(d / "results"), read_frame(d / "series")
    written = []
    common.require_figures(args.no_figures)
    if not args.no_figures:
        lines = case_lines(meta, summary, results, series)
        if lines:
            written += report_figures.comparison_figures(d / "figures", lines,
                                                         f"sweep {meta.get('name', '')}")
    report = d / "report.md"
    report.write_text(markdown(meta, summary), encoding="utf-8")
    written.append(report)
    ok = int((summary["status"] == "ok").sum())
    print(f"report: {ok}/{len(summary)} cases ok; wrote {len(written)} files to {d}")
    return 0
