"""Drift-off and drive-off of the vessel from its present offset, with the riser's statics.

Along a heading theta (the unit vector e) from the start offset p, the vessel's position is
p + s e and (docs/operability.md, "Drift-off and drive-off")

    (M + A) s'' = 1/2 rho_a C_w A_w |U - s'| (U - s')        wind
                + 1/2 rho  C_c A_c |u - s'| (u - s')         current on the hull
                + C_wd H^2                                   mean wave drift
                + T                                          0 (drift-off) or T_max (drive-off)
                + e . R(p + s e)                             riser and drillstring

with the weather (wind U, surface current u, wave height H) taken along theta, the usual
collinear drift-off assumption, the bow into the weather (so the drift is in surge). R is
the horizontal force of the riser and the drillstring on the vessel in a static equilibrium
at that offset (the reaction at the vessel's prescribed dofs, K u - f), and the checks along
the path are those of the watch circle (:func:`.operability.check_utilisations`, the
connected-non-drilling limits) in the same statics: both come from static solves on a grid
of s per heading computed once (:func:`track_grid`), linearly interpolated in s. The
equation is integrated with the classical Runge-Kutta scheme at a fixed step, all headings
at once (:func:`drift_circle`).

The point of disconnect (POD) is the first time any check reaches 1; red is the time at
which the time left to the POD equals the disconnect (EDS) time, yellow the red time less
the warning time (both never before the start). No ROS, file or plotting code here.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from ..case.schema import Case
from ..engine.assembly import DISP, DRILLSTRING, RISER, Structure, X, Y
from ..engine.integrator import StepFailed
from ..engine.twin import Twin
from .limits import Limits
from .operability import (
    NO_LIMIT,
    SOLVE_FAILED,
    CheckContext,
    Operability,
    StaticProbe,
    check_context,
    check_utilisations,
)

#: Density of air [kg/m^3]: ISO 2533 standard atmosphere at sea level (15 deg C).
AIR_DENSITY = 1.225
#: Grid step of the statics along a track, as a fraction of the water depth [-] (20 m at
#: 2000 m: on the operational case the POD offsets move by at most 0.2 m against a 10 m
#: grid, for 44 % fewer solves; docs/operability.md).
GRID_STEP_FRACTION = 0.01
#: Modes of a run: thrusters off, or at full thrust along the heading.
MODES = ("drift", "drive")
#: Name reported when no check reaches its limit within the horizon.
NO_POD = "no_pod_within_horizon"
#: Mode of the limits the point of disconnect is found with.
POD_MODE = "connected_non_drilling"
#: Utilisation that stands for a failed static solve on a track's grid [-].
FAILED_UTILISATION = 1.0e3


# ---------------------------------------------------------------- the hull
@dataclass(frozen=True)
class HullLoads:
    """The environmental and thrust loads on the hull along a track (scalars)."""

    #: Mass plus surge added mass M + A [kg].
    mass: float
    #: 1/2 rho_a C_w A_w [kg/m] and the wind speed along the track U [m/s].
    wind: float
    wind_speed: float
    #: 1/2 rho C_c A_c [kg/m] and the surface current speed along the track u [m/s].
    current: float
    current_speed: float
    #: Loads independent of the motion: mean wave drift C_wd H^2 plus thrust [N].
    steady: float

    def force(self, velocity: NDArray | float) -> NDArray | float:
        """Environmental and thrust force along the track [N] at hull ``velocity`` [m/s]."""
        rw = self.wind_speed - velocity
        rc = self.current_speed - velocity
        return self.wind * np.abs(rw) * rw + self.current * np.abs(rc) * rc + self.steady


def hull_loads(case: Case, mode: str, wind_speed: float, current_speed: float,
               wave_height: float) -> HullLoads:
    """:class:`HullLoads` of ``case.vessel`` in the given weather (all along the track) for
    ``mode`` ("drift": thrusters off; "drive": ``vessel.max_thrust`` along the track)."""
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    v = case.vessel
    thrust = v.max_thrust if mode == "drive" else 0.0
    return HullLoads(v.mass + v.added_mass,
                     0.5 * AIR_DENSITY * v.wind_coefficient * v.wind_area, float(wind_speed),
                     0.5 * case.fluids.seawater_density * v.current_coefficient * v.current_area,
                     float(current_speed), v.wave_drift_coefficient * wave_height ** 2 + thrust)


def vessel_dofs(structure: Structure) -> tuple[NDArray, NDArray]:
    """The x and y displacement dofs that move with the vessel (as
    :func:`.operability.prescribed_at_offset` has them)."""
    s = structure
    nodes = [(RISER, node) for node in range(s.riser_last % s.nodes, s.nodes)]
    if s.pipes == 2:
        nodes.append((DRILLSTRING, s.nodes - 1))
    dx = np.array([int(s.dof(p, X, DISP)[n]) for p, n in nodes], int)
    dy = np.array([int(s.dof(p, Y, DISP)[n]) for p, n in nodes], int)
    return dx, dy


def riser_force_on_vessel(structure: Structure, u: NDArray, force_vector: NDArray,
                          dofs: tuple[NDArray, NDArray] | None = None) -> NDArray:
    """Horizontal force (east, north) [N] of the riser and the drillstring on the vessel in
    a static equilibrium ``u`` with the force vector f(u): minus the reaction K u - f at the
    dofs that move with the vessel."""
    dx, dy = vessel_dofs(structure) if dofs is None else dofs
    r = structure.stiffness @ u - force_vector
    return -np.array([r[dx].sum(), r[dy].sum()])


# ---------------------------------------------------------------- statics along a track
@dataclass(frozen=True)
class TrackGrid:
    """Statics at evenly spaced points along one track."""

    #: Heading [rad] and start offset (east, north) [m].
    heading: float
    start: NDArray
    #: Distances along the track [m] (from 0, step ``step``).
    s: NDArray
    step: float
    #: Force of the riser on the vessel along and across the track [N] (across: positive
    #: to the left of the heading).
    along: NDArray
    across: NDArray
    #: Utilisation of every check (connected-non-drilling limits) at each point [-].
    utilisation: dict[str, NDArray]
    #: The grid ends at the search range without reaching a limit.
    open_ended: bool


@dataclass(frozen=True)
class StaticPoint:
    """Statics at one offset: the checks' utilisations, the riser's force on the vessel
    (east, north) [N] and the displacements (None after a failed solve)."""

    utilisation: dict[str, float]
    force: NDArray
    u: NDArray | None


def static_point(probe: StaticProbe, limits: Limits, offset: NDArray,
                 guess: NDArray | None = None, previous: NDArray | None = None,
                 ctx: CheckContext | None = None) -> StaticPoint:
    """The :class:`StaticPoint` at ``offset`` (east, north) [m]; a failed solve counts as
    beyond every limit (:data:`.operability.SOLVE_FAILED`, with the force ``previous``).
    ``ctx``: the checks' context of ``probe.twin`` (made here when not given)."""
    twin = probe.twin
    lims = replace(limits, mode=POD_MODE)
    try:
        snap = probe.solve(offset, guess)
    except StepFailed:
        return StaticPoint({SOLVE_FAILED: math.inf},
                           np.zeros(2) if previous is None else previous, None)
    if ctx is None:
        ctx = check_context(twin.case, twin.structure, lims)
    assert probe.last_u is not None and probe.last_forces is not None
    force = riser_force_on_vessel(twin.structure, probe.last_u, probe.last_forces.vector)
    return StaticPoint(check_utilisations(twin.case, snap, ctx, lims), force, probe.last_u)


