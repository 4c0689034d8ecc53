"""Pieces shared by the offline commands (static, simulate, modes): arguments, case loading,
output directory, engine-failure reporting and the parts of ``summary.json`` they share.

Not a command itself (it defines no ``NAME``, so the CLI lists no such command).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import __version__
from ..case.schema import Case, ConfigError, case_to_dict
from ..engine.integrator import StepFailed
from ..engine.sections import Section
from ..engine.twin import Twin
from ..errors import UserError
from ..io import figures
from ..io.case_file import check_override, load_case, parse_set_options

#: Exceptions that mean "the engine could not solve this case" (exit code 1, one line).
ENGINE_FAILURES: tuple[type[BaseException], ...] = (StepFailed, np.linalg.LinAlgError,
                                                    FloatingPointError)


def add_case_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments every offline command takes: CASE, --set, --out, --no-figures."""
    parser.add_argument("case", metavar="CASE.yaml",
                        help="case file (YAML), e.g. config/cases/paper_2000m.yaml")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE",
                        help="override one case value by its dotted key, e.g. "
                             "--set riser.top_tension_ratio=1.4 (repeatable)")
    parser.add_argument("--out", required=True, metavar="DIR",
                        help="output directory (created if missing)")
    parser.add_argument("--no-figures", action="store_true",
                        help="write tables and summary only (no matplotlib needed)")


def checked_overrides(items: list[str], extra: Mapping[str, Any] | None = None,
                      typed: Mapping[str, str] | None = None) -> dict[str, Any]:
    """The ``--set`` items as {dotted key: value}, then ``extra`` on top, each checked on its
    own: an unknown key or a refused value is blamed on what the user typed (``--set KEY=V``,
    or ``typed[key]`` for a command's own flag, e.g. ``"--duration-periods 0"``)."""
    overrides, given = parse_set_options(items)
    overrides.update(extra or {})
    given.update(typed or {})
    for key, value in overrides.items():
        check_override(key, value, given.get(key))
    return overrides


def load(args: argparse.Namespace, extra: Mapping[str, Any] | None = None,
         typed: Mapping[str, str] | None = None) -> Case:
    """The validated case of CASE.yaml with the --set overrides, then ``extra`` on top
    (see :func:`checked_overrides` for ``typed``).

    A cross-field check that fails only because of the overrides (``--window-periods``
    longer than ``--duration-periods``) is blamed on them, not on the case file.
    """
    overrides = checked_overrides(args.overrides, extra, typed)
    try:
        return load_case(args.case, overrides)
    except ConfigError as exc:
        if not overrides:
            raise
        try:
            load_case(args.case)
        except ConfigError:
            raise exc from None  # the file is refused on its own
        _, given = parse_set_options(args.overrides)
        given.update(typed or {})
        text = str(exc).removeprefix(f"{args.case}: ")
        named = [given[k] for k in overrides if k in given and k in text] or \
            [given[k] for k in overrides if k in given]
        raise ConfigError(f"{' '.join(named)}: {text}") from None


def prepare_out(path: str) -> Path:
    """Create the output directory ``path`` and make sure files can be written in it.

    Raises
    ------
    UserError
        If the directory cannot be created or written to.
    """
    out = Path(path)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise UserError(f"--out {out}: exists and is not a directory") from None
    except OSError as exc:
        raise UserError(f"--out {out}: cannot create the directory ({exc.strerror})") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise UserError(f"--out {out}: the directory is not writable")
    try:  # os.access is not the whole story (read-only mounts, ACLs)
        fd, probe = tempfile.mkstemp(dir=out, prefix=".drillriser-probe-")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise UserError(f"--out {out}: the directory is not writable ({exc.strerror})") from None
    return out


def require_figures(no_figures: bool) -> None:
    """Fail early, with one line, when figures are wanted but matplotlib is missing."""
    if no_figures:
        return
    try:
        figures.require()
    except figures.FiguresUnavailable as exc:
        raise UserError(str(exc)) from None


def figures_dir(out: Path) -> Path:
    """``out/figures``, created."""
    d = out / "figures"
    d.mkdir(exist_ok=True)
    return d


def engine_failure(command: str, exc: BaseException) -> int:
    """Report an engine failure as one line on stderr; returns exit code 1."""
    text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    print(f"drillriser {command}: engine failure: {text}", file=sys.stderr)
    return 1


