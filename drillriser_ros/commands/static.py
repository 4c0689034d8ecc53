"""``drillriser static CASE.yaml --out DIR``: static equilibrium under mean offset and current.

Writes ``DIR/static.csv`` (one row per node level), ``DIR/summary.json`` and, unless
``--no-figures``, ``DIR/figures/static_profiles.png``.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..assessments.limits import model_validity_summary
from ..assessments.stack import stack_moments, stack_summary
from ..assessments.stroke import stroke_reference, stroke_state, stroke_summary
from ..case.schema import Case
from ..engine.analysis import quantities, solve_static
from ..engine.postpro import PipeResponse, Snapshot
from ..io import figures
from ..io.tables import write_csv, write_json
from . import common

NAME = "static"
HELP = "static equilibrium under the mean vessel offset and current (waves off)"
ORDER = 10

#: Quantities reported with their maximum and its location in summary.json.
SUMMARY_MAXIMA = ("riser_deflection_m", "riser_rotation_rad", "riser_moment_Nm",
                  "riser_von_mises_Pa", "riser_effective_tension_N", "ds_deflection_m",
                  "ds_moment_Nm", "ds_von_mises_Pa", "contact_force_N")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``drillriser static``."""
    common.add_case_arguments(parser)


def pipe_columns(prefix: str, p: PipeResponse) -> dict[str, NDArray]:
    """Per-node columns of one pipe, names prefixed ``riser_`` or ``ds_`` and with units."""
    return {
        f"{prefix}_x_m": p.position[:, 0],
        f"{prefix}_y_m": p.position[:, 1],
        f"{prefix}_deflection_m": p.deflection,
        f"{prefix}_slope_x": p.slope[:, 0],
        f"{prefix}_slope_y": p.slope[:, 1],
        f"{prefix}_rotation_rad": p.rotation,
        f"{prefix}_effective_tension_N": p.effective_tension,
        f"{prefix}_wall_tension_N": p.wall_tension,
        f"{prefix}_moment_x_Nm": p.moment[:, 0],
        f"{prefix}_moment_y_Nm": p.moment[:, 1],
        f"{prefix}_moment_Nm": p.moment_magnitude,
        f"{prefix}_shear_x_N": p.shear[:, 0],
        f"{prefix}_shear_y_N": p.shear[:, 1],
        f"{prefix}_shear_N": np.hypot(p.shear[:, 0], p.shear[:, 1]),
        f"{prefix}_von_mises_Pa": p.von_mises,
    }


def profile_columns(snap: Snapshot, water_depth: float) -> dict[str, NDArray]:
    """Every column of ``static.csv`` (``ds_*`` only when the drillstring is modelled).

    ``*_moment_x_Nm`` is EI times the curvature of the x (east) deflection; ``*_slope_x`` is
    dw_x/dz [-]; ``riser_load_*`` is the hydrodynamic load on the riser per length.
    """
    cols: dict[str, NDArray] = {"z_m": snap.z, "depth_m": water_depth - snap.z}
    cols.update(pipe_columns("riser", snap.riser))
    cols["riser_load_x_N_per_m"] = snap.riser_load[:, 0]
    cols["riser_load_y_N_per_m"] = snap.riser_load[:, 1]
    if snap.drillstring is not None:
        cols.update(pipe_columns("ds", snap.drillstring))
    cols["contact_force_N"] = snap.contact_force
    return cols


def joint_summary(snap: Snapshot) -> dict[str, float]:
    """Flex joint angles [deg] (magnitude and x / y components) and moments [N m]."""
    return {
        "upper_deg": math.degrees(snap.upper_joint_angle),
        "lower_deg": math.degrees(snap.lower_joint_angle),
        "upper_x_deg": math.degrees(math.atan(snap.upper_joint[0])),
        "upper_y_deg": math.degrees(math.atan(snap.upper_joint[1])),
        "lower_x_deg": math.degrees(math.atan(snap.lower_joint[0])),
        "lower_y_deg": math.degrees(math.atan(snap.lower_joint[1])),
        "upper_moment_Nm": snap.upper_joint_moment,
        "lower_moment_Nm": snap.lower_joint_moment,
    }


def stroke_and_stack(case: Case, snap: Snapshot) -> dict[str, Any]:
    """``stroke`` (telescopic joint and tensioners, with ``vessel.heave_amplitude`` added
    both ways and ``environment.tide``) and ``stack`` (wellhead and LMRP-connector moments)
    entries of a summary for one riser state (docs/operability.md)."""
    ref = stroke_reference(case, snap.z, snap.riser_span)
    return {"stroke": stroke_summary(stroke_state(snap, ref)),
            "stack": stack_summary(case, stack_moments(case, snap),
                                   float(snap.riser.effective_tension[snap.riser_first]))}


def static_summary(case: Case, snap: Snapshot) -> dict[str, Any]:
    """Static entries of summary.json: flex joints and maxima with their location, stroke and
    stack moments."""
    q = quantities(snap)
    maxima = {k: common.where(q[k], snap.z, case.water_depth) for k in SUMMARY_MAXIMA
              if k in q}
    ds = snap.drillstring
    return {"flex_joints": joint_summary(snap), "maxima": maxima,
            "vessel_offset_m": [float(v) for v in snap.vessel_offset],
            "contact_nodes": int(np.count_nonzero(snap.contact_force)),
            "model_validity": model_validity_summary(
                float(snap.riser.rotation[snap.riser_span].max()),
                None if ds is None else float(ds.rotation.max())),
            **stroke_and_stack(case, snap)}


def stroke_text(summary: dict[str, Any]) -> str:
    """``stroke 3.27 m down of 9.41 m (set-down 3.27 m), wellhead 2.75 / 7.80 MN m`` from a
    summary's ``stroke`` and ``stack`` entries."""
    s, k = summary["stroke"], summary["stack"]
    device, _, direction = s["governing"].rpartition("_")
    room = s[f"{device}_available_m"]
    demand = s["down_stroke_m"] if direction == "down" else s["up_stroke_m"]
    return (f"stroke {demand:.2f} m {direction} of {room:.2f} m (set-down "
            f"{s['set_down_m']:.2f} m), wellhead {k['wellhead_moment_Nm'] / 1e6:.2f} / "
            f"{k['wellhead_capacity_Nm'] / 1e6:.2f} MN m")


def run(args: argparse.Namespace) -> int:
    """Solve the static equilibrium and write table, summary and figure."""
    case = common.load(args)
    out = common.prepare_out(args.out)
    common.require_figures(args.no_figures)
    try:
        twin, snap = solve_static(case)
    except common.ENGINE_FAILURES as exc:
        return common.engine_failure(NAME, exc)
    written = [write_csv(out / "static.csv", profile_columns(snap, case.water_depth))]
    summary = common.summary_base(NAME, case, twin)
    summary.update(static_summary(case, snap))
    written.append(write_json(out / "summary.json", summary))
    if not args.no_figures:
        written.append(figures.static_figure(common.figures_dir(out) / "static_profiles.png",
                                             snap, case.water_depth, case.name, case=case))
    m = summary["maxima"]["riser_deflection_m"]
    j = summary["flex_joints"]
    print(f"static: max riser deflection {m['value']:.4g} m at {m['depth_m']:.1f} m depth, "
          f"flex joints upper {j['upper_deg']:.3f} deg / lower {j['lower_deg']:.3f} deg; "
          f"{stroke_text(summary)}; wrote {len(written)} files to {out}")
    return 0