def track_grid(probe: StaticProbe, limits: Limits, heading: float, start: NDArray,
               step: float, s_max: float, beyond: int = 2,
               origin: StaticPoint | None = None) -> TrackGrid:
    """Static solves at s = 0, step, 2 step, ... along ``heading`` from ``start`` until
    ``beyond`` points past the first one where a check reaches its limit, or ``s_max``.

    ``origin``: the statics at ``start`` when known (shared by every heading). A failed
    solve counts as beyond every limit (:data:`.operability.SOLVE_FAILED`, with the force
    of the previous point).
    """
    twin = probe.twin
    ctx = check_context(twin.case, twin.structure, replace(limits, mode=POD_MODE))
    e = np.array([math.cos(heading), math.sin(heading)])
    n = np.array([-e[1], e[0]])
    pts: list[float] = []
    along: list[float] = []
    across: list[float] = []
    util: list[dict[str, float]] = []
    left = None
    k = 0
    sols: list[NDArray] = []
    force = np.zeros(2)
    while True:
        s = k * step
        # warm start: the line through the two previous solutions along the track (a few
        # Newton iterations where the nearest solution alone may need a hundred; a
        # quadratic through three needed more)
        guess = 2.0 * sols[-1] - sols[-2] if len(sols) >= 2 else None
        if k == 0 and origin is not None:
            pt = origin
        else:
            pt = static_point(probe, limits, start + s * e, guess, force, ctx)
        u, force = pt.utilisation, pt.force
        if pt.u is not None:
            sols.append(pt.u)
        fa, fc = float(force @ e), float(force @ n)
        pts.append(s)
        along.append(fa)
        across.append(fc)
        util.append(u)
        if left is None and max(u.values()) >= 1.0:
            left = beyond
        if left is not None:
            left -= 1
            if left < 0:
                break
        if s >= s_max:
            break
        k += 1
    names = sorted({name for d in util for name in d})
    # a failed solve (inf) becomes a large finite utilisation, so that the interpolation
    # between it and its neighbour crosses 1 instead of giving NaN
    table = {name: np.minimum(np.array([d.get(name, 0.0) for d in util]), FAILED_UTILISATION)
             for name in names}
    return TrackGrid(float(heading), np.asarray(start, float).copy(), np.array(pts), step,
                     np.array(along), np.array(across), table, left is None)


