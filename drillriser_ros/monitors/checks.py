"""The live twin's alarm checks, one small class each (a table the safety monitor runs).

Each check is a small object with one job, as a ``DiagnosticTask`` of ROS's
``diagnostic_updater``: :meth:`Check.run` turns one evaluation's :class:`CheckInputs` and the
check's previous level into its :class:`CheckResult`. :data:`CHECK_TABLE` lists them in the
order of the results; :class:`~drillriser_ros.monitors.safety.SafetyMonitor` holds the state
(windows, wear, levels) and runs the table. A new check is one new class and one entry in the
table. The formulas, named limits and levels are :mod:`drillriser_ros.assessments.limits`.

The texts of a result (``message``, ``extra``) are functions made when read (a live twin or
a replay evaluates at every publication for the hysteresis and reads the texts only when
``/diagnostics`` is due): each function gets the numbers it prints bound at the evaluation,
so a later step cannot change them.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from operator import attrgetter
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..assessments.limits import (
    MODEL_VALIDITY_ERROR,
    OK,
    WARN,
    CheckResult,
    Limits,
    case_effective_tension_margin,
    case_minimum_top_tension,
    effective_tension_utilisation,
    level_from_utilisation,
    lubinski_buckling_load,
)
from ..assessments.stack import StackMoments, stack_moments, stack_reference
from ..assessments.stroke import STROKE_LIMITS, StrokeReference, stroke_reference, stroke_state
from ..case.schema import Case
from ..engine.ends import FLEX_JOINT_BORE_HALF_LENGTH, joint_zone
from ..engine.postpro import Snapshot

#: The flex joints, upper first (the order of their checks).
JOINTS = ("upper", "lower")


#: A mean window counts as full within this of its length [s] (the span's rounding).
WINDOW_FULL_TOLERANCE = 1e-6

#: No drillstring in the model: the text of its checks.
NO_DRILLSTRING = "no drillstring modelled"


@dataclass
class JointWindow:
    """Running time-mean of a flex joint's slope components over a window (bounded memory)."""

    #: Length of the window [s].
    window: float
    samples: deque = field(default_factory=deque)
    sum_x: float = 0.0
    sum_y: float = 0.0
    span: float = 0.0

    def add(self, t: float, dt: float, slope: NDArray) -> None:
        """Add the step of ``dt`` [s] ending at ``t`` [s] with slope (x, y) [-]."""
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

    def frozen(self) -> WindowMean:
        """The window's mean as it stands now (later samples leave it unchanged)."""
        return WindowMean(self.mean_angle(), self.span)


@dataclass(frozen=True)
class WindowMean:
    """A :class:`JointWindow`'s mean at one instant: what an evaluation reads of it."""

    #: Inclination of the time-mean slope vector [rad] (NaN when empty).
    angle: float
    #: Time held by the window [s].
    span: float

    def mean_angle(self) -> float:
        """Inclination of the time-mean slope vector [rad] (NaN when empty)."""
        return self.angle


