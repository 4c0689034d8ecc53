"""``drillriser viv CASE.yaml --out DIR``: vortex-induced vibration screening.

Modes about the static equilibrium (enough of them to pass the highest shedding frequency)
screened against the case's current profile (:mod:`drillriser_ros.assessments.viv`). Writes
``DIR/viv.csv`` (one row per riser cross-flow mode), ``DIR/viv_profile.csv`` (current,
diameter, shedding frequency and VIV damage rate along the depth), ``DIR/summary.json`` and
``DIR/figures/viv.png``.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from ..assessments.viv import VivScreening, screen, screening_modes
from ..engine.twin import Twin
from ..errors import UserError
from ..io.fatigue_figures import viv_figure
from ..io.tables import write_csv, write_json
from . import common

NAME = "viv"
HELP = "vortex-induced vibration screening: power-in lengths of the modes in the current"
ORDER = 45


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``drillriser viv``."""
    common.add_case_arguments(parser)
    parser.add_argument("--rerun", metavar="FILE.rrd",
                        help="also write the power-in regions on the riser for the Rerun "
                             "viewer (open with `rerun FILE.rrd`)")


def viv_columns(s: VivScreening) -> dict[str, Any]:
    """Columns of ``viv.csv``: mode (1-based index in the modal analysis), frequency_hz,
    power_in_fraction, excited, reduced_velocity_max, then power_in_length_m, rank,
    power_in_speed_m_s, amplitude_m, time_share, damage_rate_per_year (the mode alone at the
    screening amplitude), outside_method (why the screening does not support that mode's
    result, '' when it does)."""
    return {"mode": s.mode_index + 1, "frequency_hz": s.frequency,
            "power_in_fraction": s.power_in_fraction, "excited": s.excited,
            "reduced_velocity_max": s.reduced_velocity_max,
            "power_in_length_m": s.power_in_length, "rank": s.rank,
            "power_in_speed_m_s": s.power_in_speed, "amplitude_m": s.amplitude,
            "time_share": s.time_share, "damage_rate_per_year": s.mode_damage_rate,
            "outside_method": list(s.outside_reason)}


def profile_columns(s: VivScreening, water_depth: float) -> dict[str, Any]:
    """Columns of ``viv_profile.csv``: z_m, depth_m, current_speed_m_s, diameter_m,
    shedding_frequency_hz, damage_rate_per_year."""
    return {"z_m": s.z, "depth_m": water_depth - s.z, "current_speed_m_s": s.speed,
            "diameter_m": s.diameter, "shedding_frequency_hz": s.shedding_frequency,
            "damage_rate_per_year": s.damage_rate}


def run(args: argparse.Namespace) -> int:
    """Screen the case and write tables, summary and figure."""
    case = common.load(args)
    out = common.prepare_out(args.out)
    common.require_figures(args.no_figures)
    try:
        twin = Twin(case, start_static=True)
        modes = screening_modes(case, twin)
    except common.ENGINE_FAILURES as exc:
        return common.engine_failure(NAME, exc)
    s = screen(case, modes, twin.sea.current)
    rrd = None
    if args.rerun:
        # the Rerun recording: ~0.03 s to import, so only when --rerun asks for it
        from ..io.rerun.spec import RerunUnavailable, require_rerun
        from ..io.rerun.viv import write_viv_rrd

        try:
            require_rerun()
        except RerunUnavailable as exc:
            raise UserError(f"--rerun: {exc}") from None
        rrd = write_viv_rrd(args.rerun, s, twin.snapshot().riser.position, twin.sea.current)
    written = [write_csv(out / "viv.csv", viv_columns(s)),
               write_csv(out / "viv_profile.csv", profile_columns(s, case.water_depth))]
    summary = common.summary_base(NAME, case, twin)
    order = s.excited_order
    v = case.viv
    summary["viv"] = {
        "strouhal": v.strouhal, "lock_in_band": v.lock_in_band,
        "min_power_in_fraction": v.min_power_in_fraction,
        "amplitude_ratio": v.amplitude_ratio,
        "modes_computed": int(modes.frequency.size),
        "highest_mode_frequency_hz": float(modes.frequency[-1]),
        "cross_flow_modes": int(s.frequency.size),
        "max_shedding_frequency_hz": float(s.shedding_frequency.max()),
        "max_current_speed_m_s": float(s.speed.max()),
        "excited": [{"mode": int(s.mode_index[j] + 1), "frequency_hz": float(s.frequency[j]),
                     "rank": int(s.rank[j]), "power_in_fraction": float(s.power_in_fraction[j]),
                     "power_in_speed_m_s": float(s.power_in_speed[j]),
                     "amplitude_m": float(s.amplitude[j]),
                     "time_share": float(s.time_share[j]),
                     "damage_rate_per_year": float(s.mode_damage_rate[j]),
                     "outside_method": s.outside_reason[j]} for j in order],
        # no damage rate (null) where an excited mode is outside the screening method
        "within_screening_method": s.within_method,
        "screening_caveat": s.caveat(),
        "max_damage_rate_per_year": s.max_damage_rate if s.within_method else None,
        "max_damage_rate_depth_m": (float(case.water_depth - s.z[int(np.argmax(s.damage_rate))])
                                    if s.within_method else None),
        "model": "screening (power-in lengths, A/D amplitude, time sharing); not SHEAR7",
    }
    written.append(write_json(out / "summary.json", summary))
    if rrd is not None:
        written.append(rrd)
    if not args.no_figures:
        written.append(viv_figure(common.figures_dir(out) / "viv.png", s, case.water_depth,
                                  case.name))
    if order.size:
        j = order[0]
        head = (f"{order.size} modes likely excited, first mode {s.mode_index[j] + 1} "
                f"({s.frequency[j]:.4g} Hz, power-in {100 * s.power_in_fraction[j]:.0f} % at "
                f"{s.power_in_speed[j]:.2f} m/s); "
                + (f"screening damage rate {s.max_damage_rate:.3g}/year" if s.within_method
                   else f"no damage rate: {s.caveat()}"))
    else:
        head = (f"no mode excited (highest shedding frequency "
                f"{s.shedding_frequency.max():.4g} Hz)")
    print(f"viv: {head}; {s.frequency.size} cross-flow modes screened; wrote {len(written)} "
          f"files to {out}")
    return 0