# ---------------------------------------------------------------- the time histories
@dataclass(frozen=True)
class DriftOff:
    """A drift-off or drive-off along one heading."""

    heading: float
    mode: str
    #: Times [s], distance along the track [m], offset from the well [m], speed [m/s].
    time: NDArray
    distance: NDArray
    offset: NDArray
    speed: NDArray
    #: Utilisation of every check along the path [-] (connected-non-drilling limits).
    utilisation: dict[str, NDArray]
    #: Point of disconnect: time [s], offset [m], governing check (:data:`NO_POD` and NaN
    #: when none is reached within the horizon).
    pod_time: float
    pod_offset: float
    governing: str
    #: Red and yellow points: time [s] from the start and offset [m] (NaN without a POD).
    red_time: float
    red_offset: float
    yellow_time: float
    yellow_offset: float
    #: What the numbers mean when they are not plain (empty otherwise).
    note: str = ""


@dataclass(frozen=True)
class DriftCircle:
    """Drift-offs (or drive-offs) along evenly spaced headings from one start offset."""

    runs: tuple[DriftOff, ...]
    mode: str
    start: NDArray
    disconnect_time: float
    warning_time: float
    horizon: float
    time_step: float
    #: The hull's loads (the same for every heading: the weather is taken along each one).
    loads: HullLoads
    #: Static solves, Newton iterations, wall time of the grids [s] and of the integration [s].
    solves: int
    iterations: int
    grid_seconds: float
    integration_seconds: float
    #: Largest |across| / max|along| force of the riser over the grids [-] (what the
    #: one-dimensional track leaves out).
    cross_ratio: float

    @property
    def headings(self) -> NDArray:
        return np.array([r.heading for r in self.runs])

    def worst(self) -> DriftOff:
        """The run with the earliest point of disconnect (the first one if none has one)."""
        times = [r.pod_time if math.isfinite(r.pod_time) else math.inf for r in self.runs]
        return self.runs[int(np.argmin(times))]


def _interp(table: NDArray, n: NDArray, s: NDArray, step: float) -> NDArray:
    """Linear interpolation (and extrapolation) of ``table`` [h, k] (rows of ``n`` valid
    points, spacing ``step``) at one ``s`` [h] per row."""
    x = s / step
    i = np.clip(np.floor(x).astype(np.int64), 0, n - 2)
    w = x - i
    rows = np.arange(table.shape[0])
    return table[rows, i] * (1.0 - w) + table[rows, i + 1] * w