class CheckInputs:
    """What every check of one evaluation reads: the snapshot, the limits and the state.

    Parameters
    ----------
    snap
        The twin's state.
    limits
        Alarm limits (mode included).
    case
        The case (water depth, yield strengths, friction).
    tributary
        Length per node [m].
    riser_top_tension
        Riser top effective tension in use [N].
    drillstring_weight, drillstring_bending_stiffness
        Submerged weight per length [N/m] and EI [N m^2] of the drillstring (buckling);
        None (or 0) skips the buckling check.
    windows
        Mean-angle window per joint (``"upper"``, ``"lower"``): a :class:`JointWindow` or
        its :meth:`~JointWindow.frozen` mean; None: no mean yet.
    wear
        Cumulative friction energy per node at this evaluation [J/m] (not changed later);
        None: zero.
    minimum_top_tension
        (T_SRmin, T_min) [N] of ``case`` under ``limits``; None: computed here.
    heave
        Heave of the riser top [m] (positive up; the ``z`` of ``vessel/offset`` live), read
        by the stroke check; 0 when not measured.
    """

    __slots__ = ("snap", "limits", "case", "tributary", "water_depth", "riser_top_tension",
                 "drillstring_weight", "drillstring_bending_stiffness", "windows", "wear",
                 "slip_ring_tension_min", "top_tension_min", "heave", "_bores", "_stack")

    def __init__(self, snap: Snapshot, limits: Limits, case: Case, tributary: NDArray,
                 riser_top_tension: float, drillstring_weight: float | None = None,
                 drillstring_bending_stiffness: float | None = None, *,
                 windows: dict[str, JointWindow] | dict[str, WindowMean] | None = None,
                 wear: NDArray | None = None,
                 minimum_top_tension: tuple[float, float] | None = None,
                 heave: float = 0.0) -> None:
        self.snap = snap
        self.limits = limits
        self.case = case
        self.tributary = tributary
        #: Height of the upper flex joint above the mudline [m].
        self.water_depth = case.water_depth
        self.riser_top_tension = riser_top_tension
        self.drillstring_weight = drillstring_weight
        self.drillstring_bending_stiffness = drillstring_bending_stiffness
        self.windows = windows
        self.wear = np.zeros(np.size(tributary)) if wear is None else wear
        if minimum_top_tension is None:
            minimum_top_tension = case_minimum_top_tension(case, limits)
        self.slip_ring_tension_min, self.top_tension_min = minimum_top_tension
        self.heave = float(heave)
        self._bores: dict[str, float] | None = None
        self._stack: StackMoments | None = None

    def mean_angle(self, joint: str) -> float:
        """Mean angle of ``joint``'s window [rad] (NaN without samples)."""
        windows = self.windows
        return windows[joint].mean_angle() if windows else math.nan

    def mean_span(self, joint: str) -> float:
        """Time held by ``joint``'s window [s] (0 without samples)."""
        windows = self.windows
        return windows[joint].span if windows else 0.0

    def bores(self) -> dict[str, float]:
        """:func:`flex_joint_bores` of this evaluation with its wear (made once, for the
        texts of both contact checks)."""
        if self._bores is None:
            self._bores = flex_joint_bores(self.snap, self.tributary, self.wear)
        return self._bores

    def stack(self) -> StackMoments:
        """The stack's moments of this evaluation (made once, for both moment checks)."""
        if self._stack is None:
            self._stack = stack_moments(self.case, self.snap,
                                        _STACK_REFERENCE.get(self.case, self.snap))
        return self._stack


class LastReference:
    """A reference made from a case on a snapshot's mesh (``make(case, z, riser_span)``),
    kept for the next call with the same case and mesh. The key and the value are held in
    one assignment, so callers on two threads (the engine's and a node executor's) never
    see one case's key with another's value."""

    __slots__ = ("_make", "_last")

    def __init__(self, make: Callable[..., Any]) -> None:
        self._make = make
        self._last: tuple[Case, NDArray, Any] | None = None

    def get(self, case: Case, snap: Snapshot) -> Any:
        """The reference of ``case`` on ``snap``'s node heights."""
        last = self._last
        if last is None or last[0] is not case or last[1] is not snap.z:
            last = (case, snap.z, self._make(case, snap.z, snap.riser_span))
            self._last = last
        return last[2]


#: The last stack reference made, kept for the next evaluation with the same case and mesh
#: (shared by every evaluation).
_STACK_REFERENCE = LastReference(stack_reference)


def graded(name: str, previous: int, limits: Limits, value: float, limit: float,
           utilisation: float, margin: float, unit: str, z: float, water_depth: float,
           message: str | Callable[[], str],
           extra: tuple[tuple[str, float], ...] | Callable[[], tuple] = ()) -> CheckResult:
    """The result of a check graded by :func:`level_from_utilisation` (hysteresis from
    ``previous``); ``z`` [m] the governing node's height, its depth ``water_depth - z``."""
    level = level_from_utilisation(utilisation, previous, limits.warn_fraction,
                                   limits.hysteresis_fraction)
    return CheckResult(name, level, float(value), float(limit), float(margin),
                       float(utilisation), unit, float(z), float(water_depth - z), message,
                       extra)


