"""ROS parameters of the twin node: one table of specs, converted once into dataclasses.

:data:`SPECS` lists every parameter with default, unit, range and description; the node
declares them with descriptors (ranges enforced by rclpy) and validates cross-field rules
with :func:`validate`. :func:`limits_from` and :func:`bounds_from` turn a parameter mapping
into :class:`~drillriser_ros.assessments.limits.Limits` and :class:`~.inputs.InputBounds`.
No ROS imports here, so the table is testable and documented from one place.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from ..assessments import limits as lim
from ..case import checks as plaus
from ..case.schema import Case
from ..engine import plausibility as physics
from .inputs import ALL_TOPICS, DEFAULT_TIMEOUTS, POSITION_SOURCES, InputBounds, parse_frames
from .runner import RunnerSettings


@dataclass(frozen=True)
class ParamSpec:
    """One ROS parameter of the node."""

    name: str
    default: Any
    unit: str
    description: str
    #: Closed range for numbers (None: no range).
    lo: float | None = None
    hi: float | None = None
    #: Read-only parameters can only be given at start (command line or params file).
    read_only: bool = False
    #: Allowed values of a string parameter.
    choices: tuple[str, ...] = ()

    def range_text(self) -> str:
        """The allowed range / values, for docs and refusal reasons."""
        if self.choices:
            return " | ".join(self.choices)
        if self.lo is None:
            return ""
        return f"[{self.lo:g}, {self.hi:g}]"


_EPS = 1e-6
_D = lim.MEAN_WINDOW

SPECS: tuple[ParamSpec, ...] = (
    ParamSpec("case_file", "", "", "YAML case file; empty: the paper's 2000 m case "
              "(config/cases/paper_2000m.yaml)", read_only=True),
    ParamSpec("case_overrides", [""], "", "case overrides 'dotted.key=value' (like --set)",
              read_only=True),
    ParamSpec("frame_id", "well", "", "frame of every message (wellhead origin, z up)",
              read_only=True),
    ParamSpec("hardware_id", "drillriser_twin", "", "hardware_id of every diagnostic status"),
    ParamSpec("time_step", 0.0, "s", "model time step; 0: the case's time.step (else >= 1e-4 s)",
              0.0, 5.0),
    ParamSpec("publish_rate", 10.0, "Hz", "state publication rate (joint states, profiles, "
              "markers); alarms are evaluated at this rate", 0.1, 100.0),
    ParamSpec("diagnostics_period", 1.0, "s", "regular /diagnostics period (also at once on "
              "any level change)", 0.05, 60.0),
    ParamSpec("markers.enabled", True, "", "publish riser/markers"),
    ParamSpec("markers.exaggeration", 10.0, "-", "lateral deflection scale of the markers",
              1.0, 1000.0),
    ParamSpec("solver.error_hold", 10.0, "s", "how long a failed step or a resync keeps "
              "`solver` at ERROR (a skip-ahead at WARN)", 0.0, 3600.0),
    ParamSpec("solver.lag_warn", 1.0, "s", "`solver` WARNs while the latest state is further "
              "behind the node clock than this", 0.01, 3600.0),
    ParamSpec("solver.lag_error", 5.0, "s", "`solver` is ERROR while the lag exceeds this",
              0.01, 3600.0),
    ParamSpec("solver.resync_lag", 10.0, "s", "beyond this lag the twin skips ahead: the time "
              "is dropped and the twin resynchronised at the latest inputs", 0.1, 86400.0),
    ParamSpec("solver.failures_to_resync", 5, "-", "failed steps in a row that resynchronise "
              "the twin", 1, 10000),
    ParamSpec("solver.max_flex_joint_angle_deg", 45.0, "deg", "a flex-joint angle beyond "
              "this is an absurd state: the twin is resynchronised", 1.0, 90.0),
    ParamSpec("solver.cpu_latency_us", -1, "us", "-1: leave the machine's idle states as "
              "they are; else hold a CPU wake-up latency request of this many microseconds "
              "(/dev/cpu_dma_latency, for the whole machine) while the node runs, so the "
              "engine's step after its sleep is not slowed by a deep idle state (needs write "
              "access to the device)", -1, 1_000_000, read_only=True),
    *(ParamSpec(f"inputs.{n}.timeout", DEFAULT_TIMEOUTS[n], "s",
                f"age after which {ALL_TOPICS[n]} is stale", 0.05, 86400.0)
      for n in ALL_TOPICS),
    # the vessel offset's source and the rig's drilling values
    ParamSpec("inputs.position_source", "offset", "", "where the riser top's offset comes "
              "from: vessel/offset, vessel/fix (+ vessel/imu heading, case well.* and "
              "vessel.antenna_to_riser.*) or vessel/odometry; a change resynchronises the twin "
              "at the new source's first sample", choices=tuple(POSITION_SOURCES)),
    ParamSpec("inputs.max_position_sigma", 5.0, "m", "a vessel/fix with a larger horizontal "
              "standard deviation (position covariance) is rejected", 0.01, 1000.0),
    ParamSpec("inputs.max_hook_load", 2e7, "N", "largest accepted drilling/hook_load",
              1e3, 1e9),
    ParamSpec("inputs.max_weight_on_bit", 5e6, "N", "largest accepted drilling/weight_on_bit "
              "(the case's weight-on-bit range)", 1e3, 5e6),
    ParamSpec("inputs.max_rotary_speed", 400.0, "rev/min", "largest accepted "
              "drilling/rotary_speed", 1.0, 1000.0),
    ParamSpec("inputs.min_mud_density", 800.0, "kg/m^3", "smallest accepted "
              "drilling/mud_density (oil-based muds from about 850)", 1.0, 3000.0),
    ParamSpec("inputs.max_mud_density", 2700.0, "kg/m^3", "largest accepted "
              "drilling/mud_density (heavy muds reach about 2.3 SG)", 1.0, 3000.0),
    ParamSpec("inputs.max_tensioner_load", 5e7, "N", "largest accepted riser/tensioner_load",
              1e3, 1e9),
    ParamSpec("inputs.max_measured_angle_deg", 20.0, "deg", "largest accepted angle of "
              "riser/measured/joint_states, each joint and axis", 0.1, 90.0),
    ParamSpec("inputs.operating_interval", 1.0, "s", "shortest time between two operating "
              "changes from the drilling inputs (each rebuilds the structure)", 0.0, 3600.0),
    ParamSpec("inputs.rotary_speed_step", 5.0, "rev/min", "smallest drilling/rotary_speed "
              "change applied (each resynchronises the twin)", 0.0, 1000.0),
    ParamSpec("inputs.rotary_speed_interval", 30.0, "s", "shortest time between two applied "
              "rotary speed changes", 0.0, 86400.0),
    ParamSpec("inputs.max_offset_fraction", 0.2, "-", "largest accepted vessel offset as a "
              "fraction of water depth", _EPS, 1.0),
    # above a drillship's wave-frequency heave even in a storm (single amplitudes well under
    # 10 m), low enough to reject a datum error (an antenna height, an altitude) as heave
    ParamSpec("inputs.max_heave", 15.0, "m", "largest accepted heave of the riser top, up or "
              "down (vessel/offset z, for the stroke check)", 0.1, 50.0),
    ParamSpec("inputs.max_wave_height", 30.0, "m", "largest accepted wave height H", 0.1, 30.0),
    ParamSpec("inputs.max_wave_period", 40.0, "s", "largest accepted wave period", 1.0, 40.0),
    ParamSpec("inputs.max_current_speed", 5.0, "m/s", "largest accepted surface current speed",
              0.1, 5.0),
    ParamSpec("inputs.max_wind_speed", 80.0, "m/s", "largest accepted wind speed", 1.0, 80.0),
    # physical plausibility, frames and stamps of the inputs
    ParamSpec("inputs.min_wave_period", physics.MIN_WAVE_PERIOD, "s", "shortest accepted wave "
              "period (engine/plausibility.py MIN_WAVE_PERIOD)", 0.1, 10.0),
    ParamSpec("inputs.max_wave_steepness", physics.BREAKING_STEEPNESS, "-", "largest accepted "
              "wave steepness H/L, finite-depth wavelength (breaking limit 1/7)", 0.01,
              physics.BREAKING_STEEPNESS),
    ParamSpec("inputs.max_stamp_future", 1.0, "s", "a stamp further ahead of the node clock "
              "is rejected (older than the input's timeout is rejected too)", 0.0, 3600.0),
    ParamSpec("inputs.frames", [""], "", "other accepted input frames, 'NAME X_M Y_M YAW_DEG': "
              "origin and yaw of the frame in `well` (inputs in `frame_id` always accepted)"),
    ParamSpec("inputs.jump_margin", 5.0, "m", "a vessel/offset sample further from the last "
              "one than case vessel.max_speed x elapsed time + this margin is a "
              "position-reference jump (the twin is resynchronised)", 0.0, 1e4),
    ParamSpec("inputs.reject_hold", 10.0, "s", "a rejected sample keeps `inputs` at WARN this "
              "long", 0.0, 3600.0),
    ParamSpec("alarms.mode", "drilling", "", "operating mode selecting the limits",
              choices=lim.MODES),
    ParamSpec("alarms.drilling.mean_flex_joint_angle_deg", 2.0, "deg",
              "mean flex-joint angle limit while drilling (API RP 16Q)", 0.01, 20.0),
    ParamSpec("alarms.drilling.max_flex_joint_angle_deg", 4.0, "deg",
              "instantaneous flex-joint angle limit while drilling (API RP 16Q)", 0.01, 20.0),
    ParamSpec("alarms.drilling.von_mises_fraction", lim.DRILLING_VON_MISES_FRACTION, "-",
              "allowed von Mises / yield while drilling (API RP 16Q)", 0.01, 1.0),
    ParamSpec("alarms.connected_non_drilling.available_rotation_deg", 10.0, "deg",
              "available flex-joint rotation (equipment rating)", 0.1, 30.0),
    ParamSpec("alarms.connected_non_drilling.rotation_fraction",
              lim.NON_DRILLING_ROTATION_FRACTION, "-",
              "allowed fraction of the available rotation (API RP 16Q)", 0.01, 1.0),
    ParamSpec("alarms.connected_non_drilling.von_mises_fraction",
              lim.NON_DRILLING_VON_MISES_FRACTION, "-",
              "allowed von Mises / yield, extreme / non-drilling (API RP 16Q)", 0.01, 1.0),
    ParamSpec("alarms.warn_fraction", lim.WARN_FRACTION, "-", "WARN at this fraction of a limit",
              0.05, 0.99),
    ParamSpec("alarms.hysteresis_fraction", lim.HYSTERESIS_FRACTION, "-",
              "hysteresis as a fraction of the limit", 0.0, 0.5),
    ParamSpec("alarms.mean_window", _D, "s", "window of the mean flex-joint angle", 1.0,
              3600.0),
    ParamSpec("alarms.top_tension.tensioners", lim.TENSIONERS, "-", "number of tensioners N",
              2, 64),
    ParamSpec("alarms.top_tension.tensioners_out", lim.TENSIONERS_OUT, "-",
              "tensioners assumed lost n", 0, 63),
    ParamSpec("alarms.top_tension.reduction_factor", lim.TENSION_REDUCTION_FACTOR, "-",
              "tension reduction factor R_f", 0.01, 1.0),
    ParamSpec("alarms.top_tension.weight_tolerance_factor", lim.WEIGHT_TOLERANCE_FACTOR, "-",
              "weight tolerance factor f_wt", 1.0, 2.0),
    ParamSpec("alarms.top_tension.buoyancy_tolerance_factor", lim.BUOYANCY_TOLERANCE_FACTOR, "-",
              "buoyancy loss and tolerance factor f_bt", 0.5, 1.0),
    ParamSpec("alarms.min_effective_tension", lim.MIN_EFFECTIVE_TENSION, "N",
              "lowest allowed riser effective tension", 0.0, 1e8),
    ParamSpec("alarms.contact.force_per_length", lim.CONTACT_FORCE_PER_LENGTH, "N/m",
              "contact force per length limit (project default)", 1.0, 1e8),
    ParamSpec("alarms.contact.wear_energy_per_length", lim.WEAR_ENERGY_PER_LENGTH, "J/m",
              "cumulative friction energy per metre limit (project default)", 1.0, 1e15),
    ParamSpec("alarms.drillstring.von_mises_fraction", lim.DRILLSTRING_VON_MISES_FRACTION, "-",
              "allowed drillstring von Mises / drill-pipe yield (API RP 7G 0.9, unconfirmed)",
              0.05, 1.0),
    ParamSpec("alarms.model_validity_angle_deg", lim.MODEL_VALIDITY_ANGLE_DEG, "deg",
              "inclination past which model_validity WARNs (small-rotation error > 1 %)",
              0.1, 90.0),
)

#: Operator inputs that may change live; defaults come from the case.
OPERATING: tuple[ParamSpec, ...] = (
    ParamSpec("operating.riser_top_tension_ratio", 1.2, "-",
              "riser top tension / total submerged weight", 0.5, 10.0),
    ParamSpec("operating.drillstring_top_tension_ratio", 1.0, "-",
              "drillstring hook load / submerged weight", 0.5, 10.0),
    ParamSpec("operating.weight_on_bit", 0.0, "N", "weight on bit", 0.0, 5e6),
    ParamSpec("operating.riser_top_tension", 0.0, "N",
              "riser top tension in newtons; > 0 is used instead of the ratio, 0 returns to "
              "the ratio", 0.0, 1e9),
    ParamSpec("operating.drillstring_top_tension", 0.0, "N",
              "drillstring hook load off bottom in newtons; > 0 is used instead of the "
              "ratio, 0 returns to the ratio", 0.0, 1e9),
)

SPEC_BY_NAME: dict[str, ParamSpec] = {s.name: s for s in (*SPECS, *OPERATING)}


def operating_defaults(case: Case) -> dict[str, float]:
    """Operating parameter defaults taken from ``case`` (a tension in newtons when the case
    gives one, else 0 and the ratio)."""
    return {"operating.riser_top_tension_ratio": case.riser.top_tension_ratio,
            "operating.drillstring_top_tension_ratio": case.drillstring.top_tension_ratio,
            "operating.weight_on_bit": case.drillstring.weight_on_bit,
            "operating.riser_top_tension": case.riser.top_tension,
            "operating.drillstring_top_tension": case.drillstring.top_tension}


def operating_request(p: Mapping[str, Any]) -> dict[str, float]:
    """Keyword arguments of :meth:`Twin.set_operating` from the operating parameters.

    A top tension in newtons > 0 is used instead of that string's ratio (the ratio
    parameter keeps its value and is used again once the newton value is set back to 0).
    """
    out = {"weight_on_bit": float(p["operating.weight_on_bit"])}
    for pipe in ("riser", "drillstring"):
        newtons = float(p.get(f"operating.{pipe}_top_tension", 0.0))
        if newtons > 0:
            out[f"{pipe}_top_tension"] = newtons
        else:
            out[f"{pipe}_top_tension_ratio"] = float(p[f"operating.{pipe}_top_tension_ratio"])
    return out


def defaults() -> dict[str, Any]:
    """{name: default} of :data:`SPECS` (operating ones not included)."""
    return {s.name: s.default for s in SPECS}


def limits_from(p: Mapping[str, Any]) -> lim.Limits:
    """:class:`Limits` from parameter values (degrees converted to radians here)."""
    return lim.Limits(
        mode=str(p["alarms.mode"]),
        drilling_mean_flex_joint_angle=math.radians(p["alarms.drilling.mean_flex_joint_angle_deg"]),
        drilling_max_flex_joint_angle=math.radians(p["alarms.drilling.max_flex_joint_angle_deg"]),
        available_rotation=math.radians(
            p["alarms.connected_non_drilling.available_rotation_deg"]),
        non_drilling_rotation_fraction=float(p["alarms.connected_non_drilling.rotation_fraction"]),
        drilling_von_mises_fraction=float(p["alarms.drilling.von_mises_fraction"]),
        non_drilling_von_mises_fraction=float(
            p["alarms.connected_non_drilling.von_mises_fraction"]),
        weight_tolerance_factor=float(p["alarms.top_tension.weight_tolerance_factor"]),
        buoyancy_tolerance_factor=float(p["alarms.top_tension.buoyancy_tolerance_factor"]),
        tensioners=int(p["alarms.top_tension.tensioners"]),
        tensioners_out=int(p["alarms.top_tension.tensioners_out"]),
        tension_reduction_factor=float(p["alarms.top_tension.reduction_factor"]),
        min_effective_tension=float(p["alarms.min_effective_tension"]),
        contact_force_per_length=float(p["alarms.contact.force_per_length"]),
        wear_energy_per_length=float(p["alarms.contact.wear_energy_per_length"]),
        warn_fraction=float(p["alarms.warn_fraction"]),
        hysteresis_fraction=float(p["alarms.hysteresis_fraction"]),
        mean_window=float(p["alarms.mean_window"]),
        drillstring_von_mises_fraction=float(p.get("alarms.drillstring.von_mises_fraction",
                                                   lim.DRILLSTRING_VON_MISES_FRACTION)),
        model_validity_angle=math.radians(p.get("alarms.model_validity_angle_deg",
                                                lim.MODEL_VALIDITY_ANGLE_DEG)))


def bounds_for(p: Mapping[str, Any], case: Case) -> InputBounds:
    """:class:`InputBounds` from parameter values and ``case`` (water depth, gravity, the
    well's position and the antenna's lever arm)."""
    arm = case.vessel.antenna_to_riser
    return bounds_from(p, case.water_depth, case.gravity,
                       well=(case.well.latitude, case.well.longitude),
                       antenna_to_riser=(arm.x, arm.y, arm.z))


def bounds_from(p: Mapping[str, Any], water_depth: float, gravity: float = 9.81,
                well: tuple[float, float] = (0.0, 0.0),
                antenna_to_riser: tuple[float, float, float] = (0.0, 0.0, 0.0)
                ) -> InputBounds:
    """:class:`InputBounds` from parameter values for a case of ``water_depth`` [m]."""
    d = defaults()
    g = {k: p.get(k, d[k]) for k in d}  # the rig keys may be missing from an older set
    return InputBounds(water_depth=water_depth, gravity=gravity,
                       position_source=str(g["inputs.position_source"]),
                       well_latitude=float(well[0]), well_longitude=float(well[1]),
                       antenna_to_riser=tuple(float(v) for v in antenna_to_riser),
                       max_position_sigma=float(g["inputs.max_position_sigma"]),
                       max_hook_load=float(g["inputs.max_hook_load"]),
                       max_weight_on_bit=float(g["inputs.max_weight_on_bit"]),
                       max_rotary_speed=float(g["inputs.max_rotary_speed"]),
                       min_mud_density=float(g["inputs.min_mud_density"]),
                       max_mud_density=float(g["inputs.max_mud_density"]),
                       max_tensioner_load=float(g["inputs.max_tensioner_load"]),
                       max_measured_angle=math.radians(float(
                           g["inputs.max_measured_angle_deg"])),
                       min_wave_period=float(p["inputs.min_wave_period"]),
                       max_wave_steepness=float(p["inputs.max_wave_steepness"]),
                       max_stamp_future=float(p["inputs.max_stamp_future"]),
                       well_frame=str(p["frame_id"]),
                       frames=parse_frames(p["inputs.frames"] or []),
                       max_offset_fraction=float(p["inputs.max_offset_fraction"]),
                       max_wave_height=float(p["inputs.max_wave_height"]),
                       max_wave_period=float(p["inputs.max_wave_period"]),
                       max_current_speed=float(p["inputs.max_current_speed"]),
                       max_wind_speed=float(p["inputs.max_wind_speed"]),
                       max_heave=float(g["inputs.max_heave"]))


def timeouts_from(p: Mapping[str, Any]) -> dict[str, float]:
    """{input name: timeout [s]} (a missing rig input key: its default)."""
    return {n: float(p.get(f"inputs.{n}.timeout", DEFAULT_TIMEOUTS[n])) for n in ALL_TOPICS}


def follower_settings(p: Mapping[str, Any]) -> dict[str, float]:
    """:class:`~.operating.OperatingFollower` keyword arguments (rate bounds)."""
    d = defaults()
    return {"interval": float(p.get("inputs.operating_interval",
                                    d["inputs.operating_interval"])),
            "rpm_step": float(p.get("inputs.rotary_speed_step", d["inputs.rotary_speed_step"])),
            "rpm_interval": float(p.get("inputs.rotary_speed_interval",
                                        d["inputs.rotary_speed_interval"]))}


def position_problem(p: Mapping[str, Any], case: Case) -> str | None:
    """Why the position source cannot work with ``case`` (None: it can): a fix needs the
    well's WGS-84 position."""
    if p.get("inputs.position_source") == "fix" and not case.well.is_set:
        return ("inputs.position_source = fix needs the well's WGS-84 position: give "
                "--set well.latitude=DEG --set well.longitude=DEG (both 0 means not set)")
    return None


