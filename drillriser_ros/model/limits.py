"""Operating limits of a drilling riser and the alarm logic of the live twin (pure numpy).

Every check reduces to a *utilisation* u (1.0 = at the limit) so one hysteresis rule serves
them all: WARN when u >= ``warn_fraction``, ERROR when u > 1; a level only drops once u has
fallen ``hysteresis_fraction`` below the threshold that raised it (so a value sitting on a
threshold does not flap).

Limits and their sources (see docs/ros_interface.md for the full table):

* flex-joint angles, von Mises fractions and the minimum top tension: API RP 16Q (1993),
  "Design, Selection, Operation and Maintenance of Marine Drilling Riser Systems";
* drillstring buckling: Lubinski (1950), "A study of the buckling of rotary drilling strings";
* effective tension > 0 along the riser: common practice;
* contact force per length and the wear-energy limit: project defaults (no standard; set them
  from a casing/riser wear model of the operation).

No ROS, file or plotting code here: the node (:mod:`drillriser_ros.ros.node`) feeds snapshots
in and turns the results into diagnostics.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from .config import Case
from .ends import FLEX_JOINT_BORE_HALF_LENGTH, joint_zone
from .postpro import Snapshot
from .sections import pipe_areas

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
#: Lowest allowed riser effective tension [N] (common practice: stay in tension).
MIN_EFFECTIVE_TENSION = 0.0
#: Contact force per length [N/m] (project default, no standard: a wear/heat proxy).
CONTACT_FORCE_PER_LENGTH = 5.0e3
#: Cumulative friction energy per metre of riser [J/m] (project default, no standard).
WEAR_ENERGY_PER_LENGTH = 1.0e7
#: Error of the small-rotation beam theory, relative to an exact elastica, past which the
#: model is flagged as outside its theory [-] (issue "alarms you can trust": 1 %).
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


def case_minimum_top_tension(case: Case, limits: Limits) -> tuple[float, float]:
    """(T_SRmin, T_min) [N] of ``case``'s riser, measured at the wellhead (whole riser).

    W_s is the bare riser's weight in seawater over the water depth, B_n the buoyancy
    modules' uplift (``buoyancy_factor`` of the bare weight over the buoyed length), H_m = H_w
    = water depth (no air gap in the model).
    """
    r, fl, g = case.riser, case.fluids, case.gravity
    _, a_s, _, a_i, _ = pipe_areas(r)
    length = case.water_depth
    bare = (r.density - fl.seawater_density) * a_s * g
    buoyed = max(0.0, min(r.buoyancy_top, length) - min(r.buoyancy_bottom, length))
    t_sr = minimum_slip_ring_tension(
        bare * length, r.buoyancy_factor * bare * buoyed, a_i, fl.mud_density, length,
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
    with t = e_z x d/|d| (as in :mod:`drillriser_ros.model.contact`).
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


@dataclass
class _JointWindow:
    """Running time-mean of a flex joint's slope components over a window (bounded memory)."""

    window: float
    samples: deque = field(default_factory=deque)
    sum_x: float = 0.0
    sum_y: float = 0.0
    span: float = 0.0

    def add(self, t: float, dt: float, slope: NDArray) -> None:
        self.samples.append((t, dt, float(slope[0]), float(slope[1])))
        self.sum_x += dt * float(slope[0])
        self.sum_y += dt * float(slope[1])
        self.span += dt
        while self.samples and self.samples[0][0] <= t - self.window:
            _, d0, x0, y0 = self.samples.popleft()
            self.sum_x -= d0 * x0
            self.sum_y -= d0 * y0
            self.span -= d0

    def mean_angle(self) -> float:
        """Inclination of the time-mean slope vector [rad] (NaN when empty)."""
        if self.span <= 0:
            return math.nan
        return math.atan(math.hypot(self.sum_x / self.span, self.sum_y / self.span))


