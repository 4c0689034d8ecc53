"""The live watch circle: a background worker process, its triggers and its diagnostics.

:class:`WatchCircleManager` owns one worker process (``multiprocessing`` *spawn* context,
``concurrent.futures.ProcessPoolExecutor`` with one worker on the idle scheduling policy
(:func:`.lifeline.init_worker`), ending with the node by
:mod:`.lifeline`) that computes the circle
(:func:`drillriser_ros.assessments.operability.watch_circle`) and the tension advisory for
a :class:`CircleJob` (the case, the present sea state and operating values). The node
calls :meth:`WatchCircleManager.poll` from a timer: it collects a finished result, and
submits a new job at start and whenever the sea state moved past the thresholds
(``operability.current_speed_threshold``, ``current_direction_threshold``,
``wave_height_threshold``) or the operating values changed, at most every
``operability.update_period`` s; an offset moved by ``operability.offset_threshold``
re-runs the (fast) tension advisory alone. Nothing here blocks: the engine and the
publishers never wait for a circle.

The jobs themselves are :mod:`.watch_circle_worker` (what the worker process imports);
messages are built by :mod:`.watch_circle_msgs`; :func:`attach` wires it all into a
running node and :class:`ReplayWatchCircle` into ``drillriser replay``. No rclpy import at
module level.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import replace
from typing import Any

import numpy as np

from ..assessments import drift_off as drift
from ..assessments import operability as op
from ..assessments import tension_advice as ta
from ..assessments import vessel_drift as vd
from ..assessments.limits import ERROR, OK, WARN, Limits, level_from_utilisation
from ..case.schema import Case
from ..engine.environment import SeaInputs
from . import background
from .diagnostics import Status, fmt
from .watch_circle_worker import (
    WORKER_NICE,
    CircleJob,
    CircleResult,
    Worker,
    compute_job,
)

#: Topic of the watch-circle markers.
TOPIC = "riser/watch_circle"
#: Diagnostic check names (``"<node>: <name>"``).
CIRCLE_CHECK = "watch_circle"
TENSION_CHECK = "tension_advice"
#: Message of the red-circle ERROR (distinct from the yellow one).
DISCONNECT = "disconnect point reached"
#: Message of the red-circle ERROR when the disconnect limits are exceeded at zero offset.
NO_SAFE_OFFSET = "no safe offset"
#: Message of the yellow-circle ERROR when the drilling limits are exceeded at zero offset.
NO_DRILLING_OFFSET = "no drilling offset"
#: Offset trail: one point every TRAIL_PERIOD s, at most TRAIL_POINTS points.
TRAIL_PERIOD = 2.0
TRAIL_POINTS = 300
#: Below this surface current speed the current direction is not compared [m/s].
CALM_CURRENT = 0.05


# ---------------------------------------------------------------- the node side
def surface_current(current: Any) -> tuple[float, float]:
    """(speed [m/s], direction of travel [deg]) of a current vector (east, north)."""
    c = np.asarray(current, float).reshape(2)
    return float(np.hypot(*c)), float(math.degrees(math.atan2(c[1], c[0])))


def exceeded_at_centre(circle: op.WatchCircle, mode: str) -> str | None:
    """The check most over its limit at zero offset in ``mode`` (``"drilling"`` or
    ``"connected_non_drilling"``), None when every check is within its limit there."""
    over = [(u, name) for name, u in circle.zero_offset.get(mode, {}).items()
            if not u < 1.0]  # NaN counts as over
    if not over:
        return None
    return max(over, key=lambda x: math.inf if math.isnan(x[0]) else x[0])[1]


def centre_text(circle: op.WatchCircle, mode: str) -> str | None:
    """ "no safe offset: <check> is exceeded at the well centre" (``mode`` connected non-
    drilling) or "no drilling offset: ..." (drilling), None when nothing is exceeded there."""
    name = exceeded_at_centre(circle, mode)
    if name is None:
        return None
    head = NO_SAFE_OFFSET if mode == "connected_non_drilling" else NO_DRILLING_OFFSET
    return f"{head}: {name} is exceeded at the well centre"


def angle_difference(a_deg: float, b_deg: float) -> float:
    """Smallest difference of two directions [deg] (0..180)."""
    d = abs(a_deg - b_deg) % 360.0
    return min(d, 360.0 - d)


class WatchCircleManager:
    """Keeps a watch circle current for a running twin (see the module docstring).

    Parameters
    ----------
    case, settings, limits
        The node's case, ``operability.*`` settings and alarm limits.
    executor_factory
        Builds the executor (default: one spawned worker process); tests may pass one.
    """

    def __init__(self, case: Case, settings: op.Operability, limits: Limits,
                 executor_factory: Callable[[], Any] | None = None,
                 offset_threshold: float = 5.0) -> None:
        self.case = case
        self.settings = settings
        self.limits = limits
        self.offset_threshold = float(offset_threshold)
        self._factory = executor_factory or (lambda: background.spawn_pool(WORKER_NICE))
        self._pool: Any = None
        self._pending: Future | None = None
        self._pending_job: CircleJob | None = None
        self._job_id = 0
        #: The latest circle and tension advice, and the job each came from.
        self.circle: op.WatchCircle | None = None
        self.advice: ta.TensionAdvice | None = None
        self.circle_job: CircleJob | None = None
        self.advice_job: CircleJob | None = None
        #: The latest drift-off from a job's offset (docs/operability.md, "Live").
        self.drift_off: vd.DriftOff | None = None
        #: The latest drive-off (full thrust) from a job's offset and where its heading
        #: came from (the vessel's heading or the offset's direction).
        self.drive_off: vd.DriftOff | None = None
        self.drive_off_note = ""
        #: The latest vessel heading [rad, counter-clockwise from east] (None: not known).
        self.heading: float | None = None
        self.error = ""
        self.circles = 0
        self.last_result_time = math.nan
        self._last_submit = -math.inf
        self._circle_time = math.nan
        self._current0 = np.zeros(2)
        self._pending_current = np.zeros(2)
        self.drift = drift.DriftFilter(settings.drift_filter_time)
        self.trail: deque[tuple[float, float]] = deque(maxlen=TRAIL_POINTS)
        self._trail_t = -math.inf
        self.offset = np.zeros(2)
        self._level = OK
        self.closed = False
        #: Put the circle's wall-clock compute time in the status (off for replay).
        self.report_compute_time = True
        # (inputs, (live circle, position, heading index)) of the last evaluation, and
        # (advice, make, status) of the last tension status: both are asked for at every
        # publication while their inputs change at 1 Hz at most
        self._eval_cache: tuple | None = None
        self._tension_cache: tuple | None = None

    # ------------------------------------------------------------------ observations
    def observe(self, t: float, offset: Any, heading: float | None = None) -> None:
        """Record the vessel offset (east, north) [m] at node time ``t`` [s] and, when
        known, its heading [rad, counter-clockwise from east] (the drive-off's direction)."""
        off = np.asarray(offset, float).reshape(2)
        if not np.all(np.isfinite(off)):
            return
        if heading is not None and math.isfinite(heading):
            self.heading = float(heading)
        self.offset = off.copy()
        self.drift.update(t, off)
        if t - self._trail_t >= TRAIL_PERIOD:
            self.trail.append((float(off[0]), float(off[1])))
            self._trail_t = t

    @property
    def red_drift_speed(self) -> float:
        """Drift speed of the live red circle [m/s]: the filtered rate, at least the floor."""
        return max(self.drift.speed, self.settings.drift_speed_floor)

    def live_circle(self) -> op.WatchCircle | None:
        """The latest circle with its red circle for the present drift speed."""
        if self.circle is None:
            return None
        return self.circle.with_drift(self.red_drift_speed)

    # ------------------------------------------------------------------ triggers
    def reason(self, t: float, job: CircleJob, current: Any) -> str:
        """Why a new circle is due ('' if not): start, sea state or operating change."""
        last = self.circle_job
        if self.circle is None or last is None:  # first circle, or retry after a failure
            retry = min(self.settings.update_period, 10.0)
            return "" if t - self._circle_time < retry else "start"
        if t - self._circle_time < self.settings.update_period:
            return ""
        s = self.settings
        v0, d0 = surface_current(self._current0)
        v1, d1 = surface_current(current)
        if abs(v1 - v0) > s.current_speed_threshold:
            return f"current speed {v0:.2f} -> {v1:.2f} m/s"
        if max(v0, v1) > CALM_CURRENT and angle_difference(d0, d1) > \
                s.current_direction_threshold:
            return f"current direction {d0:.0f} -> {d1:.0f} deg"
        if abs(job.inputs.wave_height - last.inputs.wave_height) > s.wave_height_threshold:
            return f"wave height {last.inputs.wave_height:.1f} -> {job.inputs.wave_height:.1f} m"
        if (job.riser_top_tension_ratio, job.drillstring_top_tension_ratio,
                job.weight_on_bit) != (last.riser_top_tension_ratio,
                                       last.drillstring_top_tension_ratio, last.weight_on_bit):
            return "operating values changed"
        if job.settings != last.settings or job.limits != last.limits:
            return "settings changed"
        return ""

    def _advice_due(self, job: CircleJob) -> bool:
        last = self.advice_job
        if last is None:
            return False
        moved = math.hypot(job.offset[0] - last.offset[0], job.offset[1] - last.offset[1])
        return moved > self.offset_threshold or (
            job.riser_top_tension_ratio != last.riser_top_tension_ratio)

    def poll(self, t: float, inputs: SeaInputs, current: Any, operating: dict[str, float]
             ) -> bool:
        """Collect a finished result and submit a new job when due; never blocks.

        ``t`` node time [s]; ``inputs`` the twin's sea inputs; ``current`` the present
        surface current (east, north) [m/s] as the twin sees it (law or table);
        ``operating`` the riser / drillstring top tension ratios and weight on bit.
        Returns True when a new result was taken in.
        """
        if self.closed:
            return False
        got = False
        if self._pending is not None and self._pending.done():
            got = self._collect(t)
        if self._pending is not None:
            return got
        job = CircleJob(self._job_id + 1, self.case, inputs,
                        float(operating["riser_top_tension_ratio"]),
                        float(operating["drillstring_top_tension_ratio"]),
                        float(operating["weight_on_bit"]),
                        (float(self.offset[0]), float(self.offset[1])), self.limits,
                        self.settings, heading=self.heading)
        why = self.reason(t, job, current)
        if not why and not self._advice_due(job):
            return got
        if t - self._last_submit < min(self.settings.update_period, 5.0) and why != "start":
            return got
        if not why:
            job = replace(job, circle=False)
        self._submit(t, job, current)
        return got

    def _submit(self, t: float, job: CircleJob, current: Any) -> None:
        if self._pool is None:
            self._pool = self._factory()
        self._job_id = job.job_id
        self._pending = self._pool.submit(compute_job, job)
        self._pending_job = job
        self._pending_current = np.asarray(current, float).reshape(2).copy()
        self._last_submit = t
        if job.circle:  # hold further circles for update_period from now
            self._circle_time = t

    def _collect(self, t: float) -> bool:
        fut, job = self._pending, self._pending_job
        self._pending = self._pending_job = None
        assert fut is not None and job is not None
        try:
            res: CircleResult = fut.result()
        except Exception as exc:  # noqa: BLE001 - a dead worker is reported, then replaced
            self.error = f"worker failed: {type(exc).__name__}: {exc}"
            self._restart_pool()
            return False
        self.last_result_time = t
        if res.error:
            self.error = res.error
            return False
        self.error = ""
        if res.circle is not None:
            self.circle = res.circle
            self.circle_job = job
            self._current0 = self._pending_current
            self.circles += 1
        if res.advice is not None:
            self.advice = res.advice
            self.advice_job = job
        if res.drift is not None:
            self.drift_off = res.drift
        if res.drive is not None:
            self.drive_off, self.drive_off_note = res.drive, res.drive_note
        return True

    def _restart_pool(self) -> None:
        pool, self._pool = self._pool, None
        background.stop_pool(pool)

    def wait(self, timeout: float = 60.0, poll: Callable[[], Any] | None = None) -> bool:
        """Block until the pending job is done (for tests and tools, never in the node)."""
        return background.wait_done(lambda: self._pending, timeout)

    def close(self) -> None:
        """Stop the worker process (a running job is abandoned)."""
        self.closed = True
        pool, self._pool = self._pool, None
        background.stop_pool(pool, terminate=True)

    # ------------------------------------------------------------------ diagnostics
    def position(self) -> drift.CirclePosition | None:
        """Where the vessel is relative to the live circle (None before the first one)."""
        ev = self._evaluate()
        return None if ev is None else ev[1]

    def _evaluate(self) -> tuple[op.WatchCircle, drift.CirclePosition, int] | None:
        """(live circle, position, index of the nearest heading), recomputed only when the
        circle, the offset or the drift speed changed (None before the first circle)."""
        if self.circle is None:
            return None
        speed = self.drift.speed
        key = (float(self.offset[0]), float(self.offset[1]), speed,
               self.settings.drift_speed_floor)
        cached = self._eval_cache
        if cached is not None and cached[0] is self.circle and cached[1] == key:
            return cached[2]
        circle = self.live_circle()
        assert circle is not None
        pos = drift.circle_position(circle, self.offset, speed)
        k = int(np.argmin([angle_difference(math.degrees(h), math.degrees(pos.heading))
                           for h in circle.headings]))
        self._eval_cache = (self.circle, key, (circle, pos, k))
        return circle, pos, k

    def statuses(self, make: Callable[[str, int, str, list], Status], now: float
                 ) -> list[Status]:
        """``watch_circle`` and ``tension_advice`` statuses; ``make(check, level, message,
        values)`` builds a Status (e.g. :meth:`Updater.status`)."""
        return [self.circle_status(make, now, self.circle_level()),
                self.tension_status(make)]

    def circle_level(self) -> int:
        """The ``watch_circle`` level now. It advances the alarm hysteresis: call it once
        per publication, then :meth:`circle_status` with its value for the text."""
        ev = self._evaluate()
        if ev is None:
            return WARN if self.error else OK
        pos = ev[1]
        level = level_from_utilisation(pos.yellow_fraction, self._level,
                                       self.limits.warn_fraction,
                                       self.limits.hysteresis_fraction)
        self._level = level
        return ERROR if pos.to_red <= 0.0 else level

    def circle_status(self, make: Callable, now: float, level: int) -> Status:
        """The ``watch_circle`` status at ``level`` (from :meth:`circle_level`), with its
        message and key/values; ``now`` node time [s] (for the circle's age)."""
        ev = self._evaluate()
        if ev is None:
            if self.error:
                return make(CIRCLE_CHECK, WARN, f"watch circle unavailable: {self.error}",
                            [("error", self.error)])
            return make(CIRCLE_CHECK, OK, "computing the first watch circle",
                        [("offset_m", fmt(float(np.hypot(*self.offset))))])
        circle, pos, k = ev
        kv = [("offset_heading_deg", fmt(math.degrees(pos.heading))),
              ("offset_m", fmt(pos.offset)),
              ("yellow_radius_m", fmt(pos.yellow)), ("red_radius_m", fmt(pos.red)),
              ("distance_to_yellow_m", fmt(pos.to_yellow)),
              ("distance_to_red_m", fmt(pos.to_red)),
              ("drift_speed_m_s", fmt(pos.drift_speed)),
              ("time_to_red_s", fmt(pos.time_to_red)),
              ("red_drift_speed_m_s", fmt(circle.drift_speed)),
              ("disconnect_time_s", fmt(circle.disconnect_time)),
              ("yellow_fraction", fmt(pos.yellow_fraction)),
              ("yellow_governing", circle.drilling_governing[k]),
              ("red_governing", circle.non_drilling_governing[k]),
              ("circle_current_m_s", fmt(float(np.hypot(*circle.surface_current)))),
              ("circle_age_s", fmt(now - self._circle_time)),
              ("circles_computed", str(self.circles))]
        if self.drift_off is not None:  # a drift-off from the last job's offset
            d = self.drift_off
            kv += [("drift_off_time_to_pod_s", fmt(d.pod_time)),
                   ("drift_off_time_to_red_s", fmt(d.red_time)),
                   ("drift_off_governing", d.governing),
                   ("drift_off_heading_deg", fmt(math.degrees(d.heading)))]
        if self.drive_off is not None:  # a drive-off from the last job's offset
            d = self.drive_off
            kv += [("drive_off_time_to_pod_s", fmt(d.pod_time)),
                   ("drive_off_time_to_red_s", fmt(d.red_time)),
                   ("drive_off_governing", d.governing),
                   ("drive_off_heading_deg", fmt(math.degrees(d.heading))),
                   ("drive_off_note", self.drive_off_note)]
        if self.report_compute_time:  # wall time: left out where outputs must repeat
            kv.append(("circle_compute_s", fmt(circle.seconds)))
        if self.error:
            kv.append(("last_error", self.error))
        where = (f"offset {pos.offset:.1f} m at {math.degrees(pos.heading):.0f} deg")
        if pos.to_red <= 0.0:
            centre = centre_text(circle, "connected_non_drilling") if pos.red <= 0.0 else None
            if centre is not None:
                return make(CIRCLE_CHECK, ERROR, f"{centre} ({where})", kv)
            return make(CIRCLE_CHECK, ERROR, f"{DISCONNECT}: {where} is beyond the red circle "
                        f"({pos.red:.1f} m)", kv)
        ttr = (f", {pos.time_to_red:.0f} s to red at {pos.drift_speed:.2f} m/s"
               if math.isfinite(pos.time_to_red) else "")
        if level == ERROR:
            centre = centre_text(circle, "drilling") if pos.yellow <= 0.0 else None
            if centre is not None:
                return make(CIRCLE_CHECK, ERROR, f"{centre} ({where}, {pos.to_red:.1f} m to "
                            f"red{ttr})", kv)
            return make(CIRCLE_CHECK, ERROR, f"beyond the yellow circle: {where}, drilling limit "
                        f"{pos.yellow:.1f} m ({circle.drilling_governing[k]}){ttr}", kv)
        text = (f"{where}: {pos.to_yellow:.1f} m to yellow, {pos.to_red:.1f} m to red{ttr}")
        return make(CIRCLE_CHECK, level, ("approaching the yellow circle: " if level == WARN
                                          else "") + text, kv)

    def tension_status(self, make: Callable) -> Status:
        """The ``tension_advice`` status (rebuilt only when the advice changed)."""
        cached = self._tension_cache
        if cached is not None and cached[0] is self.advice and cached[1] == make:
            return cached[2]
        st = self._tension_status_of(make)
        self._tension_cache = (self.advice, make, st)
        return st

    def _tension_status_of(self, make: Callable) -> Status:
        a = self.advice
        if a is None:
            return make(TENSION_CHECK, OK, "computing the tension advice", [])
        kv = [("api_minimum_top_tension_N", fmt(a.api_minimum)),
              ("api_minimum_slip_ring_tension_N", fmt(a.api_slip_ring_minimum)),
              ("required_top_tension_N", fmt(a.required)),
              ("advised_top_tension_N", fmt(a.advised)),
              ("present_top_tension_N", fmt(a.present)),
              ("required_top_tension_ratio", fmt(a.required_ratio)),
              ("governing", a.governing), ("mud_density_kg_m3", fmt(a.mud_density)),
              ("advice_offset_m", fmt(float(math.hypot(*a.offset)))),
              ("upper_flex_joint_deg", fmt(math.degrees(a.angles[0]))),
              ("lower_flex_joint_deg", fmt(math.degrees(a.angles[1])))]
        kn = 1e-3
        need = (f"flex joints need {a.required * kn:.0f} kN" if math.isfinite(a.required)
                else "no tension in range keeps the flex joints within the drilling limit")
        text = (f"top tension {a.present * kn:.0f} kN; API RP 16Q minimum "
                f"{a.api_minimum * kn:.0f} kN, {need}")
        if a.present < a.advised:
            return make(TENSION_CHECK, WARN, f"raise top tension: {text}", kv)
        return make(TENSION_CHECK, OK, text, kv)


# ---------------------------------------------------------------- node glue
#: ROS parameters ``operability.*`` of the node (the Operability fields, plus the
#: advisory's offset threshold).
def parameter_defaults() -> dict[str, Any]:
    """{parameter name: default} of the ``operability.*`` node parameters."""
    out = {f"operability.{f.name}": getattr(op.Operability(), f.name)
           for f in dataclasses.fields(op.Operability)}
    out["operability.enabled"] = True
    out["operability.offset_threshold"] = 5.0
    return out


class InProcessExecutor(background.InProcessExecutor):
    """Runs each job at once in the calling process on its own :class:`Worker`
    (deterministic: the results depend only on the jobs it was given; for replay)."""

    def __init__(self) -> None:
        super().__init__(Worker(), compute_job)