def depth(case: Case, z: NDArray) -> NDArray:
    """Depth below the sea surface [m] of heights z above the mudline [m]."""
    return case.water_depth - np.asarray(z, float)


def where(values: NDArray, z: NDArray, water_depth: float, *, lowest: bool = False
          ) -> dict[str, float]:
    """Largest (or smallest) of per-node ``values`` and its location.

    Returns ``{"value", "z_m" (height above the mudline), "depth_m" (below the surface)}``.
    """
    values = np.asarray(values, float)
    i = int(np.argmin(values) if lowest else np.argmax(values))
    return {"value": float(values[i]), "z_m": float(z[i]),
            "depth_m": float(water_depth - z[i])}


def section_summary(sec: Section) -> dict[str, float]:
    """Section properties of one pipe, names with units."""
    return {
        "outer_diameter_m": sec.outer_diameter,
        "inner_diameter_m": sec.inner_diameter,
        "area_m2": sec.area,
        "second_moment_m4": sec.second_moment,
        "bending_stiffness_Nm2": sec.bending_stiffness,
        "mass_per_length_kg_per_m": sec.mass_per_length,
        "steel_mass_per_length_kg_per_m": sec.steel_mass_per_length,
        "submerged_weight_N_per_m": sec.submerged_weight,
        "yield_strength_Pa": sec.yield_strength,
    }


def summary_base(command: str, case: Case, twin: Twin) -> dict[str, Any]:
    """Summary entries every offline command writes: software, mesh, sections, tensions, case.

    ``sections.riser.mass_per_length_kg_per_m`` is the mass used for inertia (steel, contents
    and added mass); ``steel_mass_per_length_kg_per_m`` is the steel alone.
    ``riser_buoyed`` is the riser section where buoyancy modules are fitted.
    """
    s = twin.structure
    rt = s.riser_tension
    dt = s.drillstring_tension
    sections: dict[str, Any] = {"riser": section_summary(s.riser),
                                "riser_buoyed": section_summary(s.riser_buoyed),
                                "drillstring": None}
    if s.drillstring is not None:
        sections["drillstring"] = section_summary(s.drillstring)
    tensions: dict[str, Any] = {
        "riser_top_effective_tension_N": twin.riser_top_tension,
        "riser_top_tension_ratio": rt.top_tension_ratio,
        "riser_bottom_effective_tension_N": rt.bottom_tension,
        "riser_submerged_weight_N": rt.submerged_weight_total,
        "drillstring_top_effective_tension_N": None,
        "drillstring_hook_load_N": None,
        "drillstring_top_tension_ratio": None,
        "drillstring_bottom_effective_tension_N": None,
        "drillstring_submerged_weight_N": None,
    }
    if dt is not None:
        tensions.update({
            "drillstring_top_effective_tension_N": twin.drillstring_top_tension,
            "drillstring_hook_load_N": dt.top_tension + dt.weight_on_bit,
            "drillstring_top_tension_ratio": dt.top_tension_ratio,
            "drillstring_bottom_effective_tension_N": dt.bottom_tension,
            "drillstring_submerged_weight_N": dt.submerged_weight_total,
        })
    h = np.diff(s.z)
    riser_elements = int(s.riser_span.stop - s.riser_span.start - 1)
    return {
        "software": {"name": "drillriser_ros", "version": __version__},
        "command": command,
        "case_name": case.name,
        "water_depth_m": case.water_depth,
        "drillstring_modelled": s.pipes == 2,
        "mesh": {"elements": riser_elements, "nodes": int(s.nodes),
                 "element_length_m": float(case.water_depth / riser_elements),
                 "drillstring_elements": int(s.nodes - 1),
                 "min_element_length_m": float(h.min()),
                 "max_element_length_m": float(h.max())},
        "drillstring_ends": None if s.path is None or s.pipes == 1 else {
            "end_condition": s.path.end_condition, "bottom_z_m": s.path.bottom,
            "top_z_m": s.path.top, "wellhead_z_m": s.path.wellhead},
        "annulus_gap_m": float(s.gap) if s.pipes == 2 else None,
        "sections": sections,
        "tensions": tensions,
        "case": case_to_dict(case),
    }