def model_validity_status(snap: Snapshot, limits: Limits, previous: int = OK) -> CheckResult:
    """The ``model_validity`` check: is the answer inside the small-rotation theory?

    WARN (never ERROR: the twin still answers, with a larger error) while the largest
    inclination from vertical of the riser or the drillstring exceeds
    ``limits.model_validity_angle``, the angle past which the small-rotation beam theory
    differs by more than ``MODEL_VALIDITY_ERROR`` (1 %) from an exact elastica
    (docs/validation.md). Back to OK once the inclination has fallen
    ``hysteresis_fraction`` x the angle below it.
    """
    limit = limits.model_validity_angle
    pipes = [("riser", snap.riser.rotation[snap.riser_span], snap.z[snap.riser_span])]
    if snap.drillstring is not None:
        pipes.append(("drillstring", snap.drillstring.rotation, snap.z))
    peaks = [float(p[1].max()) for p in pipes]
    name, rot, zz = pipes[_first_largest(peaks)]
    i = int(rot.argmax())
    value = float(rot[i])
    u = value / limit
    if math.isnan(u) or u > 1.0 or (previous >= WARN and u >= 1.0 - limits.hysteresis_fraction):
        level = WARN
    else:
        level = OK
    deg = math.degrees
    z_at = float(zz[i])
    depth = snap.z[snap.riser_last % snap.z.size] - z_at

    def msg() -> str:  # made when read
        if level == WARN:
            return (f"{name} inclined {deg(value):.1f} deg at z = {z_at:.0f} m: beyond the "
                    f"{deg(limit):.1f} deg where small-rotation beam theory errs by "
                    f"{100 * MODEL_VALIDITY_ERROR:.0f} % (results less accurate)")
        return (f"largest inclination {deg(value):.1f} deg ({name}, z = {z_at:.0f} m) within "
                f"the small-rotation theory ({deg(limit):.1f} deg)")
    extra = [("riser_max_inclination_rad", peaks[0])]
    if len(pipes) > 1:
        extra.append(("drillstring_max_inclination_rad", peaks[1]))
    extra.append(("error_fraction", MODEL_VALIDITY_ERROR))
    return CheckResult("model_validity", level, value, limit, limit - value, u, "rad",
                       z_at, float(depth), msg, tuple(extra))


def _first_largest(values: list[float]) -> int:
    """Index of the largest value, the first of equals; a NaN counts as largest (as
    ``np.argmax``)."""
    best = 0
    for k in range(1, len(values)):
        if values[best] != values[best]:  # NaN
            break
        v = values[k]
        if v != v or v > values[best]:
            best = k
    return best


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


