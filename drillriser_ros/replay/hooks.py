"""What attaches the live monitors to a replay: the fatigue and VIV monitors, the watch
circle and the model against the measured angles with the current fitted to them, run in
process at model time and written to the replay's MCAP (the node's counterparts are
:mod:`drillriser_ros.ros.hooks` and :mod:`drillriser_ros.ros.assimilation`)."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

from builtin_interfaces.msg import Time
from sensor_msgs.msg import JointState

from .. import interface
from ..assessments import operability as op
from ..assessments.limits import OK, Limits
from ..case.schema import Case
from ..engine.postpro import Snapshot
from ..messages import conversions as conv
from ..messages.watch_circle import watch_circle_markers_draft
from ..monitors import assimilation as assim
from ..monitors.diagnostics import Status
from ..monitors.fatigue import FATIGUE_TOPIC, FatigueMonitor, VivMonitor, fatigue_columns
from ..monitors.watch_circle import (
    CIRCLE_CHECK,
    TOPIC,
    InProcessExecutor,
    WatchCircleManager,
    parameter_defaults,
)


class ReplayHook:
    """The same monitoring in :func:`drillriser_ros.replay.replay` (modes computed at once,
    so a replay is deterministic)."""

    def __init__(self, case: Case, twin: Any, logger: Any,
                 state_path: str | Path | None = None) -> None:
        self.twin = twin
        self.logger = logger
        self.fatigue = FatigueMonitor(case, twin.structure, state_path)
        self.viv = VivMonitor(case, background=False, current=twin.sea.current)
        self._last_publish = -math.inf
        self._statuses: tuple | None = None
        self._columns: tuple | None = None
        logger.add_topic(FATIGUE_TOPIC, "sensor_msgs/msg/PointCloud2", interface.STATE_QOS)

    def observe(self, snap: Snapshot, dt: float) -> None:
        """After every model step."""
        self.fatigue.observe(snap, dt)

    def statuses(self, updater: Any) -> list:
        """The ``fatigue`` and ``viv`` statuses (asked for at every publication: the
        monitors cache their results, and the statuses are rebuilt only when one changed)."""
        fat = self.fatigue.status()
        viv = self.viv.status(self.twin.sea.current)
        cached = self._statuses
        if cached is not None and cached[0] is fat and cached[1] is viv and \
                cached[2] == updater.status:
            return list(cached[3])
        out = [updater.status("fatigue", *fat), updater.status("viv", *viv)]
        self._statuses = (fat, viv, updater.status, out)
        return list(out)

    def columns(self) -> dict:
        """The columns of ``riser/fatigue`` (:func:`fatigue_columns`), recomputed only when
        a block was counted or the VIV screening changed."""
        rate = self.viv.damage_rate()
        c = self.fatigue.counter
        key = (self.fatigue.blocks, c.duration, c.damage, rate)
        cached = self._columns
        if cached is not None and cached[0][:2] == key[:2] and cached[0][2] is key[2] and \
                cached[0][3] is key[3]:
            return cached[1]
        cols = fatigue_columns(self.fatigue, rate)
        self._columns = (key, cols)
        return cols

    def publish(self, stamp_ns: int, now: float, period: float = 1.0) -> None:
        """Write ``riser/fatigue`` at ``stamp_ns`` (model time ``now`` [s]) every ``period``."""
        if now - self._last_publish < period - 1e-9:
            return
        self._last_publish = now
        sec, nsec = divmod(stamp_ns, 1_000_000_000)
        hdr = conv.header(Time(sec=int(sec), nanosec=int(nsec)), conv.FRAME_ID)
        # a draft: the bytes of fatigue_cloud()'s message, without building it
        self.logger.log(FATIGUE_TOPIC, conv.cloud_draft(self.columns(), hdr), stamp_ns)

    def close(self) -> None:
        """Count the partial block and save the state."""
        self.fatigue.close()


class ReplayWatchCircle:
    """The watch circle of ``drillriser replay``: the live manager with its jobs run in
    process at model time, so a replay gives the same circles, statuses and markers on every
    run. Call :meth:`tick` at each output time; it works at 1 Hz of model time.

    ``params`` are the node parameters of the replay (``operability.*`` keys optional).
    """

    def __init__(self, case: Case, limits: Limits, params: dict[str, Any]) -> None:
        values = {k[len("operability."):]: params.get(k, d)
                  for k, d in parameter_defaults().items()}
        self.enabled = bool(values.pop("enabled"))
        threshold = float(values.pop("offset_threshold"))
        self.case = case
        self.manager = WatchCircleManager(case, op.operability_from_dict(values), limits,
                                          executor_factory=InProcessExecutor,
                                          offset_threshold=threshold)
        self.manager.report_compute_time = False
        self._next = -math.inf
        self._level_now = OK
        self.operating = {"riser_top_tension_ratio": case.riser.top_tension_ratio,
                          "drillstring_top_tension_ratio": case.drillstring.top_tension_ratio,
                          "weight_on_bit": case.drillstring.weight_on_bit}

    def tick(self, now: float, twin: Any, snap: Any, logger: Any, stamp_ns: int) -> None:
        """Observe, compute when due, and log ``riser/watch_circle`` at 1 Hz model time."""
        if not self.enabled or now < self._next - 1e-9:
            return
        self._next = now + 1.0
        m = self.manager
        m.observe(now, snap.vessel_offset)
        for _ in range(2):  # submit (done at once), then collect
            m.poll(now, twin.inputs, twin.sea.current[-1], self.operating)
        circle = m.live_circle()
        if circle is None:
            return
        sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
        hdr = conv.header(Time(sec=int(sec), nanosec=int(nsec)), conv.FRAME_ID)
        # a draft: points as arrays, encoded straight to CDR (the message's bytes)
        logger.log(TOPIC, watch_circle_markers_draft(circle, m.offset, list(m.trail), hdr,
                                                     self.case.water_depth), stamp_ns)

    def statuses(self, make: Callable, now: float) -> list[Status]:
        """The two statuses (none when disabled)."""
        return self.manager.statuses(make, now) if self.enabled else []

    def levels(self, make: Callable, now: float) -> list[Status]:
        """The two statuses with their levels only (no ``watch_circle`` text): what decides
        whether ``/diagnostics`` is due at every publication. Advances the hysteresis, like
        :meth:`statuses`; :meth:`details` then gives the full statuses of the same state."""
        if not self.enabled:
            return []
        m = self.manager
        self._level_now = m.circle_level()
        return [make(CIRCLE_CHECK, self._level_now, ""), m.tension_status(make)]

    def details(self, make: Callable, now: float) -> list[Status]:
        """The full statuses of the last :meth:`levels` (when ``/diagnostics`` is due)."""
        if not self.enabled:
            return []
        m = self.manager
        return [m.circle_status(make, now, self._level_now), m.tension_status(make)]


class ReplayAssimilation:
    """The measured angles in ``drillriser replay``: the node's
    :class:`~drillriser_ros.monitors.assimilation.Assimilation` with its fits run in process
    at model time, so a replay gives the same residuals, estimates and statuses on every
    run. Call :meth:`tick` at each output time; it works at 1 Hz of model time, as the
    node's timer.

    ``params`` are the node parameters of the replay (``assimilation.*`` keys optional);
    ``operating`` the riser / drillstring top tension ratios and weight on bit the fit
    assumes (the node's ``operating.*`` parameters). ``assimilation.use_estimate`` is not
    followed: a replay runs on the recording's inputs (a recording made with it on carries
    the estimate in use only in its statuses).
    """

    def __init__(self, case: Case, params: dict[str, Any], inputs: Any,
                 operating: dict[str, float]) -> None:
        self.case = case
        self.inputs = inputs
        self.operating = dict(operating)
        values = {**params, "assimilation.use_estimate": False}
        self.shared = assim.Assimilation(case, values, inputs.slots["measured_joints"].timeout,
                                         executor_factory=assim.InProcessExecutor)
        self.shared.estimator.report_compute_time = False
        self._next = -math.inf
        self.residual_topic = interface.OUTPUTS["measured_residuals"].name
        self.estimate_topic = interface.OUTPUTS["current_estimate"].name
        self.profile_topic = interface.OUTPUTS["current_profile_estimate"].name

    def tick(self, now: float, twin: Any, snap: Any, logger: Any, stamp_ns: int) -> None:
        """Take a new measured sample in, run a fit when due and log the outputs (``twin``:
        the replay's input twin, for the wind in use)."""
        if now < self._next - 1e-9:
            return
        self._next = now + 1.0
        joint, prior_rows, measured_current = self.shared.take(self.inputs, now, snap)
        sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
        hdr = conv.header(Time(sec=int(sec), nanosec=int(nsec)), conv.FRAME_ID)
        if joint is not None:
            sample, residual = joint
            logger.log(self.residual_topic,
                       JointState(header=hdr, **assim.residual_fields(residual, sample)),
                       stamp_ns)
        got = False
        for _ in range(2):  # submit (done at once), then collect
            g, _apply = self.shared.poll(now, self.operating, twin.inputs.wind_velocity,
                                         prior_rows, measured_current)
            got = got or g
        e = self.shared.estimator.estimate
        if got and e is not None:
            logger.log(self.estimate_topic, conv.velocity_to_msg(hdr, *e.velocity), stamp_ns)
            rows = assim.profile_rows(self.case, e, twin.inputs.wind_velocity)
            logger.log(self.profile_topic, conv.profile_to_msg(rows), stamp_ns)

    def statuses(self, make: Callable, now: float) -> list[Status]:
        """The ``model_vs_measured`` and ``current_estimate`` statuses."""
        return self.shared.statuses(make, now)