def runner_settings_from(p: Mapping[str, Any], dt: float) -> RunnerSettings:
    """:class:`~.engine.RunnerSettings` from parameter values and the time step ``dt`` [s]."""
    return RunnerSettings(dt=float(dt), lag_warn=float(p["solver.lag_warn"]),
                          lag_error=float(p["solver.lag_error"]),
                          resync_lag=float(p["solver.resync_lag"]),
                          failures_to_resync=int(p["solver.failures_to_resync"]),
                          max_angle=math.radians(p["solver.max_flex_joint_angle_deg"]),
                          jump_margin=float(p["inputs.jump_margin"]))


def validate(p: Mapping[str, Any]) -> str | None:
    """None when the parameter set is consistent, else the reason (for a refused set).

    Checks what a single range cannot: finite numbers, ranges (again, for callers outside
    rclpy), string choices and the cross-field rules of :class:`Limits`.
    """
    for name, value in p.items():
        spec = SPEC_BY_NAME.get(name)
        if spec is None:
            continue
        if isinstance(value, float) and not math.isfinite(value):
            return f"{name} = {value!r}: must be a finite number"
        if spec.choices and value not in spec.choices:
            return f"{name} = {value!r}: must be one of {spec.range_text()}"
        if spec.lo is not None and spec.hi is not None and isinstance(value, (int, float)) \
                and not isinstance(value, bool) and not spec.lo <= value <= spec.hi:
            return f"{name} = {value!r} is out of range {spec.range_text()} {spec.unit}".rstrip()
    # the live step obeys the offline minimum (a 1e-9 s timer would only burn the CPU)
    step = p.get("time_step", 0.0)
    if isinstance(step, (int, float)) and 0.0 < step < plaus.MIN_TIME_STEP:
        return (f"time_step = {step:.3g} s: 0 (the case's step) or at least "
                f"{plaus.MIN_TIME_STEP:g} s")
    if all(k in p for k in ("solver.lag_warn", "solver.lag_error", "solver.resync_lag")) \
            and not p["solver.lag_warn"] <= p["solver.lag_error"] <= p["solver.resync_lag"]:
        return (f"solver.lag_warn ({p['solver.lag_warn']!r}) <= solver.lag_error "
                f"({p['solver.lag_error']!r}) <= solver.resync_lag ({p['solver.resync_lag']!r}) "
                f"must hold")
    if "inputs.min_mud_density" in p and "inputs.max_mud_density" in p \
            and not p["inputs.min_mud_density"] < p["inputs.max_mud_density"]:
        return (f"inputs.min_mud_density ({p['inputs.min_mud_density']!r}) < "
                f"inputs.max_mud_density ({p['inputs.max_mud_density']!r}) must hold")
    try:
        limits_from(p)
        if "inputs.frames" in p:
            parse_frames(p["inputs.frames"] or [])
    except (ValueError, KeyError) as exc:
        return str(exc)
    return None