class SafetyMonitor:
    """Evaluates every alarm check of the twin from successive snapshots.

    Call :meth:`observe` after each model step (it accumulates the mean-angle windows and the
    wear energy) and :meth:`evaluate` whenever levels are wanted; the hysteresis state lives
    here so levels only change as :func:`level_from_utilisation` allows.
    """

    CHECKS = ("upper_flex_joint_angle", "upper_flex_joint_mean_angle",
              "lower_flex_joint_angle", "lower_flex_joint_mean_angle", "riser_von_mises",
              "riser_effective_tension", "top_tension", "drillstring_compression",
              "drillstring_von_mises", "contact", "contact_wear", "model_validity")

    def __init__(self, case: Case, limits: Limits, tributary: NDArray) -> None:
        self.case = case
        self.tributary = np.asarray(tributary, float)
        self.levels: dict[str, int] = dict.fromkeys(self.CHECKS, OK)
        self.wear = np.zeros(self.tributary.size)
        self._windows = {"upper": _JointWindow(limits.mean_window),
                         "lower": _JointWindow(limits.mean_window)}
        self.set_limits(limits)

    def set_limits(self, limits: Limits) -> None:
        """Adopt new limits (hysteresis state and windows are kept; window length updated)."""
        self.limits = limits
        for w in self._windows.values():
            w.window = limits.mean_window
        self.t_slip_ring_min, self.top_tension_min = case_minimum_top_tension(self.case, limits)

    def reset_wear(self) -> None:
        """Zero the cumulative wear energy (e.g. after a riser inspection)."""
        self.wear[:] = 0.0

    def observe(self, snap: Snapshot, dt: float, slip: NDArray | None = None) -> None:
        """Accumulate one step of ``dt`` [s] ending at ``snap``; ``slip`` speed per node [m/s]."""
        self._windows["upper"].add(snap.t, dt, snap.upper_joint)
        self._windows["lower"].add(snap.t, dt, snap.lower_joint)
        if slip is not None and (snap.contact_force > 0).any():
            self.wear += wear_energy_increment(snap.contact_force, slip,
                                               self.case.contact.friction, dt, self.tributary)

    def mean_joint_angles(self) -> tuple[float, float]:
        """(upper, lower) mean flex-joint angle over the window [rad]."""
        return self._windows["upper"].mean_angle(), self._windows["lower"].mean_angle()

    def evaluate(self, snap: Snapshot, riser_top_tension: float,
                 drillstring_weight: float | None = None,
                 drillstring_bending_stiffness: float | None = None) -> list[CheckResult]:
        """All checks for ``snap`` (levels updated with hysteresis).

        Parameters
        ----------
        riser_top_tension
            Riser top effective tension in use [N].
        drillstring_weight, drillstring_bending_stiffness
            Submerged weight per length [N/m] and EI [N m^2] of the drillstring (buckling).
        """
        lim = self.limits
        L = self.case.water_depth
        z = snap.z
        tributary = self.tributary
        out: list[CheckResult] = []
        mean_upper, mean_lower = self.mean_joint_angles()

        def add(name: str, value: float, limit: float, unit: str, zz: float,
                message: Callable[[], str], kind: str = "max",
                utilisation: float | None = None,
                extra: tuple[tuple[str, float], ...] | Callable[[], tuple] = ()) -> None:
            if utilisation is None:
                utilisation = value / limit if kind == "max" else (
                    limit / value if value > 0 else math.inf)
            margin = limit - value if kind == "max" else value - limit
            level = level_from_utilisation(utilisation, self.levels[name], lim.warn_fraction,
                                           lim.hysteresis_fraction)
            self.levels[name] = level
            out.append(CheckResult(name, level, float(value), float(limit), float(margin),
                                   float(utilisation), unit, float(zz), float(L - zz),
                                   message, extra))

        # The texts are made only when read (``/diagnostics`` is due): each function gets
        # the numbers it prints bound now, so a later step cannot change them.
        deg = math.degrees
        for joint, angle, mean, zz in (("upper", snap.upper_joint_angle, mean_upper, L),
                                       ("lower", snap.lower_joint_angle, mean_lower, 0.0)):
            add(f"{joint}_flex_joint_angle", angle, lim.max_flex_joint_angle, "rad", zz,
                lambda j=joint, a=angle: f"{j} flex joint {deg(a):.2f} deg (max "
                f"{deg(lim.max_flex_joint_angle):.2f} deg, {lim.mode})")
            m = 0.0 if math.isnan(mean) else mean
            add(f"{joint}_flex_joint_mean_angle", m, lim.mean_flex_joint_angle, "rad", zz,
                lambda j=joint, m=m: f"{j} flex joint mean {deg(m):.2f} deg over "
                f"{lim.mean_window:g} s (limit {deg(lim.mean_flex_joint_angle):.2f} deg, "
                f"{lim.mode})",
                extra=(("window_s", lim.mean_window),))

        vm = snap.riser.von_mises
        i = int(vm.argmax())
        ys = self.case.riser.yield_strength
        allowable = lim.von_mises_fraction * ys
        add("riser_von_mises", vm[i], allowable, "Pa", z[i],
            lambda v=float(vm[i]), zz=float(z[i]): f"riser von Mises {v / 1e6:.0f} MPa at "
            f"z = {zz:.0f} m (allowable {lim.von_mises_fraction:g} x yield = "
            f"{allowable / 1e6:.0f} MPa)",
            extra=(("yield_strength_Pa", ys), ("yield_fraction", lim.von_mises_fraction)))

        # the riser's own span: beyond it the arrays describe the housings
        span = snap.riser_span
        te_span = snap.riser.effective_tension[span]
        i = span.start + int(te_span.argmin())
        te_min = float(te_span[i - span.start])
        # utilisation 1 - (Te_min - limit) / (T_top - limit): 0 for uniform tension, 1 at limit
        t_span = max(riser_top_tension - lim.min_effective_tension, 1e-9)
        u = 1.0 - (te_min - lim.min_effective_tension) / t_span
        add("riser_effective_tension", te_min, lim.min_effective_tension, "N", z[i],
            lambda t=te_min, zz=float(z[i]): f"riser minimum effective tension {t / 1e3:.0f} "
            f"kN at z = {zz:.0f} m (must stay > {lim.min_effective_tension / 1e3:g} kN)",
            kind="min", utilisation=u, extra=(("top_tension_N", riser_top_tension),))

        t_min = self.top_tension_min
        add("top_tension", riser_top_tension, t_min, "N", L,
            lambda t=riser_top_tension: f"top tension {t / 1e3:.0f} kN vs API RP 16Q minimum "
            f"{t_min / 1e3:.0f} kN (N = {lim.tensioners}, n = {lim.tensioners_out}, R_f = "
            f"{lim.tension_reduction_factor:g})", kind="min",
            extra=(("slip_ring_tension_min_N", self.t_slip_ring_min),
                   ("tensioners", float(lim.tensioners)),
                   ("tensioners_out", float(lim.tensioners_out)),
                   ("reduction_factor", lim.tension_reduction_factor)))

        ds = snap.drillstring
        if ds is not None and drillstring_weight and drillstring_bending_stiffness:
            te_ds = ds.effective_tension
            i = int(te_ds.argmin())
            compression = max(0.0, -float(te_ds[i]))
            critical = lubinski_buckling_load(drillstring_bending_stiffness, drillstring_weight)
            add("drillstring_compression", compression, critical, "N", z[i],
                lambda c=compression, zz=float(z[i]): f"drillstring compression {c / 1e3:.1f} "
                f"kN at z = {zz:.0f} m vs Lubinski buckling load {critical / 1e3:.1f} kN",
                extra=lambda t=float(te_ds[i]): (
                    ("min_effective_tension_N", t),
                    ("compressed_length_m", float(np.sum(tributary[te_ds < 0])))))
        else:
            add("drillstring_compression", 0.0, 1.0, "N", math.nan,
                lambda: "no drillstring modelled")

        if ds is not None:
            vm_ds = ds.von_mises
            i = int(vm_ds.argmax())
            ys_ds = self.case.drillstring.yield_strength
            frac = lim.drillstring_von_mises_fraction
            allowable_ds = frac * ys_ds
            add("drillstring_von_mises", vm_ds[i], allowable_ds, "Pa", z[i],
                lambda v=float(vm_ds[i]), zz=float(z[i]): f"drillstring von Mises "
                f"{v / 1e6:.0f} MPa at z = {zz:.0f} m ({_where_text(zz, L)}; allowable "
                f"{frac:g} x yield = {allowable_ds / 1e6:.0f} MPa)",
                extra=lambda: (("yield_strength_Pa", ys_ds), ("yield_fraction", frac),
                               ("median_von_mises_Pa", float(np.median(vm_ds)))))
        else:
            add("drillstring_von_mises", 0.0, 1.0, "Pa", math.nan,
                lambda: "no drillstring modelled")

        cf = snap.contact_force
        per_len = cf / self.tributary
        i = int(per_len.argmax())
        touching = cf > 0
        any_touch = bool(touching.any())
        wear = self.wear.copy()  # the texts read this step's wear, not a later one's

        memo: dict[str, Any] = {}  # for the texts of both contact checks, made once

        def joints() -> dict[str, float]:
            if "joints" not in memo:
                memo["joints"] = flex_joint_bores(snap, tributary, wear)
            return memo["joints"]

        def length_in_contact() -> float:
            if "length" not in memo:
                memo["length"] = float(np.sum(tributary[touching]))
            return memo["length"]

        def contact_text(f: float = float(per_len[i]), zz: float = float(z[i])) -> str:
            if not any_touch:
                return "no riser-drillstring contact"
            jb = joints()
            return (f"contact {f / 1e3:.2f} kN/m at z = {zz:.0f} m ({_where_text(zz, L)}), "
                    f"{length_in_contact():.0f} m in contact; flex-joint bores: lower "
                    f"{jb['lower_flex_joint_contact_force_N'] / 1e3:.1f} kN, upper "
                    f"{jb['upper_flex_joint_contact_force_N'] / 1e3:.1f} kN")

        def contact_extra() -> tuple:
            jb = joints()
            return (("length_in_contact_m", length_in_contact()),
                    ("contact_nodes", float(np.count_nonzero(touching))),
                    ("max_contact_force_N", float(cf.max(initial=0.0))),
                    ("total_contact_force_N", float(cf.sum())),
                    ("lower_flex_joint_contact_force_N", jb["lower_flex_joint_contact_force_N"]),
                    ("upper_flex_joint_contact_force_N", jb["upper_flex_joint_contact_force_N"]))

        add("contact", per_len[i], lim.contact_force_per_length, "N/m",
            z[i] if any_touch else math.nan, contact_text, extra=contact_extra)

        j = int(wear.argmax())

        def wear_extra() -> tuple:
            jb = joints()
            return (("total_wear_energy_J", float(np.sum(wear * tributary))),
                    ("lower_flex_joint_wear_J_per_m", jb["lower_flex_joint_wear_J_per_m"]),
                    ("upper_flex_joint_wear_J_per_m", jb["upper_flex_joint_wear_J_per_m"]))

        add("contact_wear", wear[j], lim.wear_energy_per_length, "J/m",
            z[j] if wear[j] > 0 else math.nan,
            lambda w=float(wear[j]), zz=float(z[j]): f"wear indicator {w / 1e3:.1f} kJ/m "
            f"(cumulative mu N slip per metre) at z = {zz:.0f} m ({_where_text(zz, L)})",
            extra=wear_extra)

        out.append(model_validity_status(snap, lim, self.levels["model_validity"]))
        self.levels["model_validity"] = out[-1].level
        return out