def integrate(loads: HullLoads, restoring: Callable[[NDArray], NDArray], n: int,
              horizon: float, dt: float,
              stop: Callable[[NDArray, NDArray], bool] | None = None
              ) -> tuple[NDArray, NDArray, NDArray]:
    """Classical Runge-Kutta integration of (M + A) s'' = F_hull(s') + F_r(s) for ``n``
    tracks at once, from rest at s = 0, until ``horizon`` [s] or ``stop(t, s)`` is true.

    ``restoring(s)`` is the riser's force along each track [N] for the distances ``s`` [n].
    Returns the times [k], distances [k, n] and speeds [k, n].
    """
    m = loads.mass

    def acc(s: NDArray, v: NDArray) -> NDArray:
        return (loads.force(v) + restoring(s)) / m

    s = np.zeros(n)
    v = np.zeros(n)
    ts, ss, vs = [0.0], [s.copy()], [v.copy()]
    steps = int(math.ceil(horizon / dt - 1e-9))
    for k in range(1, steps + 1):
        a1 = acc(s, v)
        s2, v2 = s + 0.5 * dt * v, v + 0.5 * dt * a1
        a2 = acc(s2, v2)
        s3, v3 = s + 0.5 * dt * v2, v + 0.5 * dt * a2
        a3 = acc(s3, v3)
        s4, v4 = s + dt * v3, v + dt * a3
        a4 = acc(s4, v4)
        s = s + dt / 6.0 * (v + 2 * v2 + 2 * v3 + v4)
        v = v + dt / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
        ts.append(k * dt)
        ss.append(s.copy())
        vs.append(v.copy())
        if stop is not None and stop(np.array(ts[-1]), s):
            break
    return np.array(ts), np.array(ss), np.array(vs)


def _crossing(t: NDArray, u: NDArray) -> tuple[float, int]:
    """First time [s] at which ``u`` reaches 1 (linear between samples) and its sample."""
    over = np.nonzero(u >= 1.0)[0]
    if over.size == 0:
        return math.nan, -1
    k = int(over[0])
    if k == 0:
        return 0.0, 0
    a, b = u[k - 1], u[k]
    w = (1.0 - a) / (b - a) if b > a else 1.0
    return float(t[k - 1] + w * (t[k] - t[k - 1])), k


def points(t: NDArray, offset: NDArray, utilisation: dict[str, NDArray],
           disconnect_time: float, warning_time: float, horizon: float
           ) -> tuple[float, float, str, float, float, float, float, str]:
    """POD, red and yellow of one time history: (pod_time, pod_offset, governing, red_time,
    red_offset, yellow_time, yellow_offset, note)."""
    best = (math.inf, "", -1)
    for name, u in utilisation.items():
        tc, k = _crossing(t, u)
        if math.isfinite(tc) and tc < best[0]:
            best = (tc, name, k)
    t_pod, name, _ = best
    if not math.isfinite(t_pod):
        rest = float(offset[-1])
        return (math.nan, math.nan, NO_POD, math.nan, math.nan, math.nan, math.nan,
                f"no point of disconnect within {horizon:g} s (offset {rest:.1f} m at the "
                "end, the riser holding the vessel or the drift too slow)")
    at = float(np.interp(t_pod, t, offset))
    note = ""
    if t_pod == 0.0:
        note = f"{name} is beyond its limit at the start offset: disconnect now"
    t_red = t_pod - disconnect_time
    if t_red < 0.0:
        note = note or (f"the point of disconnect ({t_pod:.0f} s) comes sooner than the "
                        f"disconnect time ({disconnect_time:g} s): red at the start")
        t_red = 0.0
    t_yel = t_red - warning_time
    if t_yel < 0.0:
        note = note or (f"the red point ({t_red:.0f} s) comes sooner than the warning time "
                        f"({warning_time:g} s): yellow at the start")
        t_yel = 0.0
    return (t_pod, at, name, t_red, float(np.interp(t_red, t, offset)), t_yel,
            float(np.interp(t_yel, t, offset)), note)