class Check:
    """One alarm check: its :attr:`name` and :meth:`run` (a ``DiagnosticTask``)."""

    #: Name of the check and of its result, e.g. ``"riser_von_mises"``.
    name: str = ""

    def run(self, inputs: CheckInputs, previous: int = OK) -> CheckResult:
        """The check's result for ``inputs``, its level from ``previous`` by hysteresis."""
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r})"


class FlexJointAngle(Check):
    """Instantaneous flex-joint angle vs the mode's maximum (API RP 16Q)."""

    def __init__(self, joint: str) -> None:
        if joint not in JOINTS:
            raise ValueError(f"joint must be one of {', '.join(JOINTS)}, got {joint!r}")
        #: ``"upper"`` (at z = water depth) or ``"lower"`` (z = 0).
        self.joint = joint
        self.name = f"{joint}_flex_joint_angle"
        self._angle = attrgetter(f"{joint}_joint_angle")

    def run(self, inputs: CheckInputs, previous: int = OK) -> CheckResult:
        lim = inputs.limits
        L = inputs.water_depth
        zz = L if self.joint == "upper" else 0.0
        angle = self._angle(inputs.snap)
        limit = lim.max_flex_joint_angle
        deg = math.degrees
        return graded(self.name, previous, lim, angle, limit, angle / limit, limit - angle,
                      "rad", zz, L,
                      lambda j=self.joint, a=angle: f"{j} flex joint {deg(a):.2f} deg (max "
                      f"{deg(lim.max_flex_joint_angle):.2f} deg, {lim.mode})")


class FlexJointMeanAngle(Check):
    """Flex-joint angle of the time-mean slope over ``mean_window`` vs the mode's mean limit
    (API RP 16Q); 0 before the window holds a sample."""

    def __init__(self, joint: str) -> None:
        if joint not in JOINTS:
            raise ValueError(f"joint must be one of {', '.join(JOINTS)}, got {joint!r}")
        #: ``"upper"`` (at z = water depth) or ``"lower"`` (z = 0).
        self.joint = joint
        self.name = f"{joint}_flex_joint_mean_angle"

    def run(self, inputs: CheckInputs, previous: int = OK) -> CheckResult:
        lim = inputs.limits
        L = inputs.water_depth
        zz = L if self.joint == "upper" else 0.0
        mean = inputs.mean_angle(self.joint)
        m = 0.0 if math.isnan(mean) else mean
        span = inputs.mean_span(self.joint)
        limit = lim.mean_flex_joint_angle
        deg = math.degrees
        return graded(self.name, previous, lim, m, limit, m / limit, limit - m, "rad", zz, L,
                      lambda j=self.joint, m=m, sp=span: f"{j} flex joint mean {deg(m):.2f} "
                      f"deg {mean_span_text(sp, lim.mean_window)} (limit "
                      f"{deg(lim.mean_flex_joint_angle):.2f} deg, {lim.mode})",
                      (("window_s", lim.mean_window), ("span_s", span)))


def mean_span_text(span: float, window: float) -> str:
    """How a running mean over ``window`` [s] that holds ``span`` [s] is labelled: "over
    60 s" once the window is full, "over 25 s so far (60 s window)" before."""
    if span >= window - WINDOW_FULL_TOLERANCE:
        return f"over {window:g} s"
    return f"over {span:.0f} s so far ({window:g} s window)"