def _where_text(z: float, span: float) -> str:
    """Where a height [m] lies along the drillstring's path, in words."""
    if z < 0:
        return "below the lower flex joint"
    if z > span:
        return "above the upper flex joint"
    if abs(z) <= FLEX_JOINT_BORE_HALF_LENGTH:
        return "lower flex joint"
    if abs(z - span) <= FLEX_JOINT_BORE_HALF_LENGTH:
        return "upper flex joint"
    return "in the riser"


def flex_joint_bores(snap: Snapshot, tributary: NDArray, wear: NDArray | None = None
                     ) -> dict[str, float]:
    """Contact force [N] and largest wear energy [J/m] where the drillstring bears on the
    flex-joint bores (nodes within ``FLEX_JOINT_BORE_HALF_LENGTH`` of each joint).

    The force is the sum of the contact units' normal forces over the zone (the bore's
    total side load); ``wear`` is the cumulative friction energy per metre per node.
    """
    out = {}
    z = snap.z
    for name, zj in (("lower", z[snap.riser_first]),
                     ("upper", z[snap.riser_last % z.size])):
        zone = joint_zone(z, float(zj))
        out[f"{name}_flex_joint_contact_force_N"] = float(snap.contact_force[zone].sum())
        out[f"{name}_flex_joint_wear_J_per_m"] = float(wear[zone].max()) \
            if wear is not None and zone.any() else 0.0
    return out


