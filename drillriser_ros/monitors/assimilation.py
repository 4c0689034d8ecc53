"""The twin against the riser's own measurements: residuals and the current they imply.

:class:`ModelVsMeasured` keeps, for a sliding window of ``window`` seconds (60 s by
default) of node time, every measured sample of ``riser/measured/joint_states`` beside the
model's angles at that instant and the vessel offset: the instantaneous and the window's
mean residual (measured - model) per joint and axis give the ``model_vs_measured`` status
(WARN / ERROR on the mean, STALE without measurements), and the window's mean measured
angles and offset are what the current is fitted to.

:class:`CurrentEstimator` keeps one worker process (the *spawn* pool of the watch circle,
:func:`.lifeline.init_worker` on the idle policy) that fits the surface current to those
means (:mod:`.current_estimate_worker`) every ``period`` seconds while the measurement is
fresh; a stale measurement freezes the estimate (and the ``current_estimate`` status says
so). Nothing here blocks. No rclpy import.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Mapping
from concurrent.futures import Future
from typing import Any

import numpy as np

from ..assessments.current_estimate import ANGLE_NAMES, CurrentEstimate, joint_angles
from ..assessments.limits import ERROR, OK, STALE, WARN
from ..case.schema import Case
from ..engine.current import law_profile
from . import background
from .current_estimate_worker import EstimateJob, EstimateResult, Worker, compute_estimate
from .diagnostics import Status, fmt
from .watch_circle_worker import WORKER_NICE

#: Diagnostic check names (``"<node>: <name>"``).
RESIDUAL_CHECK = "model_vs_measured"
ESTIMATE_CHECK = "current_estimate"
#: Default thresholds on the window's mean residual [deg] and the window [s].
DEFAULT_WARN_DEG = 0.5
DEFAULT_ERROR_DEG = 1.0
DEFAULT_WINDOW_S = 60.0
#: Depths of ``sea_state/current_profile_estimate`` as fractions of the water depth.
PROFILE_FRACTIONS = (0.0, 0.02, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)

#: The ``assimilation.*`` node parameters: name -> (default, description, (lo, hi) or None).
#: The node declares them; a replay reads the same names from its parameter mapping.
PARAMETERS: dict[str, tuple[Any, str, tuple[float, float] | None]] = {
    "assimilation.warn_deg": (DEFAULT_WARN_DEG, "model_vs_measured WARN on a window-mean "
                              "residual of [deg]", (0.0, 45.0)),
    "assimilation.error_deg": (DEFAULT_ERROR_DEG, "model_vs_measured ERROR on a window-mean "
                               "residual of [deg]", (0.0, 45.0)),
    "assimilation.window": (DEFAULT_WINDOW_S, "window of the mean residuals and of the fit "
                            "[s]", (1.0, 3600.0)),
    "assimilation.period": (10.0, "seconds between two current fits [s]", (1.0, 3600.0)),
    "assimilation.min_span": (30.0, "time the window's samples cover before a fit [s]",
                              (0.0, 3600.0)),
    "assimilation.angle_std_deg": (0.05, "standard deviation of one window-mean measured "
                                   "angle [deg]", (1e-4, 10.0)),
    "assimilation.poor_fit_deg": (0.1, "fit RMS above which the estimate is a poor fit and "
                                  "not used [deg]", (1e-4, 10.0)),
    "assimilation.use_estimate": (False, "run the twin on the estimated surface current "
                                  "while no fresh sea_state/current or current_profile is "
                                  "present", None),
}


def _deg(v: float) -> str:
    return "nan" if not math.isfinite(v) else f"{math.degrees(v):.4f}"


class ModelVsMeasured:
    """Residuals (measured - model) of the flex-joint angles over a sliding window.

    Parameters
    ----------
    warn_deg, error_deg
        WARN / ERROR when the window's mean residual of any angle reaches these [deg].
    window
        Length of the sliding window [s].
    timeout
        Measurement age beyond which the status is STALE [s].
    """

    def __init__(self, warn_deg: float = DEFAULT_WARN_DEG, error_deg: float = DEFAULT_ERROR_DEG,
                 window: float = DEFAULT_WINDOW_S, timeout: float = 5.0) -> None:
        self.warn_deg = float(warn_deg)
        self.error_deg = float(error_deg)
        self.window = float(window)
        self.timeout = float(timeout)
        #: (sample time [s], measured [4] rad, model [4] rad, offset [2] m) in time order.
        self.samples: deque[tuple[float, np.ndarray, np.ndarray, np.ndarray]] = deque()
        #: (sample time [s], rows (z [m], measured x, y [rad], model x, y [rad]) [k, 5]).
        self.inclinations: deque[tuple[float, np.ndarray]] = deque()
        self.last_time: float | None = None
        self.count = 0
        self.inclination_count = 0

    def observe(self, t: float, measured: Mapping[str, float], model: Any,
                offset: Any) -> np.ndarray:
        """Record one measured sample at node time ``t`` [s] ({angle name: rad}) with the
        model's four angles [rad] and the vessel offset (east, north) [m] at that time.
        Returns the sample's residual [4] rad (NaN where not measured)."""
        meas = np.array([float(measured.get(n, math.nan)) for n in ANGLE_NAMES])
        mod = np.asarray(model, float).reshape(len(ANGLE_NAMES)).copy()
        off = np.asarray(offset, float).reshape(2).copy()
        if self.samples and t < self.samples[-1][0]:  # out of order: start again
            self.samples.clear()
        self.samples.append((float(t), meas, mod, off))
        self.last_time = float(t) if self.last_time is None else max(self.last_time, float(t))
        self.count += 1
        self._trim(self.last_time)
        return meas - mod

    def observe_inclinations(self, t: float, rows: Any, snap: Any) -> np.ndarray:
        """Record one ``riser/measured/inclinations`` sample at node time ``t`` [s] (rows
        (z [m], x, y [rad])) with the model's inclinations at those heights (``snap``: the
        snapshot at that time; atan of the riser's slope, linear between node levels of the
        riser span). Returns the residual [k, 2] rad (measured - model)."""
        a = np.asarray(rows, float).reshape(-1, 3)
        model = model_inclinations(snap, a[:, 0])
        # out of order (each stream on its own: the inclinations are stamped at arrival)
        if self.inclinations and t < self.inclinations[-1][0]:
            self.inclinations.clear()
        self.inclinations.append((float(t), np.column_stack([a, model])))
        self.last_time = float(t) if self.last_time is None else max(self.last_time, float(t))
        self.inclination_count += 1
        self._trim(self.last_time)
        return a[:, 1:] - model

    def inclination_means(self) -> list[tuple[float, np.ndarray, int]]:
        """Per inclinometer height in the window (z rounded to 1 cm): (z [m], mean residual
        (x, y) [rad], samples)."""
        acc: dict[float, list[np.ndarray]] = {}
        for _, rows in self.inclinations:
            for r in rows:
                acc.setdefault(round(float(r[0]), 2), []).append(r[1:3] - r[3:5])
        return [(z, np.mean(v, axis=0), len(v)) for z, v in sorted(acc.items())]

    def _trim(self, now: float) -> None:
        while self.samples and self.samples[0][0] < now - self.window - 1e-9:
            self.samples.popleft()
        while self.inclinations and self.inclinations[0][0] < now - self.window - 1e-9:
            self.inclinations.popleft()

    def stale(self, now: float) -> bool:
        """No measurement yet, or the latest one older than :attr:`timeout`."""
        return self.last_time is None or now - self.last_time > self.timeout

    def span(self) -> float:
        """Time covered by the window's samples [s]."""
        return self.samples[-1][0] - self.samples[0][0] if self.samples else 0.0

    def instantaneous(self) -> np.ndarray:
        """The latest sample's residual [4] rad (NaN where not measured or none yet)."""
        if not self.samples:
            return np.full(len(ANGLE_NAMES), math.nan)
        _, meas, mod, _ = self.samples[-1]
        return meas - mod

    def means(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The window's means: residual [4] rad, measured [4] rad, model [4] rad, offset
        [2] m (NaN for an angle never measured in the window)."""
        if not self.samples:
            nan4 = np.full(len(ANGLE_NAMES), math.nan)
            return nan4, nan4.copy(), nan4.copy(), np.full(2, math.nan)
        meas = np.array([s[1] for s in self.samples])
        mod = np.array([s[2] for s in self.samples])
        off = np.array([s[3] for s in self.samples])
        seen = np.isfinite(meas)
        n = seen.sum(axis=0)
        with np.errstate(invalid="ignore", divide="ignore"):
            mean_meas = np.where(n > 0, np.where(seen, meas, 0.0).sum(axis=0) / n, math.nan)
            mean_mod = np.where(n > 0, np.where(seen, mod, 0.0).sum(axis=0) / n, math.nan)
        return mean_meas - mean_mod, mean_meas, mean_mod, off.mean(axis=0)

    def status(self, now: float) -> tuple[int, str, list[tuple[str, str]]]:
        """(level, message, key-values) of the ``model_vs_measured`` check at ``now`` [s]."""
        self._trim(now)
        kv: list[tuple[str, str]] = [("window_s", fmt(self.window)),
                                     ("warn_deg", fmt(self.warn_deg)),
                                     ("error_deg", fmt(self.error_deg)),
                                     ("samples_in_window", str(len(self.samples))),
                                     ("samples", str(self.count))]
        if self.inclination_count:
            kv += [("inclination_samples_in_window", str(len(self.inclinations))),
                   ("inclination_samples", str(self.inclination_count))]
        if self.last_time is None:
            return STALE, "no riser/measured/joint_states received", kv
        age = now - self.last_time
        kv.append(("age_s", f"{age:.2f}"))
        # (|mean residual| [deg], text) of every angle measured in the window
        worst: list[tuple[float, str]] = []
        if self.count:
            mean, mean_meas, mean_mod, _ = self.means()
            inst = self.instantaneous()
            for i, name in enumerate(ANGLE_NAMES):
                kv += [(f"{name}.residual_deg", _deg(inst[i])),
                       (f"{name}.mean_residual_deg", _deg(mean[i])),
                       (f"{name}.mean_measured_deg", _deg(mean_meas[i])),
                       (f"{name}.mean_model_deg", _deg(mean_mod[i]))]
                if math.isfinite(mean[i]):
                    d = math.degrees(float(mean[i]))
                    worst.append((abs(d), f"{name} {d:+.3g} deg"))
        for z, res, n in self.inclination_means():
            key = f"inclinometer_z{z:g}m"
            kv += [(f"{key}.mean_residual_x_deg", _deg(res[0])),
                   (f"{key}.mean_residual_y_deg", _deg(res[1])), (f"{key}.samples", str(n))]
            for axis, r in zip("xy", res, strict=True):
                d = math.degrees(float(r))
                worst.append((abs(d), f"inclinometer at z = {z:g} m {axis} {d:+.3g} deg"))
        if self.stale(now):
            return STALE, (f"measurement stale ({age:.3g} s old, timeout {self.timeout:g} s)"), kv
        if not worst:
            return STALE, "no flex-joint angle in the window", kv
        size, what = max(worst)
        span = max(self.span(), self._inclination_span())
        text = f"{what} mean residual over {span:.0f} s (measured - model)"
        if size >= self.error_deg:
            return ERROR, f"model and measurement disagree: {text}, ERROR at " \
                          f"{self.error_deg:g} deg", kv
        if size >= self.warn_deg:
            return WARN, f"model and measurement disagree: {text}, WARN at " \
                         f"{self.warn_deg:g} deg", kv
        return OK, f"model and measurement agree: largest {text}", kv

    def _inclination_span(self) -> float:
        q = self.inclinations
        return q[-1][0] - q[0][0] if q else 0.0


def model_inclinations(snap: Any, z: Any) -> np.ndarray:
    """The model's riser inclinations (x, y) [rad] [k, 2] at heights ``z`` [m] (the z of
    ``riser/profile``): atan of the slope, linear in z between the node levels of the riser
    span (held at its ends)."""
    span = snap.riser_span
    zz = np.asarray(snap.z, float)[span]
    slope = np.asarray(snap.riser.slope, float)[span]
    q = np.asarray(z, float).reshape(-1)
    return np.arctan(np.column_stack([np.interp(q, zz, slope[:, 0]),
                                      np.interp(q, zz, slope[:, 1])]))


def residual_fields(residual: Any, measured: Mapping[str, float]) -> dict[str, list]:
    """``riser/measured/residuals`` as JointState fields: the measured angles' names and
    their residual (measured - model) [rad] as ``position``."""
    r = np.asarray(residual, float)
    names = [n for n in ANGLE_NAMES if n in measured]
    return {"name": names, "position": [float(r[ANGLE_NAMES.index(n)]) for n in names]}


def surface_velocity_from_profile(rows: Any, water_depth: float) -> tuple[float, float] | None:
    """The law's surface velocity (east, north) [m/s] implied by the shallowest row of a
    measured profile (depth [m], east, north [m/s]): the row's velocity over the 1/7 power
    law's factor at its depth. None without rows or below the mudline."""
    table = np.asarray(rows, float).reshape(-1, 3)
    if not len(table):
        return None
    depth, east, north = table[int(np.argmin(table[:, 0]))]
    height = water_depth - max(float(depth), 0.0)
    if height <= 0.0:
        return None
    factor = (height / water_depth) ** (1.0 / 7.0)
    return float(east) / factor, float(north) / factor