class RiserVonMises(Check):
    """Largest riser von Mises stress vs the mode's fraction of yield (API RP 16Q)."""

    name = "riser_von_mises"

    def run(self, inputs: CheckInputs, previous: int = OK) -> CheckResult:
        lim = inputs.limits
        z = inputs.snap.z
        vm = inputs.snap.riser.von_mises
        i = int(vm.argmax())
        ys = inputs.case.riser.yield_strength
        allowable = lim.von_mises_fraction * ys
        value = vm.item(i)
        zz = z.item(i)
        return graded(self.name, previous, lim, value, allowable, value / allowable,
                      allowable - value, "Pa", zz, inputs.water_depth,
                      lambda v=value, zz=zz: f"riser von Mises {v / 1e6:.0f} "
                      f"MPa at z = {zz:.0f} m (allowable {lim.von_mises_fraction:g} x yield = "
                      f"{allowable / 1e6:.0f} MPa)",
                      (("yield_strength_Pa", ys), ("yield_fraction", lim.von_mises_fraction)))


class RiserEffectiveTension(Check):
    """Lowest effective tension along the riser's own span vs the minimum (stay in tension).

    ERROR at or below ``limits.min_effective_tension`` (0 N, common practice); WARN once less
    than the API RP 16Q §3.3 tolerance margin above it
    (:func:`~drillriser_ros.assessments.limits.case_effective_tension_margin`, utilisation
    :func:`~drillriser_ros.assessments.limits.effective_tension_utilisation`). Beyond the span
    the arrays describe the housings and are not read.
    """

    name = "riser_effective_tension"

    def __init__(self) -> None:
        self._margin: tuple[Case, Limits, float] | None = None

    def margin(self, case: Case, limits: Limits) -> float:
        """The WARN margin [N] of ``case`` under ``limits`` (kept for the next call with the
        same case and limits)."""
        m = self._margin
        if m is None or m[0] is not case or m[1] is not limits:
            m = self._margin = (case, limits, case_effective_tension_margin(case, limits))
        return m[2]

    def run(self, inputs: CheckInputs, previous: int = OK) -> CheckResult:
        lim = inputs.limits
        snap = inputs.snap
        z = snap.z
        span = snap.riser_span
        te_span = snap.riser.effective_tension[span]
        i = span.start + int(te_span.argmin())
        te_min = te_span.item(i - span.start)
        zz = z.item(i)
        limit = lim.min_effective_tension
        top = inputs.riser_top_tension
        margin = self.margin(inputs.case, lim)
        u = effective_tension_utilisation(te_min, limit, margin, lim.warn_fraction)
        return graded(self.name, previous, lim, te_min, limit, u, te_min - limit, "N", zz,
                      inputs.water_depth,
                      lambda t=te_min, zz=zz: f"riser minimum effective tension "
                      f"{t / 1e3:.0f} kN at z = {zz:.0f} m (must stay > "
                      f"{lim.min_effective_tension / 1e3:g} kN; WARN below "
                      f"{(limit + margin) / 1e3:.0f} kN, the API RP 16Q weight and buoyancy "
                      f"tolerances)",
                      (("top_tension_N", top), ("warn_margin_N", margin)))


class TopTension(Check):
    """Riser top tension in use vs the API RP 16Q minimum tensioner setting T_min."""

    name = "top_tension"

    def run(self, inputs: CheckInputs, previous: int = OK) -> CheckResult:
        lim = inputs.limits
        L = inputs.water_depth
        top = inputs.riser_top_tension
        t_min = inputs.top_tension_min
        u = t_min / top if top > 0 else math.inf
        return graded(self.name, previous, lim, top, t_min, u, top - t_min, "N", L, L,
                      lambda t=top: f"top tension {t / 1e3:.0f} kN vs API RP 16Q minimum "
                      f"{t_min / 1e3:.0f} kN (N = {lim.tensioners}, n = {lim.tensioners_out}, "
                      f"R_f = {lim.tension_reduction_factor:g})",
                      (("slip_ring_tension_min_N", inputs.slip_ring_tension_min),
                       ("tensioners", float(lim.tensioners)),
                       ("tensioners_out", float(lim.tensioners_out)),
                       ("reduction_factor", lim.tension_reduction_factor)))