def drift_circle(twin, limits: Limits, settings: Operability, mode: str = "drift",
                 headings: int | None = None, start: Sequence[float] | NDArray | None = None,
                 probe: StaticProbe | None = None,
                 progress: Callable[[int, int], None] | None = None,
                 heading_list: Sequence[float] | None = None) -> DriftCircle:
    """Drift-off (``mode="drift"``) or drive-off (``"drive"``) along evenly spaced headings.

    Parameters
    ----------
    twin
        A :class:`~drillriser_ros.engine.twin.Twin` at the present sea (its current profile
        is used in the statics, its surface current speed, wind speed and wave height on the
        hull; its state is not changed).
    limits
        Alarm limits; the connected-non-drilling ones define the point of disconnect.
    settings
        ``headings``, ``disconnect_time``, ``warning_time``, ``drift_horizon``,
        ``drift_time_step``, ``max_offset_fraction`` (the grid's range).
    start
        Start offset (east, north) [m] (default: the case's vessel offset).
    progress
        Called as ``progress(done_headings, headings)`` while the grids are computed.
    heading_list
        The headings [rad] instead of ``headings`` evenly spaced from 0.
    """
    case = twin.case
    if heading_list is not None:
        th = np.asarray(heading_list, float).reshape(-1)
        n = th.size
    else:
        n = int(settings.headings if headings is None else headings)
        th = np.arange(n) * (2 * math.pi / n)
    p = np.array([case.vessel.offset_x, case.vessel.offset_y] if start is None else start,
                 float)
    if probe is None:
        probe = StaticProbe(twin)
        probe.seed(twin.state.u)
    solves0, its0 = probe.solves, probe.iterations
    t0 = time.perf_counter()
    step = GRID_STEP_FRACTION * case.water_depth
    s_max = settings.max_offset_fraction * case.water_depth
    origin = static_point(probe, limits, p)
    grids = []
    for k, h in enumerate(th):
        grids.append(track_grid(probe, limits, float(h), p, step, s_max, origin=origin))
        if progress is not None:
            progress(k + 1, n)
    t_grid = time.perf_counter() - t0
    names = sorted({name for g in grids for name in g.utilisation})
    size = max(g.s.size for g in grids)
    counts = np.array([g.s.size for g in grids])

    def pad(a: NDArray) -> NDArray:
        out = np.full(size, a[-1], float)
        out[:a.size] = a
        return out

    along = np.array([pad(g.along) for g in grids])
    util = {name: np.array([pad(g.utilisation.get(name, np.zeros(g.s.size))) for g in grids])
            for name in names}
    s_end = np.array([g.s[-1] for g in grids])
    open_ended = np.array([g.open_ended for g in grids])
    cur = twin.sea.current[-1]
    wind = twin.inputs.wind_velocity
    loads = hull_loads(case, mode, float(np.hypot(*wind)), float(np.hypot(*cur)),
                       float(twin.inputs.wave_height))
    # a track is done once past the first grid point beyond a limit (there every check's
    # interpolant equals its value, so the crossing lies behind) or past an open grid's end
    worst = np.max([util[name] for name in names], axis=0)
    s_stop = np.array([g.s[int(np.argmax(w[:c] >= 1.0))] if np.any(w[:c] >= 1.0) else
                       math.inf for g, w, c in zip(grids, worst, counts, strict=True)])
    s_stop = np.where(open_ended, s_end, s_stop)
    done = np.full(n, False)

    def restoring(s: NDArray) -> NDArray:
        return _interp(along, counts, s, step)

    def stop(_t: NDArray, s: NDArray) -> bool:
        done[:] |= s >= s_stop
        return bool(done.all())

    t1 = time.perf_counter()
    t, s, v = integrate(loads, restoring, n, settings.drift_horizon, settings.drift_time_step,
                        stop)
    t_int = time.perf_counter() - t1
    runs = []
    for k, h in enumerate(th):
        # the history of a track ends where it leaves its grid (beyond it the statics
        # would be extrapolated)
        out = np.nonzero(s[:, k] > s_end[k])[0]
        kk = t.size if out.size == 0 else int(out[0]) + 1
        tk, sk = t[:kk], s[:kk, k]
        e = np.array([math.cos(h), math.sin(h)])
        pos = p[None, :] + sk[:, None] * e[None, :]
        off = np.hypot(pos[:, 0], pos[:, 1])
        uk = {name: _interp(np.repeat(util[name][k:k + 1], kk, axis=0),
                            np.full(kk, counts[k]), sk, step) for name in names}
        pod = points(tk, off, uk, settings.disconnect_time, settings.warning_time,
                     settings.drift_horizon)
        if pod[2] == NO_POD and open_ended[k] and sk[-1] > s_end[k]:
            pod = (*pod[:2], NO_LIMIT, *pod[3:7],
                   f"no check reaches its limit within the search range ({s_end[k]:.0f} m "
                   "along the track)")
        runs.append(DriftOff(float(h), mode, tk, sk, off, v[:kk, k], uk, *pod))
    cross = max(float(np.max(np.abs(g.across))) / max(float(np.max(np.abs(g.along))), 1e-9)
                for g in grids)
    return DriftCircle(tuple(runs), mode, p, settings.disconnect_time, settings.warning_time,
                       settings.drift_horizon, settings.drift_time_step, loads,
                       probe.solves - solves0, probe.iterations - its0, t_grid, t_int, cross)