class InProcessExecutor(background.InProcessExecutor):
    """Runs each job at once in the calling process on its own :class:`Worker`
    (deterministic; for replay and tests)."""

    def __init__(self) -> None:
        super().__init__(Worker(), compute_estimate)


class CurrentEstimator:
    """Fits the surface current in the background to a :class:`ModelVsMeasured` window.

    Parameters
    ----------
    case
        The node's case (structure and current law).
    period
        Seconds between two fits [s].
    min_span
        Time the window's samples must cover before a fit [s].
    angle_std_deg, poor_fit_deg
        Standard deviation of one mean angle [deg]; fit RMS above which the fit is poor
        [deg].
    prior_std
        Standard deviation of the ADCP prior per component [m/s].
    executor_factory
        Builds the executor (default: one spawned worker process).
    """

    def __init__(self, case: Case, period: float = 10.0, min_span: float = 30.0,
                 angle_std_deg: float = 0.05, poor_fit_deg: float = 0.1,
                 prior_std: float = 0.2,
                 executor_factory: Callable[[], Any] | None = None) -> None:
        self.case = case
        self.period = float(period)
        self.min_span = float(min_span)
        self.angle_std = math.radians(float(angle_std_deg))
        self.poor_fit = math.radians(float(poor_fit_deg))
        self.prior_std = float(prior_std)
        self._factory = executor_factory or (lambda: background.spawn_pool(WORKER_NICE))
        self._pool: Any = None
        self._pending: Future | None = None
        self._pending_job: EstimateJob | None = None
        self._job_id = 0
        self._last_submit = -math.inf
        #: The latest fit, the job it came from and the node time it arrived [s].
        self.estimate: CurrentEstimate | None = None
        self.job: EstimateJob | None = None
        self.time = math.nan
        #: The latest fit that was not poor (what the twin may run on) and its time [s].
        self.good: CurrentEstimate | None = None
        self.good_time = math.nan
        self.error = ""
        self.fits = 0
        self.seconds = math.nan
        self.frozen_since: float | None = None
        self.closed = False
        #: Put the fit's wall-clock time in the status (off for replay).
        self.report_compute_time = True

    def _guess(self) -> tuple[float, float]:
        if self.good is not None:
            return self.good.velocity
        c = self.case.environment.current
        d = math.radians(c.direction)
        return c.surface_speed * math.cos(d), c.surface_speed * math.sin(d)

    def poll(self, now: float, residuals: ModelVsMeasured, operating: Mapping[str, float],
             wind_velocity: Any, prior: tuple[float, float] | None = None) -> bool:
        """Collect a finished fit and submit a new one when due; never blocks.

        ``now`` node time [s]; ``operating`` the riser / drillstring top tension ratios and
        weight on bit; ``wind_velocity`` the wind (east, north) [m/s]; ``prior`` a measured
        surface velocity (east, north) [m/s] (the ADCP's, when fresh). Returns True when a
        new fit was taken in.
        """
        if self.closed:
            return False
        got = False
        if self._pending is not None and self._pending.done():
            got = self._collect(now)
        if residuals.stale(now):
            if self.frozen_since is None and residuals.last_time is not None:
                self.frozen_since = now
            return got
        self.frozen_since = None
        if self._pending is not None or now - self._last_submit < self.period - 1e-9:
            return got
        if residuals.span() < self.min_span - 1e-9:
            return got
        _, mean_meas, _, offset = residuals.means()
        if int(np.isfinite(mean_meas).sum()) < 2:
            return got
        w = np.asarray(wind_velocity, float).reshape(2)
        self._job_id += 1
        job = EstimateJob(self._job_id, self.case, tuple(float(v) for v in mean_meas),
                          (float(offset[0]), float(offset[1])),
                          float(operating["riser_top_tension_ratio"]),
                          float(operating["drillstring_top_tension_ratio"]),
                          float(operating["weight_on_bit"]), (float(w[0]), float(w[1])),
                          self._guess(), self.angle_std, self.poor_fit, prior, self.prior_std)
        if self._pool is None:
            self._pool = self._factory()
        self._pending = self._pool.submit(compute_estimate, job)
        self._pending_job = job
        self._last_submit = now
        return got

    def _collect(self, now: float) -> bool:
        fut, job = self._pending, self._pending_job
        self._pending = self._pending_job = None
        assert fut is not None and job is not None
        try:
            res: EstimateResult = fut.result()
        except Exception as exc:  # noqa: BLE001 - a dead worker is reported, then replaced
            self.error = f"worker failed: {type(exc).__name__}: {exc}"
            pool, self._pool = self._pool, None
            background.stop_pool(pool)
            return False
        if res.error or res.estimate is None:
            self.error = res.error or "no estimate"
            return False
        self.error = ""
        self.estimate, self.job, self.time = res.estimate, job, now
        self.seconds = res.seconds
        self.fits += 1
        if not res.estimate.poor_fit:
            self.good, self.good_time = res.estimate, now
        return True

    def wait(self, timeout: float = 60.0) -> bool:
        """Block until the pending fit is done (for tests and tools, never in the node)."""
        return background.wait_done(lambda: self._pending, timeout)

    def close(self) -> None:
        """Stop the worker process (a running fit is abandoned)."""
        self.closed = True
        pool, self._pool = self._pool, None
        background.stop_pool(pool, terminate=True)

    def usable(self) -> tuple[float, float] | None:
        """The surface velocity (east, north) [m/s] the twin may run on: the latest fit when
        it is not poor (a frozen one included), else None."""
        e = self.estimate
        if e is None or e.poor_fit:
            return None
        return e.velocity

    def status(self, make: Callable[..., Status], now: float) -> Status:
        """The ``current_estimate`` status."""
        e = self.estimate
        kv: list[tuple[str, str]] = [("fits", str(self.fits)),
                                     ("period_s", fmt(self.period)),
                                     ("poor_fit_deg", fmt(math.degrees(self.poor_fit)))]
        if self.error:
            kv.append(("error", self.error))
        if e is None:
            if self.error:
                return make(ESTIMATE_CHECK, WARN, f"no estimate: {self.error}", kv)
            why = ("measurement stale" if self.frozen_since is not None
                   else "waiting for measured angles")
            return make(ESTIMATE_CHECK, STALE, f"no estimate yet ({why})", kv)
        cov = e.covariance_speed_direction
        kv += [("east_m_s", fmt(e.velocity[0])), ("north_m_s", fmt(e.velocity[1])),
               ("speed_m_s", fmt(e.speed)), ("direction_deg", fmt(e.direction_deg)),
               ("speed_std_m_s", fmt(e.speed_std)),
               ("direction_std_deg", fmt(e.direction_std_deg)),
               ("cov_speed_direction_m_s_deg", fmt(cov[0][1])),
               ("cov_east_north_m2_s2", " ".join(fmt(v) for row in e.covariance for v in row)),
               ("fit_rms_deg", fmt(e.fit_rms_deg)), ("angles_used", str(e.used)),
               ("static_solves", str(e.solves)), ("age_s", f"{now - self.time:.2f}")]
        for name, r in zip(ANGLE_NAMES, e.residuals, strict=True):
            kv.append((f"{name}.fit_residual_deg", _deg(r)))
        if e.suspect:
            kv.append(("suspect", e.suspect))
        if self.job is not None:
            kv += [("offset_east_m", fmt(self.job.offset[0])),
                   ("offset_north_m", fmt(self.job.offset[1])),
                   ("prior", "none" if self.job.prior is None else
                    f"{fmt(self.job.prior[0])} {fmt(self.job.prior[1])}")]
        if self.report_compute_time and math.isfinite(self.seconds):
            kv.append(("compute_time_s", f"{self.seconds:.3f}"))
        head = (f"{e.speed:.2f} m/s +/- {e.speed_std:.2f} towards {e.direction_deg:.0f} deg "
                f"+/- {e.direction_std_deg:.1f} deg, fit RMS {e.fit_rms_deg:.3g} deg")
        if self.frozen_since is not None:
            return make(ESTIMATE_CHECK, STALE,
                        f"frozen (measurement stale since t = {self.frozen_since:.1f} s): "
                        f"{head}", kv)
        if e.poor_fit:
            return make(ESTIMATE_CHECK, WARN, f"{e.note} (not used: {head})", kv)
        return make(ESTIMATE_CHECK, OK, head + (f"; {e.note}" if e.note else ""), kv)