class DrillstringCompression(Check):
    """Largest drillstring compression vs Lubinski's (1950) first-order buckling load
    (0 of 1 N, OK, without a drillstring or its weight and EI)."""

    name = "drillstring_compression"

    def run(self, inputs: CheckInputs, previous: int = OK) -> CheckResult:
        lim = inputs.limits
        L = inputs.water_depth
        ds = inputs.snap.drillstring
        weight, ei = inputs.drillstring_weight, inputs.drillstring_bending_stiffness
        if ds is None or not weight or not ei:
            return graded(self.name, previous, lim, 0.0, 1.0, 0.0, 1.0, "N", math.nan, L,
                          NO_DRILLSTRING)
        z = inputs.snap.z
        tributary = inputs.tributary
        te_ds = ds.effective_tension
        i = int(te_ds.argmin())
        te_i = te_ds.item(i)
        compression = max(0.0, -te_i)
        critical = lubinski_buckling_load(ei, weight)
        zz = z.item(i)
        return graded(self.name, previous, lim, compression, critical, compression / critical,
                      critical - compression, "N", zz, L,
                      lambda c=compression, zz=zz: f"drillstring compression "
                      f"{c / 1e3:.1f} kN at z = {zz:.0f} m vs Lubinski buckling load "
                      f"{critical / 1e3:.1f} kN",
                      lambda t=te_i: (
                          ("min_effective_tension_N", t),
                          ("compressed_length_m", float(np.sum(tributary[te_ds < 0])))))


class DrillstringVonMises(Check):
    """Largest drillstring von Mises stress vs its fraction of the drill pipe's yield
    (API RP 7G; 0 of 1 Pa, OK, without a drillstring)."""

    name = "drillstring_von_mises"

    def run(self, inputs: CheckInputs, previous: int = OK) -> CheckResult:
        lim = inputs.limits
        L = inputs.water_depth
        ds = inputs.snap.drillstring
        if ds is None:
            return graded(self.name, previous, lim, 0.0, 1.0, 0.0, 1.0, "Pa", math.nan, L,
                          NO_DRILLSTRING)
        z = inputs.snap.z
        vm_ds = ds.von_mises
        i = int(vm_ds.argmax())
        ys_ds = inputs.case.drillstring.yield_strength
        frac = lim.drillstring_von_mises_fraction
        allowable_ds = frac * ys_ds
        value = vm_ds.item(i)
        zz = z.item(i)
        return graded(self.name, previous, lim, value, allowable_ds, value / allowable_ds,
                      allowable_ds - value, "Pa", zz, L,
                      lambda v=value, zz=zz: f"drillstring von Mises "
                      f"{v / 1e6:.0f} MPa at z = {zz:.0f} m ({where_text(zz, L)}; allowable "
                      f"{frac:g} x yield = {allowable_ds / 1e6:.0f} MPa)",
                      lambda: (("yield_strength_Pa", ys_ds), ("yield_fraction", frac),
                               ("median_von_mises_Pa", float(np.median(vm_ds)))))


class Contact(Check):
    """Largest riser-drillstring contact force per length vs its limit (a wear/heat proxy;
    the node's height NaN without contact)."""

    name = "contact"

    def run(self, inputs: CheckInputs, previous: int = OK) -> CheckResult:
        lim = inputs.limits
        L = inputs.water_depth
        z = inputs.snap.z
        tributary = inputs.tributary
        cf = inputs.snap.contact_force
        per_len = cf / tributary
        i = int(per_len.argmax())
        touching = cf > 0
        any_touch = bool(touching.any())
        memo: list[float] = []  # the length in contact, for the message and the extra

        def length_in_contact() -> float:
            if not memo:
                memo.append(float(np.sum(tributary[touching])))
            return memo[0]

        value = per_len.item(i)
        z_i = z.item(i)

        def message(f: float = value, zz: float = z_i) -> str:
            if not any_touch:
                return "no riser-drillstring contact"
            jb = inputs.bores()
            return (f"contact {f / 1e3:.2f} kN/m at z = {zz:.0f} m ({where_text(zz, L)}), "
                    f"{length_in_contact():.0f} m in contact; flex-joint bores: lower "
                    f"{jb['lower_flex_joint_contact_force_N'] / 1e3:.1f} kN, upper "
                    f"{jb['upper_flex_joint_contact_force_N'] / 1e3:.1f} kN")

        def extra() -> tuple:
            jb = inputs.bores()
            return (("length_in_contact_m", length_in_contact()),
                    ("contact_nodes", float(np.count_nonzero(touching))),
                    ("max_contact_force_N", float(cf.max(initial=0.0))),
                    ("total_contact_force_N", float(cf.sum())),
                    ("lower_flex_joint_contact_force_N", jb["lower_flex_joint_contact_force_N"]),
                    ("upper_flex_joint_contact_force_N", jb["upper_flex_joint_contact_force_N"]))

        limit = lim.contact_force_per_length
        return graded(self.name, previous, lim, value, limit, value / limit, limit - value,
                      "N/m", z_i if any_touch else math.nan, L, message, extra)


