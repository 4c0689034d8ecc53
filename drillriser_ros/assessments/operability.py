"""Operability envelope (watch circle), drift-off time and the top-tension advisory (numpy).

For a heading theta (direction of the vessel offset from the well, counter-clockwise from
+x in the ``well`` frame) the *limit offset* of an operating mode is the smallest offset
magnitude along theta at which any of that mode's quasi-static checks reaches its limit in
a static solve with the present current (:func:`limit_offset`). The *yellow circle* is the
drilling limit offset per heading; the *red circle* is the connected-non-drilling limit
offset less the distance drifted during the disconnect sequence (:func:`watch_circle`).
Definitions, sources and interpretations: docs/operability.md.

The static solves go through :class:`StaticProbe`, which warm-starts every solve from the
nearest offset already solved (so a heading sweep and a bisection each cost a few Newton
iterations per solve). Drift-off time: :mod:`.drift_off`; the top-tension advisory:
:mod:`.tension_advice`. No ROS, file or plotting code here.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from ..case.schema import Case, ConfigError, field_spec, from_dict
from ..engine.analysis import simulate
from ..engine.assembly import DISP, DRILLSTRING, RISER, Structure, X, Y
from ..engine.integrator import StepFailed
from ..engine.postpro import Snapshot, snapshot
from .limits import (
    MODES,
    Limits,
    case_effective_tension_margin,
    case_minimum_top_tension,
    effective_tension_utilisation,
    lubinski_buckling_load,
)
from .stack import StackReference, stack_moments, stack_reference
from .stroke import StrokeReference, stroke_reference, stroke_state

#: Name of the pseudo-check reported when no static equilibrium is found at an offset.
SOLVE_FAILED = "static_solve_failed"
#: Name reported when no check reaches its limit within the search range.
NO_LIMIT = "none_within_search_range"
#: Checks of the quasi-static envelope (see :func:`check_utilisations`).
CHECKS = ("upper_flex_joint_mean_angle", "lower_flex_joint_mean_angle",
          "upper_flex_joint_angle", "lower_flex_joint_angle", "riser_von_mises",
          "riser_effective_tension", "top_tension", "drillstring_compression", "stroke",
          "wellhead_moment", "lmrp_connector_moment")


@dataclass(frozen=True)
class Operability:
    """Settings of the watch circle and the tension advisory (``operability.*`` keys)."""

    #: Duration of the emergency disconnect sequence [s] (EDS; rig-specific, 30-60 s is
    #: a common range: unconfirmed default).
    disconnect_time: float = field_spec(45.0, "s", 0.0, 3600.0, "emergency disconnect duration")
    #: Warning time of the time-based yellow point of a drift-off or drive-off [s]: the
    #: yellow point is the red one less this time (ABS guidance for DP drilling units).
    warning_time: float = field_spec(90.0, "s", 0.0, 3600.0, "drift-off warning time")
    #: Longest drift-off or drive-off simulated [s] (no point of disconnect within it:
    #: the result says so).
    drift_horizon: float = field_spec(1800.0, "s", 0.0, 86400.0, "drift-off horizon",
                                      lo_open=True)
    #: Time step of the drift-off integration (classical Runge-Kutta) [s].
    drift_time_step: float = field_spec(1.0, "s", 0.0, 60.0, "drift-off time step",
                                        lo_open=True)
    #: Drift-off speed used offline for the red circle [m/s] (project default: set it from
    #: the vessel's drift-off analysis).
    drift_speed: float = field_spec(1.0, "m/s", 0.0, 20.0, "offline drift-off speed")
    #: Lowest drift speed the live red circle uses, whatever the measured rate [m/s].
    drift_speed_floor: float = field_spec(0.25, "m/s", 0.0, 20.0, "floor of the live drift speed")
    #: Time constant of the filter on the live offset rate [s].
    drift_filter_time: float = field_spec(10.0, "s", 0.0, 3600.0, "live offset-rate filter time",
                                  lo_open=True)
    #: Number of headings of a circle [-] (evenly spaced from 0 deg).
    headings: int = field_spec(36, "-", 4, 3600, "headings per circle")
    #: Width of the final bracket of every limit offset [m].
    tolerance: float = field_spec(0.25, "m", 0.001, 100.0, "limit-offset bracket width",
                          lo_open=True)
    #: Largest offset searched, as a fraction of the water depth [-].
    max_offset_fraction: float = field_spec(0.2, "-", 0.001, 1.0, "search range / water depth")
    #: Target element length of the circle's own mesh [m]; 0: the case's mesh.
    element_length: float = field_spec(0.0, "m", 0.0, 1e4, "mesh of the circle (0: the case's)")
    #: Least time between two live circles [s].
    update_period: float = field_spec(60.0, "s", 0.0, 86400.0, "least time between live circles")
    #: Live recompute thresholds: surface current speed [m/s], direction [deg], wave
    #: height [m] changes since the last circle.
    current_speed_threshold: float = field_spec(0.1, "m/s", 0.0, 10.0, "current speed change")
    current_direction_threshold: float = field_spec(10.0, "deg", 0.0, 180.0,
                                            "current direction change")
    wave_height_threshold: float = field_spec(0.5, "m", 0.0, 30.0, "wave height change")
    #: Subtract the wave-frequency amplitude of each check (from a short simulation at
    #: zero offset) from its limit (off by default; see docs/operability.md).
    dynamic_allowance: bool = False
    #: Length of that simulation in wave periods [-] (the last half is analysed).
    dynamic_periods: float = field_spec(6.0, "-", 1.0, 1000.0, "dynamic-allowance run length")
    #: Range of the tension advisory's search as top-tension ratios [-].
    tension_ratio_min: float = field_spec(1.05, "-", 0.0, 10.0, "advisory: lowest ratio searched",
                                  lo_open=True)
    tension_ratio_max: float = field_spec(4.0, "-", 0.0, 10.0, "advisory: highest ratio searched",
                                  lo_open=True)
    #: Relative precision of the advisory's top tension [-].
    tension_tolerance: float = field_spec(0.005, "-", 1e-6, 0.5, "advisory: relative precision",
                                  lo_open=True)

    def __post_init__(self) -> None:
        lead = self.disconnect_time + self.warning_time
        if not lead < self.drift_horizon:
            raise ConfigError(
                f"operability.disconnect_time + operability.warning_time = {lead:g} s must be "
                f"shorter than operability.drift_horizon = {self.drift_horizon:g} s")
        if self.tension_ratio_min >= self.tension_ratio_max:
            raise ConfigError(
                f"operability.tension_ratio_min = {self.tension_ratio_min:g} must be below "
                f"operability.tension_ratio_max = {self.tension_ratio_max:g}")


def operability_from_dict(data: dict | None) -> Operability:
    """Validated :class:`Operability` from ``{key: value}`` (errors name ``operability.key``)."""
    return from_dict(Operability, data, "operability.")


# ---------------------------------------------------------------- checks of one static state
@dataclass(frozen=True)
class CheckContext:
    """What the checks need besides a snapshot (all from one structure and one limits set)."""

    #: Riser top effective tension [N] and the API RP 16Q minimum T_min [N].
    riser_top_tension: float
    api_minimum_top_tension: float
    #: Drillstring submerged weight per length [N/m] and EI [N m^2] (None: no drillstring).
    drillstring_weight: float | None
    drillstring_bending_stiffness: float | None
    #: Wave-frequency amplitude per check, subtracted from its limit (same unit as the
    #: check's value; empty: no dynamic allowance).
    allowance: dict[str, float] = field(default_factory=dict)
    #: Space-out reference of the stroke check (None: no stroke check).
    stroke: StrokeReference | None = None
    #: What the stack-moment checks need besides a snapshot (None: no such checks).
    stack: StackReference | None = None
    #: Margin [N] of the effective-tension WARN (:func:`.limits.case_effective_tension_margin`;
    #: None: computed from the case at each check).
    effective_tension_margin: float | None = None


def check_context(case: Case, structure: Structure, limits: Limits,
                  allowance: dict[str, float] | None = None) -> CheckContext:
    """The :class:`CheckContext` of a built structure."""
    _, t_min = case_minimum_top_tension(case, limits)
    w = ei = None
    if structure.drillstring is not None and structure.drillstring_tension is not None:
        w = structure.drillstring_tension.weight
        ei = structure.drillstring.bending_stiffness
    span = structure.riser_span
    return CheckContext(structure.riser_tension.top_tension, t_min, w, ei, dict(allowance or {}),
                        stroke_reference(case, structure.z, span),
                        stack_reference(case, structure.z, span),
                        case_effective_tension_margin(case, limits))


def check_utilisations(case: Case, snap: Snapshot, ctx: CheckContext, limits: Limits,
                       shared: dict[str, float] | None = None) -> dict[str, float]:
    """Utilisation of every quasi-static check of ``limits.mode`` at a static state.

    1.0 is at the limit, above 1 beyond it; the definitions are those of
    :meth:`drillriser_ros.monitors.safety.SafetyMonitor.evaluate`, with the static angle as
    the mean angle. With a dynamic allowance a check's limit is reduced by its
    wave-frequency amplitude (a limit used up entirely gives utilisation inf). The stroke
    and stack-moment checks do not depend on the mode: ``shared`` (a dict kept for one
    snapshot) holds them after the first call, so the other mode reuses them.
    """
    al = ctx.allowance

    def over(value: float, limit: float, name: str) -> float:
        room = limit - al.get(name, 0.0)
        return value / room if room > 0 else math.inf

    up, low = snap.upper_joint_angle, snap.lower_joint_angle
    out = {
        "upper_flex_joint_mean_angle": up / limits.mean_flex_joint_angle,
        "lower_flex_joint_mean_angle": low / limits.mean_flex_joint_angle,
        "upper_flex_joint_angle": over(up, limits.max_flex_joint_angle,
                                       "upper_flex_joint_angle"),
        "lower_flex_joint_angle": over(low, limits.max_flex_joint_angle,
                                       "lower_flex_joint_angle"),
        "riser_von_mises": over(float(snap.riser.von_mises.max()),
                                limits.von_mises_fraction * case.riser.yield_strength,
                                "riser_von_mises"),
    }
    te_min = float(snap.riser.effective_tension.min()) - al.get("riser_effective_tension", 0.0)
    out["riser_effective_tension"] = effective_tension_utilisation(
        te_min, limits.min_effective_tension,
        case_effective_tension_margin(case, limits) if ctx.effective_tension_margin is None
        else ctx.effective_tension_margin, limits.warn_fraction)
    out["top_tension"] = (ctx.api_minimum_top_tension / ctx.riser_top_tension
                          if ctx.riser_top_tension > 0 else math.inf)
    ds = snap.drillstring
    if ds is not None and ctx.drillstring_weight and ctx.drillstring_bending_stiffness:
        compression = max(0.0, -float(ds.effective_tension.min()))
        critical = lubinski_buckling_load(ctx.drillstring_bending_stiffness,
                                          ctx.drillstring_weight)
        out["drillstring_compression"] = over(compression, critical, "drillstring_compression")
    if shared:
        out.update(shared)
        return out
    extra: dict[str, float] = {}
    if ctx.stroke is not None:
        # static shape, no heave; the case's heave amplitude added both ways
        extra["stroke"] = stroke_state(snap, ctx.stroke).governing()[2]
    if ctx.stack is not None:
        stack = stack_moments(case, snap, ctx.stack)
        extra["wellhead_moment"] = stack.wellhead_utilisation
        extra["lmrp_connector_moment"] = stack.lmrp_connector_utilisation
    if shared is not None:
        shared.update(extra)
    out.update(extra)
    return out


def governing(utilisation: dict[str, float]) -> tuple[str, float]:
    """(name, utilisation) of the check with the highest utilisation."""
    name = max(utilisation, key=lambda k: utilisation[k])
    return name, utilisation[name]


# ---------------------------------------------------------------- static solves
def prescribed_at_offset(structure: Structure, offset: NDArray) -> NDArray:
    """Values of ``structure.prescribed`` for a static vessel offset (east, north) [m].

    What moves with the vessel (as :meth:`TwinInputs.prescribed` has it): the riser at the upper
    flex joint and the housings above it, and the drillstring's top end; the wellhead, the
    stack, the bit and the end slopes stay at zero (no wave motion, no bit excitation in
    statics).
    """
    s = structure
    pos = {int(d): i for i, d in enumerate(s.prescribed)}
    vals = np.zeros(s.prescribed.size)
    moving = [(RISER, node) for node in range(s.riser_last % s.nodes, s.nodes)]
    if s.pipes == 2:
        moving.append((DRILLSTRING, s.nodes - 1))
    for pipe, node in moving:
        for comp in (X, Y):
            dof = int(s.dof(pipe, comp, DISP)[node])
            if dof in pos:
                vals[pos[dof]] = offset[comp]
    return vals


class StaticProbe:
    """Static equilibria of a twin at given vessel offsets, warm-started and cached.

    ``twin`` is a :class:`drillriser_ros.engine.twin.Twin` (its ``structure``,
    ``integrator`` and present current ``sea.current`` are used; its state is not
    touched). Every solve starts from the solution at the nearest offset solved so far
    (the last ``keep`` solutions are kept).
    """

    def __init__(self, twin, keep: int = 48) -> None:
        self.twin = twin
        self.keep = keep
        self.solves = 0
        self.iterations = 0
        self.failures = 0
        self._cache: list[tuple[NDArray, NDArray, Snapshot]] = []
        self._seed: NDArray | None = None
        #: The first solution found (e.g. to seed the next probe of the same twin).
        self.first_solution: NDArray | None = None
        self.last_u: NDArray | None = None
        self.last_forces = None
        self.reset()

    def reset(self) -> None:
        """Forget every solution (after the structure or the current changed)."""
        self._cache = []

    def seed(self, u: NDArray | None) -> None:
        """Start the first solve from ``u`` (a displacement vector of this structure, e.g.
        an earlier equilibrium); ignored when None, of another size or not finite."""
        n = self.twin.structure.ndof
        if u is not None and np.shape(u) == (n,) and np.all(np.isfinite(u)):
            self._seed = np.asarray(u, float).copy()

    def _guess(self, offset: NDArray) -> NDArray:
        if not self._cache:
            return self._seed if self._seed is not None else \
                np.zeros(self.twin.structure.ndof)
        d = [float(np.hypot(*(o - offset))) for o, _, _ in self._cache]
        return self._cache[int(np.argmin(d))][1]

    def solve(self, offset: NDArray | Sequence[float], guess: NDArray | None = None) -> Snapshot:
        """Snapshot of the static equilibrium at ``offset`` (east, north) [m].

        ``guess`` (a displacement vector, e.g. extrapolated from the solutions at two
        earlier offsets on a line) replaces the nearest solution as the warm start.

        Raises
        ------
        StepFailed
            If neither the warm start nor a cold start converges.
        """
        off = np.asarray(offset, float).reshape(2)
        tw = self.twin
        s = tw.structure
        presc = prescribed_at_offset(s, off)
        self.solves += 1
        try:
            start = self._guess(off) if guess is None else guess
            u, forces, its = tw.integrator.static(start, presc, tw.sea.current)
        except (StepFailed, np.linalg.LinAlgError, FloatingPointError):
            try:
                u, forces, its = tw.integrator.static(np.zeros(s.ndof), presc, tw.sea.current)
            except (StepFailed, np.linalg.LinAlgError, FloatingPointError):
                self.failures += 1
                raise StepFailed(f"no static equilibrium at offset ({off[0]:.2f}, "
                                 f"{off[1]:.2f}) m") from None
        self.iterations += its
        # the displacements and forces of the last equilibrium (e.g. for its reactions)
        self.last_u, self.last_forces = u, forces
        snap = snapshot(tw.case, s, 0.0, u, forces)
        if self.first_solution is None:
            self.first_solution = u
        self._cache.append((off, u, snap))
        if len(self._cache) > self.keep:
            self._cache.pop(0)
        return snap


# ---------------------------------------------------------------- limit offsets
@dataclass(frozen=True)
class LimitOffset:
    """The limit offset of one mode along one heading."""

    #: Heading of the offset [rad], counter-clockwise from +x.
    heading: float
    #: Limit offset [m]: the lower end of the final bracket (the largest offset found
    #: within every limit), 0 when a check fails at zero offset.
    offset: float
    #: The check that reaches its limit first (see :data:`CHECKS`, :data:`SOLVE_FAILED`,
    #: :data:`NO_LIMIT`).
    governing: str
    #: Final bracket [m]: within every limit at ``bracket[0]``, beyond at ``bracket[1]``.
    bracket: tuple[float, float]
    #: A check already fails at zero offset.
    at_zero: bool = False


#: g(r) -> {check: utilisation - 1} at offset r along a heading.
Evaluator = Callable[[float], dict[str, float]]


def _root_estimate(pts: list[tuple[float, dict[str, float]]], lo: float) -> float | None:
    """Where the first check is predicted to reach its limit beyond ``lo``: per check, the
    linear extrapolation through its two evaluations at the largest offsets (only checks
    whose utilisation rises there); the smallest such root, or None."""
    if len(pts) < 2:
        return None
    (r1, a), (r2, b) = sorted(pts, key=lambda p: p[0])[-2:]
    if r2 <= r1:
        return None
    best = None
    for name, v2 in b.items():
        v1 = a.get(name, math.nan)
        if not (math.isfinite(v1) and math.isfinite(v2)) or v2 <= v1:
            continue
        root = r2 + (r2 - r1) * (-v2) / (v2 - v1)
        if root > lo and (best is None or root < best):
            best = root
    return best


def _search(g: Evaluator, r_max: float, tol: float, guess: float | None,
            known: Sequence[tuple[float, dict[str, float]]] = ()
            ) -> tuple[float, str, tuple[float, float], bool]:
    """Smallest r in [0, r_max] where some check reaches its limit (g(r)[check] >= 0).

    Bracketing outward from 0, then bisection until the bracket [lo, hi] (every check
    within its limit at lo, one beyond at hi) is at most ``tol`` wide. Trial points are
    placed by linear interpolation of the checks' utilisations (per check, so a constant
    check that happens to be the largest does not hide a rising one) and straddle the
    predicted root by +-tol/4, so that a good prediction closes the bracket in two solves;
    a plain bisection (or, before a bracket exists, a doubling step outward) is taken
    whenever no prediction is available or it does not halve the bracket. ``guess`` (e.g.
    the neighbouring heading's limit) is the first prediction; ``known`` are evaluations
    (r, g(r)) made already on this heading (e.g. by the other mode's search). Returns (lo,
    the check beyond its limit at hi, (lo, hi), failed at 0).
    """
    def worst(vals: dict[str, float]) -> tuple[float, str]:
        name = max(vals, key=lambda k: vals[k])
        return vals[name], name

    vals_lo: dict[str, float] = g(0.0)
    v0, name0 = worst(vals_lo)
    if v0 >= 0.0:
        return 0.0, name0, (0.0, 0.0), True
    lo, hi, name_hi = 0.0, math.nan, NO_LIMIT
    vals_hi: dict[str, float] = {}
    pts: list[tuple[float, dict[str, float]]] = [(0.0, vals_lo)]
    step = max(0.02 * r_max, tol)

    def take(r: float, vals: dict[str, float]) -> None:
        nonlocal lo, hi, name_hi, vals_lo, vals_hi
        v, name = worst(vals)
        if v >= 0.0:
            if math.isnan(hi) or r < hi:
                hi, name_hi, vals_hi = r, name, vals
        elif r > lo and (math.isnan(hi) or r < hi):
            lo, vals_lo = r, vals
        if math.isnan(hi) or r <= hi:
            pts.append((r, vals))

    def probe(r: float) -> None:
        take(r, g(r))

    def straddle(r: float) -> None:
        top = r_max if math.isnan(hi) else hi
        for x in (r - tol / 4, r + tol / 4):
            if lo < x < top:
                probe(x)
            if not math.isnan(hi) and hi - lo <= tol:
                return

    for r, vals in sorted(known, key=lambda p: p[0]):
        if 0.0 < r <= r_max:
            take(r, vals)
    predicted = guess if guess and 0 < guess < r_max else None
    if predicted is None and math.isnan(hi):
        predicted = _root_estimate(pts, lo)
    while math.isnan(hi):
        if lo >= r_max:
            return r_max, NO_LIMIT, (r_max, math.inf), False
        n_before = len(pts)
        if predicted is not None and lo < predicted < r_max:
            straddle(predicted)
        if len(pts) == n_before and math.isnan(hi):  # no usable prediction: step outward
            probe(min(lo + step, r_max))
            step *= 2.0
        est = _root_estimate(pts, lo)
        predicted = None if est is None else min(est, lo + 4 * step)
    while hi - lo > tol:
        width = hi - lo
        a, b = vals_lo.get(name_hi, math.nan), vals_hi.get(name_hi, math.nan)
        if math.isfinite(a) and math.isfinite(b) and b > a:
            r = lo + width * (-a) / (b - a)
        else:
            r = 0.5 * (lo + hi)
        straddle(min(max(r, lo + tol / 4), hi - tol / 4))
        if hi - lo > 0.5 * width and hi - lo > tol:  # slow progress: bisect as well
            probe(0.5 * (lo + hi))
    return lo, name_hi, (lo, hi), False


@dataclass(frozen=True)
class WatchCircle:
    """Limit offsets of both modes per heading and the red circle."""

    #: Headings [rad], counter-clockwise from +x, evenly spaced from 0.
    headings: NDArray
    #: Drilling limit offset per heading [m] (the yellow circle) and governing checks.
    drilling: NDArray
    drilling_governing: tuple[str, ...]
    #: Connected-non-drilling limit offset per heading [m] and governing checks.
    non_drilling: NDArray
    non_drilling_governing: tuple[str, ...]
    #: Red circle per heading [m]: non-drilling limit less disconnect_time x drift_speed,
    #: never below 0.
    red: NDArray
    #: Drift speed [m/s] and disconnect time [s] the red circle was made with.
    drift_speed: float
    disconnect_time: float
    #: Surface current velocity (east, north) [m/s] of the solves (mean over the top node).
    surface_current: tuple[float, float]
    #: Wave height [m] at the time of the circle (for the live thresholds).
    wave_height: float
    #: Utilisation of every check at zero offset, per mode.
    zero_offset: dict[str, dict[str, float]]
    #: Static solves, Newton iterations, failures and wall time [s] of the computation.
    solves: int
    iterations: int
    failures: int
    seconds: float
    #: Node levels of the mesh used.
    nodes: int
    #: Riser top tension of the solves [N].
    riser_top_tension: float
    #: Wave-frequency allowance per check used (empty: off).
    allowance: dict[str, float] = field(default_factory=dict)

    @property
    def drift_distance(self) -> float:
        """Distance drifted during the disconnect sequence [m]."""
        return self.drift_speed * self.disconnect_time

    def along(self, heading: float) -> tuple[float, float]:
        """(yellow, red) radius [m] at ``heading`` [rad], linear in the heading between
        the computed headings (periodic)."""
        h = np.append(self.headings, self.headings[0] + 2 * math.pi)
        x = math.fmod(heading - self.headings[0], 2 * math.pi)
        x = x + 2 * math.pi if x < 0 else x
        x += self.headings[0]
        y = float(np.interp(x, h, np.append(self.drilling, self.drilling[0])))
        r = float(np.interp(x, h, np.append(self.red, self.red[0])))
        return y, r

    def with_drift(self, drift_speed: float) -> WatchCircle:
        """The same circle with the red circle for another drift speed [m/s]."""
        red = np.maximum(self.non_drilling - drift_speed * self.disconnect_time, 0.0)
        return replace(self, red=red, drift_speed=float(drift_speed))


def _evaluator(case: Case, probe: StaticProbe, ctxs: dict[str, CheckContext],
               lims: dict[str, Limits], direction: NDArray, mode: str,
               memo: dict[float, dict[str, dict[str, float]]]) -> Evaluator:
    def g(r: float) -> dict[str, float]:
        key = round(r, 9)
        if key not in memo:
            try:
                snap = probe.solve(r * direction)
            except StepFailed:
                memo[key] = {m: {SOLVE_FAILED: math.inf} for m in MODES}
            else:
                shared: dict[str, float] = {}
                memo[key] = {m: check_utilisations(case, snap, ctxs[m], lims[m], shared)
                             for m in MODES}
        return {k: u - 1.0 for k, u in memo[key][mode].items()}
    return g


def watch_circle(twin, limits: Limits, settings: Operability, drift_speed: float | None = None,
                 allowance: dict[str, float] | None = None,
                 progress: Callable[[int, int], None] | None = None,
                 probe: StaticProbe | None = None) -> WatchCircle:
    """Yellow and red circles of ``twin`` at its present current and operating values.

    Parameters
    ----------
    twin
        A :class:`~drillriser_ros.engine.twin.Twin` (its state is not changed); its mesh is
        the one used (build it with ``operability.element_length`` for a coarse circle).
    limits
        Alarm limits; both modes are evaluated whatever ``limits.mode``.
    settings
        Headings, tolerance, search range, disconnect time.
    drift_speed
        Drift speed for the red circle [m/s] (default ``settings.drift_speed``).
    allowance
        Wave-frequency amplitude per check (see :func:`dynamic_allowance`).
    progress
        Called as ``progress(done_headings, headings)``.
    probe
        The :class:`StaticProbe` to solve with (default: a new one, seeded with the
        twin's present displacements, which start the zero-offset solve).
    """
    t0 = time.perf_counter()
    case = twin.case
    if probe is None:
        probe = StaticProbe(twin)
        probe.seed(twin.state.u)
    lims = {m: replace(limits, mode=m) for m in MODES}
    ctxs = {m: check_context(case, twin.structure, lims[m], allowance) for m in MODES}
    n = int(settings.headings)
    headings = np.arange(n) * (2 * math.pi / n)
    r_max = settings.max_offset_fraction * case.water_depth
    tol = settings.tolerance
    zero = probe.solve((0.0, 0.0))
    shared: dict[str, float] = {}
    zero_u = {m: check_utilisations(case, zero, ctxs[m], lims[m], shared) for m in MODES}
    result: dict[str, list[LimitOffset]] = {m: [] for m in MODES}
    for k, th in enumerate(headings):
        direction = np.array([math.cos(th), math.sin(th)])
        memo: dict[float, dict[str, dict[str, float]]] = {0.0: zero_u}
        for m in MODES:
            g = _evaluator(case, probe, ctxs, lims, direction, m, memo)
            done = [x.offset for x in result[m]]
            guess = None if not done else (done[-1] if len(done) < 2 else
                                           2 * done[-1] - done[-2])
            known = [(r, {k: u - 1.0 for k, u in us[m].items()})
                     for r, us in memo.items() if r > 0.0]
            off, name, br, at0 = _search(g, r_max, tol, guess, known)
            result[m].append(LimitOffset(float(th), off, name, br, at0))
        if progress is not None:
            progress(k + 1, n)
    drift = settings.drift_speed if drift_speed is None else float(drift_speed)
    yellow = np.array([x.offset for x in result["drilling"]])
    nd = np.array([x.offset for x in result["connected_non_drilling"]])
    red = np.maximum(nd - drift * settings.disconnect_time, 0.0)
    cur = twin.sea.current[-1]
    return WatchCircle(headings, yellow, tuple(x.governing for x in result["drilling"]), nd,
                       tuple(x.governing for x in result["connected_non_drilling"]), red,
                       drift, settings.disconnect_time, (float(cur[0]), float(cur[1])),
                       float(twin.inputs.wave_height), zero_u, probe.solves,
                       probe.iterations, probe.failures, time.perf_counter() - t0,
                       int(twin.structure.nodes), float(twin.riser_top_tension),
                       dict(allowance or {}))


def limit_offset(twin, limits: Limits, heading: float, settings: Operability,
                 guess: float | None = None, probe: StaticProbe | None = None) -> LimitOffset:
    """Limit offset of ``limits.mode`` along one ``heading`` [rad] (see :func:`watch_circle`)."""
    case = twin.case
    probe = probe or StaticProbe(twin)
    lims = {m: replace(limits, mode=m) for m in MODES}
    ctxs = {m: check_context(case, twin.structure, lims[m]) for m in MODES}
    direction = np.array([math.cos(heading), math.sin(heading)])
    memo: dict[float, dict[str, dict[str, float]]] = {}
    g = _evaluator(case, probe, ctxs, lims, direction, limits.mode, memo)
    off, name, br, at0 = _search(g, settings.max_offset_fraction * case.water_depth,
                                 settings.tolerance, guess)
    return LimitOffset(float(heading), off, name, br, at0)


# ---------------------------------------------------------------- dynamic allowance
def dynamic_allowance(case: Case, periods: float) -> dict[str, float]:
    """Wave-frequency amplitude of each check from a short simulation at zero offset.

    Runs ``periods`` wave periods of ``case`` (vessel offset zero) and takes half the range
    (max - min) over the last half of the run for the instantaneous flex-joint angles and
    the riser's largest von Mises stress; tensions are constant in this model (allowance
    0). Returns ``{check: amplitude}`` in the check's unit (rad, Pa).
    """
    calm = replace(case, vessel=replace(case.vessel, offset_x=0.0, offset_y=0.0))
    period = case.environment.wave.period
    res = simulate(calm, duration=periods * period, window=0.5 * periods * period)
    k0 = int(np.searchsorted(res.time, res.window_start))

    def half_range(name: str, scale: float = 1.0) -> float:
        v = res.series[name][k0:] * scale
        return 0.5 * float(v.max() - v.min()) if v.size else 0.0

    rad = math.pi / 180.0
    return {"upper_flex_joint_angle": half_range("upper_flex_joint_deg", rad),
            "lower_flex_joint_angle": half_range("lower_flex_joint_deg", rad),
            "riser_von_mises": half_range("riser_max_von_mises_Pa")}


def circle_case(case: Case, settings: Operability) -> Case:
    """``case`` with the circle's mesh (``settings.element_length``; 0 keeps the case's)."""
    if settings.element_length <= 0:
        return case
    return replace(case, mesh=replace(case.mesh, element_length=settings.element_length,
                                      elements=0))
