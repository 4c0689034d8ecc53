"""``drillriser modes CASE.yaml --out DIR``: natural frequencies and mode shapes.

Modal analysis about the static equilibrium (closed contacts enter as springs, see
:mod:`drillriser_ros.engine.modal`). Writes ``DIR/modes.csv``, ``DIR/mode_shapes.csv``,
``DIR/summary.json`` and ``DIR/figures/mode_shapes.png`` (first six shapes).
"""

from __future__ import annotations

import argparse
from typing import Any

from numpy.typing import NDArray

from ..engine.modal import Modes, modal_analysis
from ..engine.twin import Twin
from ..errors import UserError
from ..io import figures
from ..io.tables import write_csv, write_json
from . import common

NAME = "modes"
HELP = "natural frequencies and mode shapes about the static equilibrium"
ORDER = 30

#: Default number of modes (the lowest ones).
DEFAULT_COUNT = 20


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``drillriser modes``."""
    common.add_case_arguments(parser)
    parser.add_argument("--count", type=int, default=DEFAULT_COUNT, metavar="N",
                        help=f"number of modes, lowest first (default {DEFAULT_COUNT})")


def mode_columns(modes: Modes) -> dict[str, Any]:
    """Columns of ``modes.csv``: mode (1-based), frequency_hz, period_s, dominant_pipe,
    riser_energy_fraction."""
    n = modes.frequency.size
    return {"mode": list(range(1, n + 1)), "frequency_hz": modes.frequency,
            "period_s": modes.period, "dominant_pipe": list(modes.dominant_pipe),
            "riser_energy_fraction": modes.riser_energy_fraction}


def shape_columns(modes: Modes, water_depth: float) -> dict[str, NDArray]:
    """Columns of ``mode_shapes.csv``: z_m, depth_m, then per mode k ``mode_k_riser_x``,
    ``mode_k_riser_y`` (and ``mode_k_ds_x``, ``mode_k_ds_y`` with the drillstring);
    displacements normalised to a largest value of 1 per mode [-]."""
    cols: dict[str, NDArray] = {"z_m": modes.z, "depth_m": water_depth - modes.z}
    for k in range(modes.frequency.size):
        cols[f"mode_{k + 1}_riser_x"] = modes.riser_shape[k, :, 0]
        cols[f"mode_{k + 1}_riser_y"] = modes.riser_shape[k, :, 1]
        if modes.drillstring_shape is not None:
            cols[f"mode_{k + 1}_ds_x"] = modes.drillstring_shape[k, :, 0]
            cols[f"mode_{k + 1}_ds_y"] = modes.drillstring_shape[k, :, 1]
    return cols


def run(args: argparse.Namespace) -> int:
    """Compute the modes and write tables, summary and figure."""
    if args.count < 1:
        raise UserError(f"--count must be at least 1, got {args.count}")
    case = common.load(args)
    out = common.prepare_out(args.out)
    common.require_figures(args.no_figures)
    try:
        twin = Twin(case, start_static=True)
        modes = modal_analysis(case, count=args.count, twin=twin)
    except common.ENGINE_FAILURES as exc:
        return common.engine_failure(NAME, exc)
    written = [write_csv(out / "modes.csv", mode_columns(modes)),
               write_csv(out / "mode_shapes.csv", shape_columns(modes, case.water_depth))]
    summary = common.summary_base(NAME, case, twin)
    summary["modes"] = [
        {"mode": k + 1, "frequency_hz": float(modes.frequency[k]),
         "period_s": float(modes.period[k]), "dominant_pipe": modes.dominant_pipe[k],
         "riser_energy_fraction": float(modes.riser_energy_fraction[k])}
        for k in range(modes.frequency.size)]
    summary["modes_requested"] = args.count
    written.append(write_json(out / "summary.json", summary))
    if not args.no_figures:
        written.append(figures.mode_shapes_figure(common.figures_dir(out) / "mode_shapes.png",
                                                  modes, case.water_depth, case.name))
    f = modes.frequency
    print(f"modes: {f.size} modes, first {f[0]:.4g} Hz (T = {modes.period[0]:.4g} s); "
          f"wrote {len(written)} files to {out}")
    return 0
