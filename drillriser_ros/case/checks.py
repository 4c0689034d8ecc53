"""Checks of a case beyond single-field ranges, and size bounds (pure Python).

Ranges on single fields (:mod:`.schema`) cannot say that the drillstring leaves no annulus gap,
that the analysis window is longer than the run, or that an element length of 0.01 m over
2000 m asks for more memory than the machine has. The rules here do, each with a named limit:

* **cross-field**: wall thickness, annulus gap, windows, damping band, end conditions, bores,
  buoyancy, surface current, S-N curve names (:func:`check_case`);
* **sizes**: at most :data:`MAX_MESH_NODES` node levels, a time step of at least
  :data:`MIN_TIME_STEP`, and an offline run of at most :data:`MAX_RUN_STEPS` steps whose
  result arrays fit in :data:`MAX_RUN_MEMORY` bytes (:func:`check_plausible`,
  :func:`check_run_budget`).

The physical rules that need the engine's formulas (wave steepness from the dispersion
relation, the riser's tension at the wellhead) are
:func:`drillriser_ros.engine.plausibility.check_physics`. A broken rule is a
:class:`~.schema.ConfigError` naming the dotted key.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from .schema import (
    END_CONDITIONS,
    SN_CURVE_NAMES,
    SN_ENVIRONMENTS,
    TENSION_PIPES,
    Case,
    ConfigError,
    Fatigue,
    apply_overrides,
    case_to_dict,
    from_dict,
)

#: Most node levels of a mesh [-]. Measured on this project's machine (2 shared cores): the
#: static solve takes 0.2 s at 201 levels, 5.6 s at 2001 and 10.5 s at 5001, a step 2, 26 and
#: 50 ms; 20 001 levels ran 162 s and failed. 5001 keeps a case within a minute to start and
#: the live twin within real time at 0.1 s steps.
MAX_MESH_NODES = 5001
#: Memory per node level of the engine [bytes] (structure, banded matrices, work arrays:
#: 17 kB measured as RSS growth between 201 and 5001 levels; rounded up).
ENGINE_BYTES_PER_NODE = 20_000
#: Smallest time step [s]: 1e-4 s already resolves the shortest wave (1 s) 10 000 times.
MIN_TIME_STEP = 1e-4
#: Most time steps of one offline run [-] (about 3 h at 1 ms a step).
MAX_RUN_STEPS = 10_000_000
#: Largest memory an offline run may need for its results [bytes] (2 GiB).
MAX_RUN_MEMORY = 2 << 30
#: Per-step channels and per-node quantities the offline run keeps (engine/analysis.py:
#: 13 series + time + iterations every step; 8 riser + 5 drillstring quantities over the
#: analysis window).
RUN_SERIES_PER_STEP = 15
RUN_QUANTITIES_PER_NODE = 13
#: Longest case name [characters] (it labels outputs, logs and diagnostics; one line).
MAX_NAME_LENGTH = 200


def _g(value: float) -> str:
    """A number in a message: compact (4 significant digits), never 300 digits."""
    return f"{value:.4g}"


# ---------------------------------------------------------------- sizes
def mesh_nodes(case: Case) -> int:
    """Node levels the mesh of ``case`` will have (before anything is allocated)."""
    if case.mesh.elements:
        return case.mesh.elements + 1
    return max(1, math.ceil(case.water_depth / case.mesh.element_length - 1e-9)) + 1


def run_memory(nodes: int, steps: int, window_steps: int) -> int:
    """Bytes an offline run keeps: engine + per-step series + per-node window quantities."""
    return (nodes * ENGINE_BYTES_PER_NODE + steps * RUN_SERIES_PER_STEP * 8
            + window_steps * nodes * RUN_QUANTITIES_PER_NODE * 8)


def _mib(n: float) -> str:
    return f"{n / 2**20:.3g} MiB"


def check_run_budget(case: Case, steps: int, window_steps: int) -> None:
    """Refuse an offline run of ``steps`` steps (``window_steps`` analysed) that would not
    finish or not fit: at most :data:`MAX_RUN_STEPS`, results within :data:`MAX_RUN_MEMORY`.

    Raises
    ------
    ConfigError
        Naming ``time.step`` / ``time.duration_periods`` / ``time.window_periods``.
    """
    if steps > MAX_RUN_STEPS:
        raise ConfigError(
            f"time.duration_periods x environment.wave.period / time.step = {steps} steps is "
            f"more than {MAX_RUN_STEPS}: raise time.step ({_g(case.time.step)} s) or shorten "
            f"time.duration_periods ({_g(case.time.duration_periods)})")
    need = run_memory(mesh_nodes(case), steps, window_steps)
    if need > MAX_RUN_MEMORY:
        raise ConfigError(
            f"the run would need about {_mib(need)} for its results (limit "
            f"{_mib(MAX_RUN_MEMORY)}): {window_steps} analysed steps x {mesh_nodes(case)} node "
            f"levels; raise time.step ({_g(case.time.step)} s), shorten time.window_periods "
            f"({_g(case.time.window_periods)}) or coarsen the mesh")


# ---------------------------------------------------------------- the case
def check_plausible(case: Case) -> None:
    """Every rule above on a validated case (called by :func:`~.config.check_case`).

    Raises
    ------
    ConfigError
        Naming the dotted key, the value and the rule.
    """
    if len(case.name) > MAX_NAME_LENGTH or not case.name.isprintable():
        raise ConfigError(f"name: must be at most {MAX_NAME_LENGTH} printable characters "
                          f"(got {len(case.name)} characters)")
    nodes = mesh_nodes(case)
    if nodes > MAX_MESH_NODES:
        key = (f"mesh.elements = {case.mesh.elements}" if case.mesh.elements else
               f"mesh.element_length = {_g(case.mesh.element_length)} m")
        raise ConfigError(
            f"{key} gives {nodes} node levels over {_g(case.water_depth)} m, more than "
            f"{MAX_MESH_NODES} (about {_mib(nodes * ENGINE_BYTES_PER_NODE)} for the engine "
            f"alone and minutes per static solve); the finest element length here is "
            f"{_g(case.water_depth / (MAX_MESH_NODES - 1))} m")
    if case.time.step < MIN_TIME_STEP:
        raise ConfigError(f"time.step = {_g(case.time.step)} s is below the minimum "
                          f"{_g(MIN_TIME_STEP)} s")


def check_case(case: Case) -> Case:
    """Cross-field checks that single ranges cannot express; returns the case."""
    for name, pipe in (("riser", case.riser), ("drillstring", case.drillstring)):
        if pipe.wall_thickness >= pipe.outer_diameter / 2:
            raise ConfigError(
                f"{name}.wall_thickness = {pipe.wall_thickness:g} m must be less than half "
                f"of {name}.outer_diameter = {pipe.outer_diameter:g} m")
    if case.drillstring.enabled:
        riser_id = case.riser.outer_diameter - 2 * case.riser.wall_thickness
        gap = (riser_id - case.drillstring.outer_diameter) / 2
        if gap <= 0:
            raise ConfigError(
                f"drillstring.outer_diameter = {case.drillstring.outer_diameter:g} m leaves no "
                f"annulus gap: (riser ID {riser_id:g} m - drillstring OD)/2 = {gap:g} m must be "
                f"> 0 (riser ID = riser.outer_diameter - 2 riser.wall_thickness)")
    if case.time.window_periods > case.time.duration_periods:
        raise ConfigError(
            f"time.window_periods = {case.time.window_periods:g} must not exceed "
            f"time.duration_periods = {case.time.duration_periods:g}")
    if case.damping.frequency_low >= case.damping.frequency_high:
        raise ConfigError("damping.frequency_low must be below damping.frequency_high")
    if case.drillstring.end_condition not in END_CONDITIONS:
        raise ConfigError(
            f"drillstring.end_condition = {case.drillstring.end_condition!r} must be one of "
            f"{', '.join(END_CONDITIONS)}")
    if case.drillstring.enabled and case.drillstring.end_condition == "rig":
        ds = case.drillstring
        for key in ("stack_bore", "casing_bore", "diverter_bore"):
            bore = getattr(ds, key)
            if bore <= ds.outer_diameter:
                raise ConfigError(
                    f"drillstring.{key} = {bore:g} m must exceed drillstring.outer_diameter = "
                    f"{ds.outer_diameter:g} m")
    if case.drillstring.enabled:
        ds, st = case.drillstring, case.stack
        if abs(st.lmrp_height + st.bop_height - ds.stack_height) > 1e-6 * max(
                ds.stack_height, 1.0):
            raise ConfigError(
                f"stack.lmrp_height + stack.bop_height = {st.lmrp_height:g} + "
                f"{st.bop_height:g} m must equal drillstring.stack_height = "
                f"{ds.stack_height:g} m (one stack: the drillstring's bore below the lower "
                f"flex joint and the wellhead moment's lever arm)")
    if case.riser.buoyancy_factor > 0 and \
            case.riser.buoyancy_density >= case.fluids.seawater_density:
        raise ConfigError(
            f"riser.buoyancy_density = {case.riser.buoyancy_density:g} kg/m^3 must be below "
            f"fluids.seawater_density = {case.fluids.seawater_density:g} kg/m^3 for modules "
            f"to give uplift (riser.buoyancy_factor = {case.riser.buoyancy_factor:g})")
    if case.riser.buoyancy_bottom > case.riser.buoyancy_top:
        raise ConfigError("riser.buoyancy_bottom must not exceed riser.buoyancy_top")
    if case.environment.current.surface_speed + case.environment.current.wind_factor * \
            case.environment.wind.speed > 10.0:
        raise ConfigError(
            "environment.current.surface_speed + environment.current.wind_factor x "
            "environment.wind.speed exceeds 10 m/s at the surface")
    _check_fatigue(case.fatigue)
    check_plausible(case)
    return case


def _check_fatigue(fat: Fatigue) -> None:
    """S-N curve names and environments of ``fatigue.*`` must be in the DNV-RP-C203 table."""
    for part in ("riser", "wellhead", "drillstring"):
        curve = getattr(fat, f"{part}_curve")
        env = getattr(fat, f"{part}_environment")
        if curve not in SN_CURVE_NAMES:
            raise ConfigError(f"fatigue.{part}_curve = {curve!r} is not a DNV-RP-C203 curve "
                              f"(allowed: {', '.join(SN_CURVE_NAMES)})")
        if env not in SN_ENVIRONMENTS:
            raise ConfigError(f"fatigue.{part}_environment = {env!r} is not allowed "
                              f"(allowed: {', '.join(SN_ENVIRONMENTS)})")


def _check_tension_forms(data: Mapping[str, Any] | None) -> None:
    """Refuse a mapping that sets both ``<pipe>.top_tension`` and ``<pipe>.top_tension_ratio``.

    ``top_tension = 0`` counts as not set (it means "use the ratio").
    """
    if not isinstance(data, Mapping):
        return
    for pipe in TENSION_PIPES:
        sec = data.get(pipe)
        if not isinstance(sec, Mapping) or "top_tension" not in sec or \
                "top_tension_ratio" not in sec:
            continue
        try:
            newtons = float(sec["top_tension"])
        except (TypeError, ValueError):
            continue  # the type error is reported by from_dict
        if newtons != 0.0:
            raise ConfigError(
                f"{pipe}.top_tension = {sec['top_tension']!r} N and {pipe}.top_tension_ratio = "
                f"{sec['top_tension_ratio']!r} are both set: give the top tension in newtons "
                f"or as a ratio of the submerged weight, not both")


def case_from_dict(data: Mapping[str, Any] | None) -> Case:
    """Validated :class:`Case` from a nested mapping (e.g. a parsed YAML case file)."""
    _check_tension_forms(data)
    return check_case(from_dict(Case, data))


def with_overrides(case: Case, overrides: Mapping[str, Any]) -> Case:
    """A new validated case with dotted-key overrides applied (e.g. ``riser.top_tension_ratio``)."""
    data = case_to_dict(case)
    apply_overrides(data, overrides)
    return case_from_dict(data)
