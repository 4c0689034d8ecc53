"""The live twin's alarm checks on successive snapshots (stateful: windows, wear, hysteresis).

The formulas, named limits and levels are :mod:`drillriser_ros.assessments.limits`; this
module keeps what changes from step to step: the 60 s mean-angle windows, the accumulated
wear energy and each check's previous level. The node and the replay share it.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..assessments.limits import (
    MODEL_VALIDITY_ERROR,
    OK,
    WARN,
    CheckResult,
    Limits,
    case_minimum_top_tension,
    level_from_utilisation,
    lubinski_buckling_load,
    wear_energy_increment,
)
from ..case.schema import Case
from ..engine.ends import FLEX_JOINT_BORE_HALF_LENGTH, joint_zone
from ..engine.postpro import Snapshot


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