class ContactWear(Check):
    """Largest cumulative friction energy per metre (mu N slip, summed by the monitor's
    :meth:`SafetyMonitor.observe`) vs its limit (the node's height NaN while zero)."""

    name = "contact_wear"

    def run(self, inputs: CheckInputs, previous: int = OK) -> CheckResult:
        lim = inputs.limits
        L = inputs.water_depth
        z = inputs.snap.z
        tributary = inputs.tributary
        wear = inputs.wear
        j = int(wear.argmax())

        def extra() -> tuple:
            jb = inputs.bores()
            return (("total_wear_energy_J", float(np.sum(wear * tributary))),
                    ("lower_flex_joint_wear_J_per_m", jb["lower_flex_joint_wear_J_per_m"]),
                    ("upper_flex_joint_wear_J_per_m", jb["upper_flex_joint_wear_J_per_m"]))

        value = wear.item(j)
        zz = z.item(j)
        limit = lim.wear_energy_per_length
        return graded(self.name, previous, lim, value, limit, value / limit, limit - value,
                      "J/m", zz if value > 0 else math.nan, L,
                      lambda w=value, zz=zz: f"wear indicator {w / 1e3:.1f} "
                      f"kJ/m (cumulative mu N slip per metre) at z = {zz:.0f} m "
                      f"({where_text(zz, L)})",
                      extra)


class ModelValidity(Check):
    """Is the answer inside the small-rotation theory? (:func:`model_validity_status`)."""

    name = "model_validity"

    def run(self, inputs: CheckInputs, previous: int = OK) -> CheckResult:
        return model_validity_status(inputs.snap, inputs.limits, previous)


class Stroke(Check):
    """Telescopic-joint and tensioner stroke from the riser's set-down, stretch, the heave
    and the tide vs half of each device's stroke less the margin
    (:mod:`drillriser_ros.assessments.stroke`; the measured heave only, no amplitude added)."""

    name = "stroke"

    def __init__(self) -> None:
        self._ref = LastReference(stroke_reference)

    def reference(self, case: Case, snap: Snapshot) -> StrokeReference:
        """The space-out reference of ``case`` at ``snap``'s node heights (kept for the next
        call with the same case and mesh, :class:`LastReference`)."""
        return self._ref.get(case, snap)

    def run(self, inputs: CheckInputs, previous: int = OK) -> CheckResult:
        lim = inputs.limits
        L = inputs.water_depth
        st = stroke_state(inputs.snap, self.reference(inputs.case, inputs.snap),
                          inputs.heave, dynamic=0.0)
        u_all = st.utilisations()
        device, direction = max(STROKE_LIMITS, key=lambda k: u_all[k])
        u = u_all[(device, direction)]
        demand = st.down if direction == "down" else st.up
        room = st.available(device)
        words = device.replace("_", " ")
        return graded(self.name, previous, lim, demand, room, u, room - demand, "m", L, L,
                      lambda e=st.extension, s=st.set_down, d=st.stretch, h=st.heave:
                      f"telescopic joint {e:+.2f} m from mid-stroke (set-down {s:.2f} m, "
                      f"stretch {d:+.3f} m, heave {h:+.2f} m, tide {st.tide:+.2f} m); "
                      f"{words} {direction}-stroke {demand:.2f} m of {room:.2f} m",
                      (("set_down_m", st.set_down), ("elastic_stretch_m", st.stretch),
                       ("heave_m", st.heave), ("tide_m", st.tide),
                       ("extension_m", st.extension),
                       ("telescopic_joint_available_m", st.available("telescopic_joint")),
                       ("tensioner_available_m", st.available("tensioner")),
                       ("margin_m", st.settings.margin)))