def twin_slip_speeds(twin: Any) -> NDArray | None:
    """Sliding speed of the drillstring on the riser wall per node of a twin [m/s].

    ``twin`` is a :class:`drillriser_ros.model.twin.Twin`; None without a drillstring.
    """
    s = twin.structure
    units = twin.forces_model.contact
    if s.pipes != 2 or units is None:
        return None
    out = np.empty(s.nodes)
    # the force model's copy of s.translational(), made once (not at every step)
    slip_speed_kernel(twin.state.u, twin.state.v, twin.forces_model.translational,
                      float(units.surface_speed), out)
    return out


@njit(cache=True, nogil=True)
def slip_speed_kernel(u: NDArray, v: NDArray, translational: NDArray, surface_speed: float,
                      out: NDArray) -> None:
    """:func:`slip_speed` per node of the pipe-in-pipe displacement and velocity vectors
    ``u``, ``v`` into ``out`` [m/s], with ``translational`` the structure's per-node riser x,
    y and drillstring x, y dofs [n, 4] (``Structure.translational()``): the same operations
    in the same order (a test holds them equal)."""
    for i in range(out.shape[0]):
        rx, ry, dx_, dy_ = (translational[i, 0], translational[i, 1], translational[i, 2],
                            translational[i, 3])
        dx = u[rx] - u[dx_]
        dy = u[ry] - u[dy_]
        vx = v[rx] - v[dx_]
        vy = v[ry] - v[dy_]
        delta = math.hypot(dx, dy)
        safe = delta if delta > 0 else 1.0
        tx = -dy / safe
        ty = dx / safe
        out[i] = abs(-(tx * vx + ty * vy) - surface_speed)
