"""The live twin's safety monitor: the alarm checks of :mod:`.checks` on successive snapshots,
with what changes from step to step (the 60 s mean-angle windows, the accumulated wear energy
and each check's previous level for the hysteresis). The node and the replay share it.
"""

from __future__ import annotations

import itertools
import threading
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..assessments.limits import (
    OK,
    CheckResult,
    Limits,
    case_minimum_top_tension,
    wear_energy_increment,
)
from ..case.schema import Case
from ..engine.postpro import Snapshot
from ..engine.slip import twin_slip_speeds
from .alarm_log import AlarmLog
from .checks import CHECK_TABLE, JOINTS, Check, CheckInputs, JointWindow


class SafetyMonitor:
    """Evaluates every alarm check of the twin from successive snapshots.

    Call :meth:`observe` after each model step (it accumulates the mean-angle windows and the
    wear energy) and :meth:`evaluate` whenever levels are wanted, or :meth:`pending` for
    checks run when their results are first read; the hysteresis state lives here so levels
    only change as :func:`level_from_utilisation` allows. The checks are :data:`TABLE`, run
    in its order. Evaluations may come from two threads (the engine's and a node executor's):
    the hysteresis is updated under a lock.
    """

    #: The checks, in the order of the results (:data:`CHECK_TABLE`).
    TABLE: tuple[Check, ...] = CHECK_TABLE
    #: Their names.
    CHECKS: tuple[str, ...] = tuple(c.name for c in CHECK_TABLE)

    def __init__(self, case: Case, limits: Limits, tributary: NDArray) -> None:
        self.case = case
        self.tributary = np.asarray(tributary, float)
        #: Each check's level at the last evaluation (the hysteresis state).
        self.levels: dict[str, int] = dict.fromkeys(self.CHECKS, OK)
        #: Cumulative friction energy per node [J/m].
        self.wear = np.zeros(self.tributary.size)
        self._windows = {joint: JointWindow(limits.mean_window) for joint in JOINTS}
        self._lock = threading.Lock()
        self._order = itertools.count(1)
        #: Order number of the latest :meth:`pending` evaluation that has run.
        self._ran = 0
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

    def check_inputs(self, snap: Snapshot, riser_top_tension: float,
                     drillstring_weight: float | None = None,
                     drillstring_bending_stiffness: float | None = None,
                     heave: float = 0.0) -> CheckInputs:
        """What the checks read for ``snap`` now (the windows' means and the wear as they
        stand: a later step leaves them)."""
        return CheckInputs(snap, self.limits, self.case, self.tributary, riser_top_tension,
                           drillstring_weight, drillstring_bending_stiffness,
                           windows={j: w.frozen() for j, w in self._windows.items()},
                           wear=self.wear.copy(),
                           minimum_top_tension=(self.t_slip_ring_min, self.top_tension_min),
                           heave=heave)

    def evaluate(self, snap: Snapshot, riser_top_tension: float,
                 drillstring_weight: float | None = None,
                 drillstring_bending_stiffness: float | None = None,
                 heave: float = 0.0) -> list[CheckResult]:
        """All checks for ``snap`` (levels updated with hysteresis).

        Parameters
        ----------
        riser_top_tension
            Riser top effective tension in use [N].
        drillstring_weight, drillstring_bending_stiffness
            Submerged weight per length [N/m] and EI [N m^2] of the drillstring (buckling).
        heave
            Heave of the riser top [m] (positive up) for the stroke check; 0 when not measured.
        """
        return self.run(self.check_inputs(snap, riser_top_tension, drillstring_weight,
                                          drillstring_bending_stiffness, heave))

    def run(self, inputs: CheckInputs, hysteresis: bool = True) -> list[CheckResult]:
        """Every check on ``inputs`` (:meth:`check_inputs`); ``hysteresis`` False leaves the
        levels as they are (an evaluation of a state older than one already evaluated)."""
        with self._lock:
            return self._run(inputs, hysteresis)

    def _run(self, inputs: CheckInputs, hysteresis: bool) -> list[CheckResult]:
        levels = self.levels
        out = []
        for check in self.TABLE:
            result = check.run(inputs, levels[check.name])
            if hysteresis:
                levels[check.name] = result.level
            out.append(result)
        return out

    def pending(self, snap: Snapshot, riser_top_tension: float,
                drillstring_weight: float | None = None,
                drillstring_bending_stiffness: float | None = None,
                heave: float = 0.0) -> PendingAlarms:
        """The checks of ``snap`` with what they read taken now (:meth:`check_inputs`, a few
        microseconds) and run when their results are first read (:class:`PendingAlarms`):
        a state nobody publishes costs no evaluation. Arguments as :meth:`evaluate`."""
        return PendingAlarms(self, self.check_inputs(
            snap, riser_top_tension, drillstring_weight, drillstring_bending_stiffness, heave),
            next(self._order))

    def _run_pending(self, alarms: PendingAlarms) -> tuple[CheckResult, ...]:
        """Run ``alarms`` once (under the lock: a second reader gets the first's results)."""
        with self._lock:
            if alarms._results is None:
                newer = alarms.order > self._ran
                if newer:
                    self._ran = alarms.order
                alarms._results = tuple(self._run(alarms.inputs, newer))
            return alarms._results


class PendingAlarms:
    """One state's alarm checks, run the first time :meth:`results` is called, on the thread
    that calls it (the publication that needs them), then kept.

    States are evaluated in the order they were made: a state older than one whose checks
    have run already gets its results without moving the hysteresis levels back.
    """

    __slots__ = ("_monitor", "inputs", "order", "_results")

    def __init__(self, monitor: SafetyMonitor, inputs: CheckInputs, order: int) -> None:
        self._monitor = monitor
        #: What the checks read (taken when the state was made).
        self.inputs = inputs
        #: Order of the state among the monitor's pending evaluations (1, 2, ...).
        self.order = order
        self._results: tuple[CheckResult, ...] | None = None

    @property
    def done(self) -> bool:
        """Whether the checks have run."""
        return self._results is not None

    def results(self) -> tuple[CheckResult, ...]:
        """The checks' results (run now if they have not yet)."""
        results = self._results
        return results if results is not None else self._monitor._run_pending(self)


class StepAlarms:
    """The node's alarm checks on every step of an offline run (``simulate --rerun``): a
    :class:`SafetyMonitor` observed and evaluated as the node does, each level change as one
    ``(severity, text)`` line (:class:`~drillriser_ros.monitors.alarm_log.AlarmLog`), the
    checks named as the node's ``/diagnostics`` names them."""

    def __init__(self, twin: Any, limits: Limits | None = None,
                 node_name: str = "drillriser") -> None:
        self.monitor = SafetyMonitor(twin.case, Limits() if limits is None else limits,
                                     twin.structure.tributary)
        self.log = AlarmLog()
        self.prefix = f"{node_name}: "
        s = twin.structure
        self._drillstring: tuple[float | None, float | None] = (None, None)
        if s.drillstring is not None and s.drillstring_tension is not None:
            self._drillstring = (s.drillstring_tension.weight, s.drillstring.bending_stiffness)

    def __call__(self, twin: Any, snap: Snapshot, dt: float) -> list[tuple[str, str]]:
        """Observe the step ``dt`` [s] that gave ``snap``; the level changes it made."""
        self.monitor.observe(snap, dt, twin_slip_speeds(twin))
        results = self.monitor.evaluate(snap, twin.riser_top_tension, *self._drillstring)
        return list(self.log.update(
            {self.prefix + r.name: (r.level, lambda r=r: r.message) for r in results}))