class WellheadMoment(Check):
    """Bending moment at the wellhead connector (lower flex-joint moment + the riser's
    horizontal force x the stack's height + the stack's current drag) vs its capacity
    (:mod:`drillriser_ros.assessments.stack`)."""

    name = "wellhead_moment"
    #: The connector: ``"wellhead"`` or ``"lmrp_connector"``.
    where = "wellhead"

    def run(self, inputs: CheckInputs, previous: int = OK) -> CheckResult:
        lim = inputs.limits
        L = inputs.water_depth
        m = inputs.stack()
        st = m.stack
        if self.where == "wellhead":
            value, cap = m.wellhead_moment, st.wellhead_capacity
            depth = st.lmrp_height + st.bop_height
            words = "wellhead"
        else:
            value, cap = m.lmrp_connector_moment, st.lmrp_connector_capacity
            depth = st.lmrp_height
            words = "LMRP connector"
        fj = float(math.hypot(*m.flex_joint))
        force = float(math.hypot(*m.horizontal_force))
        return graded(self.name, previous, lim, value, cap, value / cap, cap - value, "N m",
                      -depth, L,
                      lambda v=value: f"{words} moment {v / 1e6:.2f} MN m (lower flex joint "
                      f"{fj / 1e6:.2f} MN m + riser force {force / 1e3:.0f} kN x {depth:g} m "
                      f"+ stack drag) vs capacity {cap / 1e6:.2f} MN m",
                      (("lower_flex_joint_moment_Nm", fj), ("horizontal_force_N", force),
                       ("lever_arm_m", depth)))


class LmrpConnectorMoment(WellheadMoment):
    """Bending moment at the LMRP connector (as :class:`WellheadMoment`, over the LMRP's
    height) vs its capacity."""

    name = "lmrp_connector_moment"
    where = "lmrp_connector"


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
    span = snap.riser_span
    pipes = [("riser", snap.riser.rotation[span], snap.z[span])]
    if snap.drillstring is not None:
        pipes.append(("drillstring", snap.drillstring.rotation, snap.z))
    # a pipe's largest inclination is the one at its argmax (a NaN included)
    where = [int(p[1].argmax()) for p in pipes]
    peaks = [p[1].item(k) for p, k in zip(pipes, where, strict=True)]
    best = _first_largest(peaks)
    name, _, zz = pipes[best]
    i = where[best]
    value = peaks[best]
    u = value / limit
    if math.isnan(u) or u > 1.0 or (previous >= WARN and u >= 1.0 - limits.hysteresis_fraction):
        level = WARN
    else:
        level = OK
    deg = math.degrees
    z_at = zz.item(i)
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


#: The checks of :class:`SafetyMonitor`, in the order of its results.
CHECK_TABLE: tuple[Check, ...] = (
    FlexJointAngle("upper"),
    FlexJointMeanAngle("upper"),
    FlexJointAngle("lower"),
    FlexJointMeanAngle("lower"),
    RiserVonMises(),
    RiserEffectiveTension(),
    TopTension(),
    DrillstringCompression(),
    DrillstringVonMises(),
    Contact(),
    ContactWear(),
    ModelValidity(),
    Stroke(),
    WellheadMoment(),
    LmrpConnectorMoment(),
)


def where_text(z: float, span: float) -> str:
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