def profile_rows(case: Case, estimate: CurrentEstimate | None, wind_velocity: Any) -> np.ndarray:
    """``sea_state/current_profile_estimate`` as ``sea_state/current_profile`` rows (depth
    below the surface [m], east, north [m/s]) at :data:`PROFILE_FRACTIONS` of the water depth:
    the case's law at the estimated surface velocity and the present wind (east, north)
    [m/s]; NaN velocities without an estimate."""
    depth = case.water_depth
    depths = np.array(PROFILE_FRACTIONS) * depth
    if estimate is None:
        return np.column_stack([depths, np.full((depths.size, 2), math.nan)])
    c = case.environment.current
    w = np.asarray(wind_velocity, float).reshape(2)
    v = law_profile(depth - depths, depth, tuple(estimate.velocity),
                    (float(w[0]), float(w[1])), c.wind_factor, c.latitude)
    return np.column_stack([depths, v])


class Assimilation:
    """The residual window, the current fit and ``use_estimate``: what the node and a
    replay share (each adds its own clock, inputs and publications).

    ``params`` holds ``assimilation.*`` values (missing ones take :data:`PARAMETERS`'
    defaults); ``timeout`` is the measured input's timeout [s]; ``executor_factory`` builds
    the fit's executor (default: one spawned worker process; :class:`InProcessExecutor` in a
    replay, which then is deterministic).
    """

    def __init__(self, case: Case, params: Mapping[str, Any], timeout: float,
                 executor_factory: Callable[[], Any] | None = None) -> None:
        def g(name: str) -> Any:
            return params.get(name, PARAMETERS[name][0])

        self.case = case
        self.residuals = ModelVsMeasured(float(g("assimilation.warn_deg")),
                                         float(g("assimilation.error_deg")),
                                         float(g("assimilation.window")), float(timeout))
        self.estimator = CurrentEstimator(
            case, period=float(g("assimilation.period")),
            min_span=float(g("assimilation.min_span")),
            angle_std_deg=float(g("assimilation.angle_std_deg")),
            poor_fit_deg=float(g("assimilation.poor_fit_deg")),
            executor_factory=executor_factory)
        self.use_estimate = bool(g("assimilation.use_estimate"))
        #: The surface velocity last handed to the twin (east, north) [m/s], or None.
        self.applied: tuple[float, float] | None = None

    def take(self, inputs: Any, now: float, snap: Any
             ) -> tuple[tuple[dict[str, float], np.ndarray] | None, np.ndarray | None, bool]:
        """Take the new measured samples of ``inputs`` (an :class:`~.inputs.InputSet`: the
        flex-joint angles and the inclinometers, each once) into the window beside the
        model's ``snap``; returns (the joint sample and its residual [4] rad, or None; the
        rows of a fresh measured current profile, or None; whether a fresh measured
        current or profile is present), what :meth:`poll` takes."""
        slots = inputs.slots
        taken = inputs.take_measured()
        along = inputs.take_measured("measured_inclinations")
        profile = slots["current_profile"]
        prior_rows = (None if profile.value is None or profile.stale(now)
                      else np.asarray(profile.value, float))
        measured_current = any(slots[n].value is not None and not slots[n].stale(now)
                               for n in ("current", "current_profile"))
        joint = None
        if taken is not None:
            t_sample, sample = taken
            joint = sample, self.residuals.observe(t_sample, sample, joint_angles(snap),
                                                   snap.vessel_offset)
        if along is not None:
            self.residuals.observe_inclinations(along[0], along[1], snap)
        return joint, prior_rows, measured_current

    def poll(self, now: float, operating: Mapping[str, float], wind_velocity: Any,
             prior_rows: Any, measured_current: bool) -> tuple[bool, tuple[float, float] | None]:
        """Poll the fit at ``now`` [s] (``prior_rows``: a fresh measured profile or None;
        ``measured_current``: a fresh ``sea_state/current`` or profile is present).

        Returns (a new fit arrived, the surface velocity to hand to the twin now or None)."""
        prior = (None if prior_rows is None
                 else surface_velocity_from_profile(prior_rows, self.case.water_depth))
        got = self.estimator.poll(now, self.residuals, operating, wind_velocity, prior)
        apply = None
        if self.use_estimate and not measured_current:
            v = self.estimator.usable()
            if v is not None and v != self.applied:
                self.applied = apply = v
        elif measured_current:
            self.applied = None
        return got, apply

    def statuses(self, make: Callable[..., Status], now: float) -> list[Status]:
        """The ``model_vs_measured`` and ``current_estimate`` statuses."""
        out = [make(RESIDUAL_CHECK, *self.residuals.status(now))]
        est = self.estimator.status(make, now)
        if self.use_estimate:
            kv = (*est.values, ("use_estimate", "true"),
                  ("in_use", "yes" if self.applied is not None else "no"))
            est = Status(est.name, est.level, est.message, est.hardware_id, tuple(kv))
        out.append(est)
        return out

    def close(self) -> None:
        """Stop the worker process."""
        self.estimator.close()
