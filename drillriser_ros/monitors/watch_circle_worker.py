"""The watch-circle worker: the jobs a background process runs (no ROS imports).

:class:`CircleJob` carries the case, the present sea inputs and operating values;
:class:`Worker` computes the circle and the tension advisory for it, keeping one twin per
case between jobs; :func:`compute_job` is the worker process's entry point (module level,
so the *spawn* context can pickle it). The worker's initializer is
:func:`.lifeline.init_worker` (it ends the worker with the node). The node side is
:mod:`.watch_circle`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..assessments import operability as op
from ..assessments import tension_advice as ta
from ..assessments import vessel_drift as vd
from ..assessments.limits import Limits
from ..case.schema import Case
from ..engine.environment import SeaInputs
from ..engine.twin import Twin

#: Niceness added to the worker process (the engine keeps priority on a busy machine).
WORKER_NICE = 10


@dataclass(frozen=True)
class CircleJob:
    """Everything the worker needs (picklable)."""

    job_id: int
    case: Case
    inputs: SeaInputs
    #: Operating values: riser and drillstring top tension ratios [-], weight on bit [N].
    riser_top_tension_ratio: float
    drillstring_top_tension_ratio: float
    weight_on_bit: float
    #: Vessel offset (east, north) [m] of the tension advisory.
    offset: tuple[float, float]
    limits: Limits
    settings: op.Operability
    #: Compute the circle (False: the tension advisory only).
    circle: bool = True
    #: Vessel heading, the direction its bow points [rad, counter-clockwise from east]
    #: (None: not known; the drive-off then runs along the present offset's direction).
    heading: float | None = None


@dataclass(frozen=True)
class CircleResult:
    """What the worker returns."""

    job_id: int
    circle: op.WatchCircle | None
    advice: ta.TensionAdvice | None
    #: Empty, or one line describing why the job failed.
    error: str = ""
    seconds: float = 0.0
    #: A drift-off starting at the job's offset in its sea (None: not computed or failed;
    #: see :func:`.vessel_drift.drift_now`).
    drift: vd.DriftOff | None = None
    #: A drive-off (full thrust) from the job's offset along the vessel's heading, or the
    #: offset's direction when the job has none (None: not computed or failed), and where
    #: its heading came from (:func:`drive_heading`).
    drive: vd.DriftOff | None = None
    drive_note: str = ""


# ---------------------------------------------------------------- the worker side
class Worker:
    """Runs jobs, keeping one twin per case, the last zero-offset equilibrium (the next
    job's first guess) and the dynamic allowance of the last sea state.

    A job's result depends on the jobs before it only through these guesses (to the
    static solver's tolerance), so a sequence of jobs on a fresh worker always gives the
    same results: replay uses its own worker for that reason.
    """

    def __init__(self) -> None:
        self._twins: dict[Any, Any] = {}
        self._allowance: dict[Any, dict[str, float]] = {}
        self._seeds: dict[Any, Any] = {}

    def __call__(self, job: CircleJob) -> CircleResult:
        """Run one job; failures come back as ``error``, never raised."""
        t0 = time.perf_counter()
        try:
            ccase = op.circle_case(job.case, job.settings)
            twin = self._twins.get(ccase)
            if twin is None:
                self._twins.clear()
                twin = self._twins[ccase] = Twin(ccase, start_static=False)
            twin.set_operating(
                riser_top_tension_ratio=job.riser_top_tension_ratio,
                drillstring_top_tension_ratio=job.drillstring_top_tension_ratio,
                weight_on_bit=job.weight_on_bit)
            s = job.inputs
            twin.set_inputs(current_velocity=s.current_velocity, wind_velocity=s.wind_velocity,
                            current_profile=np.asarray(s.current_profile, float).reshape(-1, 3),
                            wave=(s.wave_height, s.wave_period, s.wave_direction))
            circle = None
            if job.circle:
                probe = op.StaticProbe(twin)
                probe.seed(self._seeds.get(ccase))  # the last job's zero-offset equilibrium
                circle = op.watch_circle(twin, job.limits, job.settings,
                                         allowance=self._dynamic(job, ccase), probe=probe)
                self._seeds = {ccase: probe.first_solution}
            advice = ta.tension_advice(twin, job.limits, job.settings, job.offset,
                                       job.riser_top_tension_ratio,
                                       seed=self._seeds.get(ccase))
            drift = self._drift_now(twin, job, ccase)
            drive, note = self._drive_now(twin, job, ccase)
            return CircleResult(job.job_id, circle, advice, "", time.perf_counter() - t0,
                                drift, drive, note)
        except Exception as exc:  # noqa: BLE001 - reported in the diagnostics, never raised
            text = str(exc).splitlines()[0] if str(exc) else ""
            return CircleResult(job.job_id, None, None, f"{type(exc).__name__}: {text}",
                                time.perf_counter() - t0)

    def _drift_now(self, twin, job: CircleJob, ccase: Case) -> vd.DriftOff | None:
        """A drift-off from the job's offset (None when it fails: the circle still counts)."""
        probe = op.StaticProbe(twin)
        probe.seed(self._seeds.get(ccase))
        try:
            return vd.drift_now(twin, job.limits, job.settings, job.offset, probe=probe)
        except Exception:  # noqa: BLE001 - an optional extra of the job
            return None

    def _drive_now(self, twin, job: CircleJob, ccase: Case) -> tuple[vd.DriftOff | None, str]:
        """A drive-off from the job's offset along :func:`drive_heading` and its note
        (None, "" when it fails: the circle and the drift-off still count)."""
        probe = op.StaticProbe(twin)
        probe.seed(self._seeds.get(ccase))
        try:
            heading, note = drive_heading(job)
            run = vd.drift_circle(twin, job.limits, job.settings, mode="drive", start=job.offset,
                                  probe=probe, heading_list=[heading]).runs[0]
        except Exception:  # noqa: BLE001 - an optional extra of the job
            return None, ""
        return run, note

    def _dynamic(self, job: CircleJob, ccase: Case) -> dict[str, float] | None:
        if not job.settings.dynamic_allowance:
            return None
        s = job.inputs
        key = (ccase, s, job.riser_top_tension_ratio, job.settings.dynamic_periods)
        if key not in self._allowance:
            self._allowance.clear()
            live = replace(ccase, environment=replace(ccase.environment, wave=replace(
                ccase.environment.wave, height=s.wave_height, period=s.wave_period,
                direction=s.wave_direction)))
            self._allowance[key] = op.dynamic_allowance(live, job.settings.dynamic_periods)
        return self._allowance[key]


#: Below this offset [m] the offset has no direction (as :func:`.vessel_drift.drift_now`).
CENTRE_OFFSET = 1.0


def drive_heading(job: CircleJob) -> tuple[float, str]:
    """(heading [rad], note) of a drive-off for ``job``: the vessel's heading when the job
    has one, else the direction of the present offset from the well, else (at the well
    centre) the waves' direction of travel."""
    if job.heading is not None and math.isfinite(job.heading):
        return float(job.heading), "along the vessel heading"
    east, north = float(job.offset[0]), float(job.offset[1])
    if math.hypot(east, north) >= CENTRE_OFFSET:
        return math.atan2(north, east), "no vessel heading: along the offset from the well"
    return (math.radians(job.inputs.wave_direction),
            "no vessel heading, at the well centre: along the waves' direction")


_WORKER = Worker()


def compute_job(job: CircleJob) -> CircleResult:
    """Run one job on this process's :class:`Worker` (the worker process's entry point)."""
    return _WORKER(job)