def drift_now(twin, limits: Limits, settings: Operability, offset: Sequence[float],
              heading: float | None = None, probe: StaticProbe | None = None) -> DriftOff:
    """A drift-off starting now at ``offset`` (east, north) [m] in the twin's present sea.

    ``heading`` [rad] of the drift: by default the direction of the present offset, or at
    the well centre (under 1 m) the waves' direction of travel (the mean wave drift is the
    largest of the hull's loads in a calm-wind sea; docs/operability.md).
    """
    off = np.asarray(offset, float).reshape(2)
    if heading is None:
        heading = (math.atan2(off[1], off[0]) if float(np.hypot(*off)) >= 1.0 else
                   math.radians(twin.inputs.wave_direction))
    return drift_circle(twin, limits, settings, mode="drift", start=off, probe=probe,
                        heading_list=[heading]).runs[0]


# ---------------------------------------------------------------- a dynamic check
@dataclass(frozen=True)
class DynamicCheck:
    """A twin stepped along a drift's path, checked against the same limits."""

    heading: float
    #: First time [s] a check reaches its limit in the twin, the offset [m] there and the
    #: check (NaN, NaN, :data:`NO_POD` if none within the path).
    pod_time: float
    pod_offset: float
    governing: str
    #: Static POD of the path [s] (for comparison).
    static_pod_time: float
    #: Largest |dynamic - static| utilisation per check before the static POD [-].
    largest_difference: dict[str, float]
    #: Time steps taken and the sampling interval of the checks [s].
    steps: int
    sample: float


def dynamic_check(case: Case, run: DriftOff, limits: Limits, start: Sequence[float] | NDArray,
                  sample: float = 1.0) -> DynamicCheck:
    """Step a :class:`~drillriser_ros.engine.twin.Twin` of ``case`` (from its static
    equilibrium at ``start``) along the path of ``run``, setting the vessel offset every
    time step, and check it every ``sample`` seconds of model time (the offset follower's
    speed and acceleration bounds are raised so that they do not hold the vessel back).
    """
    p = np.asarray(start, float).reshape(2)
    e = np.array([math.cos(run.heading), math.sin(run.heading)])
    vmax = float(np.max(np.abs(run.speed))) if run.speed.size else 0.0
    amax = float(np.max(np.abs(np.diff(run.speed)) / np.diff(run.time))) \
        if run.time.size > 1 else 0.0
    v = case.vessel
    c = replace(case, vessel=replace(v, offset_x=float(p[0]), offset_y=float(p[1]),
                                     max_speed=max(v.max_speed, 2.0 * vmax + 1.0),
                                     max_acceleration=max(v.max_acceleration, 2.0 * amax)))
    twin = Twin(c, start_static=True)
    lims = replace(limits, mode=POD_MODE)
    ctx = check_context(c, twin.structure, lims)
    dt = c.time.step
    every = max(1, int(round(sample / dt)))
    worst: dict[str, float] = {}
    found = (math.nan, math.nan, NO_POD)
    k = 0
    while twin.time < run.time[-1] - 0.5 * dt:
        s_next = float(np.interp(twin.time + dt, run.time, run.distance))
        twin.set_inputs(vessel_offset=p + s_next * e)
        twin.step(dt)
        k += 1
        if k % every:
            continue
        u = check_utilisations(c, twin.snapshot(), ctx, lims)
        t = twin.time
        if not t > run.pod_time:
            for name, series in run.utilisation.items():
                if name in u and math.isfinite(u[name]):
                    d = abs(u[name] - float(np.interp(t, run.time, series)))
                    worst[name] = max(worst.get(name, 0.0), d)
        name = max(u, key=lambda n: u[n])
        if u[name] >= 1.0:
            off = float(np.hypot(*twin.applied_offset))
            found = (t, off, name)
            break
    return DynamicCheck(run.heading, *found, run.pod_time, worst, k, every * dt)
