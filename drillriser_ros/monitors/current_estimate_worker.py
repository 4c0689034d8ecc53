"""The current-estimate worker: the jobs a background process runs (no ROS imports).

:class:`EstimateJob` carries the case, the mean measured angles, the offset and the
operating values; :class:`Worker` fits the surface current for it
(:func:`drillriser_ros.assessments.current_estimate.estimate_current`), keeping one forward
model per case between jobs (its static solves stay warm); :func:`compute_estimate` is the
worker process's entry point (module level, so the *spawn* context can pickle it). The
worker's initializer is :func:`.lifeline.init_worker`, as the watch circle's. The node side
is :mod:`.assimilation`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from ..assessments.current_estimate import CurrentEstimate, StaticAngles, estimate_current
from ..case.schema import Case


@dataclass(frozen=True)
class EstimateJob:
    """Everything the worker needs (picklable)."""

    job_id: int
    case: Case
    #: Mean measured angles [rad] in the order of
    #: :data:`~drillriser_ros.assessments.current_estimate.ANGLE_NAMES` (NaN: not measured).
    measured: tuple[float, ...]
    #: Mean vessel offset (east, north) [m] over the same window.
    offset: tuple[float, float]
    #: Riser and drillstring top tension ratios [-], weight on bit [N] in use.
    riser_top_tension_ratio: float
    drillstring_top_tension_ratio: float
    weight_on_bit: float
    #: Wind at 10 m (east, north) [m/s] (the law's drift part is kept).
    wind_velocity: tuple[float, float]
    #: Starting surface velocity (east, north) [m/s].
    guess: tuple[float, float]
    #: Standard deviation of one mean angle [rad] and the poor-fit RMS [rad].
    angle_std: float
    poor_fit: float
    #: A measured surface velocity (east, north) [m/s] and its standard deviation [m/s]
    #: (None: no prior).
    prior: tuple[float, float] | None = None
    prior_std: float = 0.2


@dataclass(frozen=True)
class EstimateResult:
    """What the worker returns."""

    job_id: int
    estimate: CurrentEstimate | None
    #: Empty, or one line describing why the job failed.
    error: str = ""
    #: Wall-clock time of the fit [s].
    seconds: float = 0.0


class Worker:
    """Runs jobs, keeping one :class:`StaticAngles` per case (and its warm start)."""

    def __init__(self) -> None:
        self._models: dict[Case, StaticAngles] = {}
        self._operating: dict[Case, tuple[float, float, float]] = {}

    def __call__(self, job: EstimateJob) -> EstimateResult:
        """Run one job; failures come back as ``error``, never raised."""
        t0 = time.perf_counter()
        try:
            model = self._models.get(job.case)
            if model is None:
                self._models.clear()
                self._operating.clear()
                model = self._models[job.case] = StaticAngles(job.case)
            operating = (job.riser_top_tension_ratio, job.drillstring_top_tension_ratio,
                         job.weight_on_bit)
            if self._operating.get(job.case) != operating:
                model.set_operating(riser_top_tension_ratio=operating[0],
                                    drillstring_top_tension_ratio=operating[1],
                                    weight_on_bit=operating[2])
                self._operating[job.case] = operating
            model.set_wind(job.wind_velocity)
            est = estimate_current(model, job.measured, job.offset, job.guess,
                                   angle_std=job.angle_std, poor_fit=job.poor_fit,
                                   prior=job.prior, prior_std=job.prior_std)
            return EstimateResult(job.job_id, est, "", time.perf_counter() - t0)
        except Exception as exc:  # noqa: BLE001 - reported in the diagnostics, never raised
            text = str(exc).splitlines()[0] if str(exc) else ""
            return EstimateResult(job.job_id, None, f"{type(exc).__name__}: {text}",
                                  time.perf_counter() - t0)


_WORKER = Worker()


def compute_estimate(job: EstimateJob) -> EstimateResult:
    """Run one job on this process's :class:`Worker` (the worker process's entry point)."""
    return _WORKER(job)
