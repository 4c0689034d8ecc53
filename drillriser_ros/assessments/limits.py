"""Operating limits of a drilling riser and the alarm logic of the live twin (pure numpy).

Every check reduces to a *utilisation* u (1.0 = at the limit) so one hysteresis rule serves
them all: WARN when u >= ``warn_fraction``, ERROR when u > 1; a level only drops once u has
fallen ``hysteresis_fraction`` below the threshold that raised it (so a value sitting on a
threshold does not flap).

Limits and their sources (see docs/ros_interface.md for the full table):

* flex-joint angles, von Mises fractions and the minimum top tension: API RP 16Q (1993),
  "Design, Selection, Operation and Maintenance of Marine Drilling Riser Systems";
* drillstring buckling: Lubinski (1950), "A study of the buckling of rotary drilling strings";
* effective tension > 0 along the riser: common practice (ERROR); WARN within the API RP 16Q
  §3.3 weight and buoyancy tolerances of it;
* contact force per length and the wear-energy limit: project defaults (no standard; set them
  from a casing/riser wear model of the operation).

No ROS, file or plotting code here: the node (:mod:`drillriser_ros.ros.node`) feeds snapshots
in and turns the results into diagnostics.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..case.schema import Case
from ..engine.sections import pipe_areas

# ---------------------------------------------------------------- named limits and sources
#: Mean flex-joint angle while drilling [rad]. API RP 16Q (1993): 2 deg.
DRILLING_MEAN_FLEX_JOINT_ANGLE = math.radians(2.0)
#: Maximum flex-joint angle while drilling [rad]. API RP 16Q (1993): 4 deg.
DRILLING_MAX_FLEX_JOINT_ANGLE = math.radians(4.0)
#: Available flex-joint rotation [rad] (equipment rating; 10 deg is a typical value,
#: unconfirmed: set it from the flex joint's data sheet).
AVAILABLE_ROTATION = math.radians(10.0)
#: Connected non-drilling: allowed fraction of the available rotation [-].
#: API RP 16Q (1993): 90 % of available (unconfirmed).
NON_DRILLING_ROTATION_FRACTION = 0.9
#: Allowed von Mises stress while drilling as a fraction of yield [-]. API RP 16Q (1993):
#: 0.4 sigma_y (unconfirmed).
DRILLING_VON_MISES_FRACTION = 0.4
#: Allowed von Mises stress in extreme / connected non-drilling conditions [-].
#: API RP 16Q (1993): 0.67 sigma_y (unconfirmed).
NON_DRILLING_VON_MISES_FRACTION = 0.67
#: Allowed drillstring von Mises stress as a fraction of the drill pipe's yield [-], in every
#: mode. API RP 7G designs the drill stem to a maximum allowable load of 0.9 x its tensile
#: yield (recalled, unconfirmed against the text); the riser's 0.4 (API RP 16Q) is not meant
#: for drill pipe. Bending fatigue (doglegs, rotation through a bent joint) is not checked.
DRILLSTRING_VON_MISES_FRACTION = 0.9
#: Weight tolerance factor f_wt [-]. API RP 16Q §3.3 (minimum slip-ring tension).
WEIGHT_TOLERANCE_FACTOR = 1.05
#: Buoyancy loss and tolerance factor f_bt [-]. API RP 16Q §3.3.
BUOYANCY_TOLERANCE_FACTOR = 0.96
#: Number of tensioners N [-] (assumed; API RP 16Q §3.3 leaves it to the rig).
TENSIONERS = 6
#: Tensioners that may be out of service n [-] (API RP 16Q §3.3: sudden loss of n units).
TENSIONERS_OUT = 1
#: Tension reduction factor R_f at the slip ring [-] (API RP 16Q §3.3: typically 0.9).
TENSION_REDUCTION_FACTOR = 0.9
#: Lubinski (1950) first-order buckling of a vertical string: WOB_cr = 1.94 (EI w^2)^(1/3)
#: (the factor as commonly quoted from Lubinski's paper; unconfirmed against the original).
LUBINSKI_FIRST_ORDER = 1.94
#: Lowest allowed riser effective tension [N] (common practice: stay in tension): ERROR at or
#: below it.
MIN_EFFECTIVE_TENSION = 0.0
#: The effective-tension check WARNs once the riser's lowest effective tension is less than
#: this margin above MIN_EFFECTIVE_TENSION: the tension the API RP 16Q §3.3 tolerances would
#: take at the wellhead, (f_wt - 1) W_s + (1 - f_bt) B_n (a riser 5 % heavier and its
#: buoyancy 4 % weaker than nominal). A riser tensioned to the API minimum slip-ring tension
#: keeps at least this margin at the wellhead, statically, so it is OK; a riser below it could
#: be in compression within the weight tolerances (:func:`case_effective_tension_margin`).
EFFECTIVE_TENSION_WARN_SOURCE = "API RP 16Q §3.3 weight and buoyancy tolerances"
#: Contact force per length [N/m] (project default, no standard: a wear/heat proxy).
CONTACT_FORCE_PER_LENGTH = 5.0e3
#: Cumulative friction energy per metre of riser [J/m] (project default, no standard).
WEAR_ENERGY_PER_LENGTH = 1.0e7
#: Error of the small-rotation beam theory, relative to an exact elastica, past which the
#: model is flagged as outside its theory [-] (1 %).
MODEL_VALIDITY_ERROR = 0.01
#: Largest inclination from vertical [rad] up to which that error stays below 1 %: measured
#: against an exact large-deflection elastica of the paper's 2000 m riser
#: (test/verification/test_elastica.py; table in docs/validation.md).
MODEL_VALIDITY_ANGLE_DEG = 12.8
MODEL_VALIDITY_ANGLE = math.radians(MODEL_VALIDITY_ANGLE_DEG)
#: WARN at this fraction of a limit (utilisation) [-].
WARN_FRACTION = 0.8
#: Hysteresis as a fraction of the limit (utilisation units) [-].
HYSTERESIS_FRACTION = 0.05
#: Window of the mean flex-joint angle [s] (several wave periods).
MEAN_WINDOW = 60.0

#: Diagnostic levels (the same numbers as diagnostic_msgs/DiagnosticStatus).
OK, WARN, ERROR, STALE = 0, 1, 2, 3
#: Operating modes with their own limits.
MODES = ("drilling", "connected_non_drilling")


@dataclass(frozen=True)
class Limits:
    """Alarm limits of the live twin (SI units; angles in radians)."""

    #: Operating mode: ``"drilling"`` or ``"connected_non_drilling"``.
    mode: str = "drilling"
    #: Mean flex-joint angle limit while drilling [rad].
    drilling_mean_flex_joint_angle: float = DRILLING_MEAN_FLEX_JOINT_ANGLE
    #: Instantaneous flex-joint angle limit while drilling [rad].
    drilling_max_flex_joint_angle: float = DRILLING_MAX_FLEX_JOINT_ANGLE
    #: Available flex-joint rotation [rad].
    available_rotation: float = AVAILABLE_ROTATION
    #: Allowed fraction of the available rotation when connected, not drilling [-].
    non_drilling_rotation_fraction: float = NON_DRILLING_ROTATION_FRACTION
    #: Allowed von Mises stress / yield while drilling [-].
    drilling_von_mises_fraction: float = DRILLING_VON_MISES_FRACTION
    #: Allowed von Mises stress / yield when connected, not drilling (extreme) [-].
    non_drilling_von_mises_fraction: float = NON_DRILLING_VON_MISES_FRACTION
    #: Allowed drillstring von Mises stress / drill-pipe yield [-].
    drillstring_von_mises_fraction: float = DRILLSTRING_VON_MISES_FRACTION
    #: f_wt, f_bt of the API minimum slip-ring tension [-].
    weight_tolerance_factor: float = WEIGHT_TOLERANCE_FACTOR
    buoyancy_tolerance_factor: float = BUOYANCY_TOLERANCE_FACTOR
    #: Tensioners N, out of service n [-], reduction factor R_f [-].
    tensioners: int = TENSIONERS
    tensioners_out: int = TENSIONERS_OUT
    tension_reduction_factor: float = TENSION_REDUCTION_FACTOR
    #: Lowest allowed riser effective tension [N].
    min_effective_tension: float = MIN_EFFECTIVE_TENSION
    #: Contact force per length limit [N/m].
    contact_force_per_length: float = CONTACT_FORCE_PER_LENGTH
    #: Cumulative friction energy per metre limit [J/m].
    wear_energy_per_length: float = WEAR_ENERGY_PER_LENGTH
    #: WARN at this utilisation [-]; hysteresis in utilisation units [-].
    warn_fraction: float = WARN_FRACTION
    hysteresis_fraction: float = HYSTERESIS_FRACTION
    #: Window of the mean flex-joint angle [s].
    mean_window: float = MEAN_WINDOW
    #: Largest inclination [rad] inside the small-rotation theory's 1 % error (model validity).
    model_validity_angle: float = MODEL_VALIDITY_ANGLE

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {', '.join(MODES)}, got {self.mode!r}")
        if not 0.0 < self.warn_fraction < 1.0:
            raise ValueError(f"warn_fraction must be in (0, 1), got {self.warn_fraction!r}")
        if not 0.0 <= self.hysteresis_fraction < self.warn_fraction:
            raise ValueError("hysteresis_fraction must be in [0, warn_fraction), got "
                             f"{self.hysteresis_fraction!r}")
        if not 0 <= self.tensioners_out < self.tensioners:
            raise ValueError(f"need 0 <= tensioners_out ({self.tensioners_out}) < tensioners "
                             f"({self.tensioners})")
        for name in ("drilling_mean_flex_joint_angle", "drilling_max_flex_joint_angle",
                     "available_rotation", "non_drilling_rotation_fraction",
                     "drilling_von_mises_fraction", "non_drilling_von_mises_fraction",
                     "drillstring_von_mises_fraction", "tension_reduction_factor",
                     "contact_force_per_length",
                     "wear_energy_per_length", "mean_window", "model_validity_angle"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive finite number, got {v!r}")

    @property
    def mean_flex_joint_angle(self) -> float:
        """Mean flex-joint angle limit of the current mode [rad].

        For connected non-drilling only a maximum (90 % of available rotation) is given in
        the reference table; it is used for the mean as well (an interpretation).
        """
        if self.mode == "drilling":
            return self.drilling_mean_flex_joint_angle
        return self.max_flex_joint_angle

    @property
    def max_flex_joint_angle(self) -> float:
        """Instantaneous flex-joint angle limit of the current mode [rad]."""
        if self.mode == "drilling":
            return self.drilling_max_flex_joint_angle
        return self.non_drilling_rotation_fraction * self.available_rotation

    @property
    def von_mises_fraction(self) -> float:
        """Allowed von Mises stress / yield of the current mode [-]."""
        if self.mode == "drilling":
            return self.drilling_von_mises_fraction
        return self.non_drilling_von_mises_fraction


# ---------------------------------------------------------------- closed-form limits
def minimum_slip_ring_tension(steel_weight: float, buoyancy_lift: float, inner_area: float,
                              mud_density: float, mud_height: float, seawater_density: float,
                              water_height: float, gravity: float,
                              weight_factor: float = WEIGHT_TOLERANCE_FACTOR,
                              buoyancy_factor: float = BUOYANCY_TOLERANCE_FACTOR) -> float:
    """API RP 16Q minimum slip-ring tension T_SRmin [N].

    T_SRmin = W_s f_wt - B_n f_bt + A_i (rho_m H_m - rho_w H_w) g

    Parameters
    ----------
    steel_weight
        W_s: submerged weight of the riser above the point considered [N].
    buoyancy_lift
        B_n: net lift of the buoyancy material [N].
    inner_area
        A_i: internal cross-section area of the riser [m^2].
    mud_density, seawater_density
        rho_m, rho_w [kg/m^3].
    mud_height, water_height
        H_m: drilling-fluid column to the point considered; H_w: seawater column [m].
    gravity
        g [m/s^2].
    """
    return (steel_weight * weight_factor - buoyancy_lift * buoyancy_factor
            + inner_area * (mud_density * mud_height - seawater_density * water_height) * gravity)


def minimum_top_tension(slip_ring_tension: float, tensioners: int = TENSIONERS,
                        tensioners_out: int = TENSIONERS_OUT,
                        reduction_factor: float = TENSION_REDUCTION_FACTOR) -> float:
    """API RP 16Q minimum tensioner setting T_min = T_SRmin N / (R_f (N - n)) [N]."""
    if not 0 <= tensioners_out < tensioners:
        raise ValueError(f"need 0 <= n ({tensioners_out}) < N ({tensioners})")
    return slip_ring_tension * tensioners / (reduction_factor * (tensioners - tensioners_out))


def riser_weight_and_buoyancy(case: Case) -> tuple[float, float]:
    """(W_s, B_n) [N] of ``case``'s whole riser: the bare riser's weight in seawater over the
    water depth and the buoyancy modules' uplift (``buoyancy_factor`` of the bare weight over
    the buoyed length)."""
    r, fl, g = case.riser, case.fluids, case.gravity
    _, a_s, _, _, _ = pipe_areas(r)
    length = case.water_depth
    bare = (r.density - fl.seawater_density) * a_s * g
    buoyed = max(0.0, min(r.buoyancy_top, length) - min(r.buoyancy_bottom, length))
    return bare * length, r.buoyancy_factor * bare * buoyed


def case_effective_tension_margin(case: Case, limits: Limits) -> float:
    """Margin [N] above ``limits.min_effective_tension`` below which the riser's lowest
    effective tension WARNs: (f_wt - 1) W_s + (1 - f_bt) B_n, the tension the API RP 16Q §3.3
    weight and buoyancy tolerances take at the wellhead (:data:`EFFECTIVE_TENSION_WARN_SOURCE`).

    T_SRmin less the nominal submerged weight is exactly this margin, so a riser at the API
    minimum slip-ring tension has it at the wellhead.
    """
    w_s, b_n = riser_weight_and_buoyancy(case)
    return ((limits.weight_tolerance_factor - 1.0) * w_s
            + (1.0 - limits.buoyancy_tolerance_factor) * b_n)


def effective_tension_utilisation(te_min: float, limit: float, margin: float,
                                  warn_fraction: float = WARN_FRACTION) -> float:
    """Utilisation [-] of the lowest effective tension ``te_min`` [N]: 1 at ``limit`` [N],
    ``warn_fraction`` at ``limit + margin``, linear between (and beyond: 0 at
    ``limit + margin / (1 - warn_fraction)``); ``margin`` from
    :func:`case_effective_tension_margin`."""
    return 1.0 - (1.0 - warn_fraction) * (te_min - limit) / max(margin, 1e-9)


def case_minimum_top_tension(case: Case, limits: Limits) -> tuple[float, float]:
    """(T_SRmin, T_min) [N] of ``case``'s riser, measured at the wellhead (whole riser).

    W_s and B_n from :func:`riser_weight_and_buoyancy`, H_m = H_w = water depth (no air gap
    in the model).
    """
    fl, g = case.fluids, case.gravity
    _, _, _, a_i, _ = pipe_areas(case.riser)
    length = case.water_depth
    w_s, b_n = riser_weight_and_buoyancy(case)
    t_sr = minimum_slip_ring_tension(
        w_s, b_n, a_i, fl.mud_density, length,
        fl.seawater_density, length, g, limits.weight_tolerance_factor,
        limits.buoyancy_tolerance_factor)
    return t_sr, minimum_top_tension(t_sr, limits.tensioners, limits.tensioners_out,
                                     limits.tension_reduction_factor)


def lubinski_buckling_load(bending_stiffness: float, weight_per_length: float) -> float:
    """Compression [N] at the bottom of a vertical string at first-order buckling.

    Lubinski (1950): WOB_cr = 1.94 (EI w^2)^(1/3) for EI [N m^2] and submerged weight per
    length w [N/m].
    """
    return LUBINSKI_FIRST_ORDER * (bending_stiffness * weight_per_length**2) ** (1.0 / 3.0)


def slip_speed(relative_disp: NDArray, relative_vel: NDArray, surface_speed: float) -> NDArray:
    """Sliding speed |v_s| [m/s] of the drillstring surface on the riser wall per node.

    ``relative_disp`` d = u_riser - u_ds [n, 2] [m], ``relative_vel`` its rate [n, 2] [m/s],
    ``surface_speed`` omega R of the rotating drillstring [m/s]. v_s = -t . d_dot - omega R
    with t = e_z x d/|d| (as in :mod:`drillriser_ros.engine.contact`).
    """
    d = np.asarray(relative_disp, float)
    dd = np.asarray(relative_vel, float)
    delta = np.hypot(d[:, 0], d[:, 1])
    safe = np.where(delta > 0, delta, 1.0)
    tx, ty = -d[:, 1] / safe, d[:, 0] / safe
    vs = -(tx * dd[:, 0] + ty * dd[:, 1]) - surface_speed
    return np.abs(vs)


def wear_energy_increment(normal_force: NDArray, speed: NDArray, friction: float, dt: float,
                          tributary: NDArray) -> NDArray:
    """Friction energy per metre dissipated over ``dt`` [J/m]: mu N |v_s| dt / tributary.

    ``normal_force`` [N] and ``speed`` [m/s] per node, ``tributary`` length per node [m].
    """
    return friction * np.asarray(normal_force) * np.asarray(speed) * dt / np.asarray(tributary)


# ---------------------------------------------------------------- hysteresis
def level_from_utilisation(u: float, previous: int, warn_fraction: float = WARN_FRACTION,
                           hysteresis: float = HYSTERESIS_FRACTION) -> int:
    """OK / WARN / ERROR for utilisation ``u`` given the previous level (hysteresis).

    Rising: WARN at u >= warn_fraction, ERROR at u > 1. Falling: ERROR holds until
    u < 1 - hysteresis; WARN holds until u < warn_fraction - hysteresis. NaN gives ERROR.
    """
    if math.isnan(u):
        return ERROR
    if u > 1.0:
        return ERROR
    if previous >= ERROR and u >= 1.0 - hysteresis:
        return ERROR
    if u >= warn_fraction:
        return WARN
    if previous >= WARN and u >= warn_fraction - hysteresis:
        return WARN
    return OK


class CheckResult:
    """One evaluated alarm check.

    ``message`` and ``extra`` may be given as functions of no arguments: they are then
    called the first time they are read (a live twin or a replay evaluates the checks at
    every publication for the hysteresis, and reads the text only when ``/diagnostics`` is
    due). Such a function must not depend on state that changes afterwards.
    """

    __slots__ = ("name", "level", "value", "limit", "margin", "utilisation", "unit", "z",
                 "depth", "_message", "_extra")

    def __init__(self, name: str, level: int, value: float, limit: float, margin: float,
                 utilisation: float, unit: str, z: float, depth: float,
                 message: str | Callable[[], str],
                 extra: tuple[tuple[str, float], ...] | Callable[
                     [], tuple[tuple[str, float], ...]] = ()) -> None:
        #: Check name, e.g. ``"lower_flex_joint_angle"``.
        self.name = name
        #: Level after hysteresis: OK, WARN or ERROR.
        self.level = level
        #: Value, limit and margin (limit - value for "max" checks, value - limit for "min").
        self.value = value
        self.limit = limit
        self.margin = margin
        #: Utilisation (1.0 = at the limit) [-].
        self.utilisation = utilisation
        #: Unit of value / limit / margin, e.g. ``"rad"``, ``"Pa"``, ``"N"``.
        self.unit = unit
        #: Node height of the governing value above the mudline [m] (NaN if not a node).
        self.z = z
        #: Depth of that node below the sea surface [m].
        self.depth = depth
        self._message = message
        self._extra = extra

    @property
    def message(self) -> str:
        """One line for an operator."""
        if callable(self._message):
            self._message = self._message()
        return self._message

    @property
    def extra(self) -> tuple[tuple[str, float], ...]:
        """Further (key, value) pairs, SI units in the key names."""
        if callable(self._extra):
            self._extra = tuple(self._extra())
        return self._extra

    def __reduce__(self) -> tuple:
        # pickled (a sweep's worker, a process) with its texts made: functions do not pickle
        return (CheckResult, (self.name, self.level, self.value, self.limit, self.margin,
                              self.utilisation, self.unit, self.z, self.depth, self.message,
                              self.extra))

    def __repr__(self) -> str:
        return (f"CheckResult({self.name!r}, level={self.level}, value={self.value!r}, "
                f"limit={self.limit!r}, unit={self.unit!r}, message={self.message!r})")


def model_validity_summary(riser_inclination: float, drillstring_inclination: float | None,
                           angle: float = MODEL_VALIDITY_ANGLE) -> dict[str, Any]:
    """Offline summary field of the model-validity check (see :func:`model_validity_status`).

    Inclinations [rad] are the largest of each pipe (None: no drillstring); ``angle`` [rad]
    the validity limit. ``status`` is ``"warn"`` past it, else ``"ok"``.
    """
    worst = max(riser_inclination, drillstring_inclination or 0.0)
    return {"riser_max_inclination_deg": math.degrees(riser_inclination),
            "drillstring_max_inclination_deg": None if drillstring_inclination is None
            else math.degrees(drillstring_inclination),
            "validity_angle_deg": math.degrees(angle),
            "error_fraction_at_validity_angle": MODEL_VALIDITY_ERROR,
            "status": "warn" if worst > angle else "ok"}


