"""Drive the twin through a recording's inputs and write the node's outputs, offline.

    rec = load_recording("rig.mcap")            # any ros2-profile MCAP with the input topics
    result = replay(rec, case, "out.mcap", ReplaySettings(rate=0.0))

Inputs (topic, type, meaning; topics may carry a namespace or a leading ``/``):

* ``vessel/offset`` geometry_msgs/PointStamped: riser top offset (x east, y north) [m]
* ``sea_state/wave`` Vector3Stamped: (x height H [m], y period [s], z direction [deg])
* ``sea_state/current`` Vector3Stamped: surface current (east, north) [m/s]
* ``sea_state/current_profile`` std_msgs/Float64MultiArray: rows (depth [m], east, north)
* ``sea_state/wind`` Vector3Stamped: wind at 10 m (east, north) [m/s]

Timing: model time 0 is the log time of the first message of the recording; each input is
validated (as the live node does, :class:`~drillriser_ros.ros.inputs.InputSet`) and applied at
the first step boundary at or after its log time; the engine advances in fixed steps of
``case.time.step``. Outputs are the live node's topics (``riser/joint_states``,
``riser/profile``, ``drillstring/profile``, ``riser/markers``, ``/diagnostics``), built with the
node's conversion functions (:mod:`drillriser_ros.ros.conversions`) at its publish rate and
stamped with model time (first log time + model seconds), so the same recording, case and
settings give byte-identical payloads. The inputs are copied into the output file unchanged.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..interface import INPUTS, input_name
from ..io.mcap import read as mcap_read
from ..model.config import Case
from ..model.integrator import StepFailed
from .recording import Recording

#: Default output rate [Hz] (the node's ``publish_rate`` default).
DEFAULT_PUBLISH_RATE = 10.0


@dataclass(frozen=True)
class ReplaySettings:
    """How to replay."""

    #: Model seconds per wall second; 0: as fast as possible.
    rate: float = 0.0
    #: Output rate [Hz] (joint states, profiles, markers, diagnostics check).
    publish_rate: float = DEFAULT_PUBLISH_RATE
    #: Publish riser/markers (the heaviest output to encode).
    markers: bool = True
    #: Lateral exaggeration of the markers [-] (node default).
    marker_exaggeration: float = 10.0
    #: Stop after this much model time [s] (None: the whole recording).
    duration: float | None = None
    #: Start from the static equilibrium under the first recorded inputs (else the case's).
    start_from_recording: bool = True
    #: Output compression.
    compression: str = "zstd"
    #: Node parameters overriding the defaults (``alarms.*``, ``inputs.*``) [SI / deg].
    parameters: dict[str, Any] = field(default_factory=dict)


@dataclass
class ReplayResult:
    """What a replay did."""

    out: Path
    steps: int
    model_time: float
    wall_time: float
    written: dict[str, int]
    inputs_applied: int
    inputs_rejected: int
    failures: int
    loss_report: str
    ignored: dict[str, str]

    @property
    def speedup(self) -> float:
        """Model seconds per wall-clock second [-]."""
        return self.model_time / self.wall_time if self.wall_time > 0 else math.inf


class _Outputs:
    """The node's outputs for one snapshot, written to the replay's logger."""

    def __init__(self, logger: Any, case: Case, settings: ReplaySettings, params: dict,
                 hardware_id: str, node_name: str) -> None:
        from ..ros import conversions as conv
        from ..ros import params as prm
        from ..ros.diagnostics import Updater

        self.conv = conv
        self.logger = logger
        self.case = case
        self.settings = settings
        self.limits = prm.limits_from(params)
        self.allowable = self.limits.von_mises_fraction * case.riser.yield_strength
        self.updater = Updater(node_name, hardware_id, float(params["diagnostics_period"]))
        self.node_name = node_name
        self.hardware_id = hardware_id

    def publish(self, snap: Any, stamp_ns: int, statuses: list, now: float) -> None:
        conv = self.conv
        sec, nsec = divmod(stamp_ns, 1_000_000_000)
        from builtin_interfaces.msg import Time

        hdr = conv.header(Time(sec=int(sec), nanosec=int(nsec)), conv.FRAME_ID)
        log = self.logger.log
        log("riser/joint_states", conv.joint_state(snap, hdr), stamp_ns)
        log("riser/profile", conv.riser_cloud(snap, hdr, self.allowable), stamp_ns)
        if snap.drillstring is not None:
            log("drillstring/profile", conv.drillstring_cloud(snap, hdr, self.allowable),
                stamp_ns)
        if self.settings.markers:
            log("riser/markers", conv.markers(snap, hdr, self.settings.marker_exaggeration,
                                              self.allowable), stamp_ns)
        if self.updater.due(now, statuses):
            log("/diagnostics", conv.diagnostic_array(statuses, hdr), stamp_ns)
            self.updater.mark_published(now, statuses)


def replay(rec: Recording, case: Case, out: str | Path, settings: ReplaySettings | None = None,
           progress: Callable[[int, int], None] | None = None,
           sleep: Callable[[float], None] = time.sleep) -> ReplayResult:
    """Drive a :class:`~drillriser_ros.model.twin.Twin` of ``case`` through ``rec``'s inputs
    and write the node's outputs (and the inputs) to ``out``.

    ``progress(done_steps, total_steps)`` is called after every step.
    """
    from ..io.case_file import dump_case
    from ..io.mcap.log import McapLogger, twin_topics
    from ..model.limits import ERROR, OK
    from ..model.twin import Twin
    from ..ros import params as prm
    from ..ros.diagnostics import check_status, fmt
    from ..ros.inputs import InputSet

    settings = settings or ReplaySettings()
    if not settings.publish_rate > 0:
        raise ValueError("publish_rate must be > 0 Hz")
    dt = case.time.step
    span = rec.duration if settings.duration is None else min(settings.duration, rec.duration)
    total = max(int(math.ceil(span / dt - 1e-9)), 0)
    every = max(int(round(1.0 / (settings.publish_rate * dt))), 1)
    params = prm.defaults()
    params.update(settings.parameters)
    reason = prm.validate(params)
    if reason:
        raise ValueError(f"invalid parameters: {reason}")
    node_name = "drillriser"
    hardware_id = str(params["hardware_id"])

    inputs = InputSet(prm.bounds_from(params, case.water_depth), prm.timeouts_from(params),
                      float(params["inputs.reject_hold"]))
    events = [e for e in rec.events if e.t <= span + 1e-9]
    # the step at which each event is applied: first boundary k dt >= t
    apply_at = [max(int(math.ceil(e.t / dt - 1e-9)), 0) for e in events]

    logger = McapLogger(out, compression=settings.compression, threaded=False,
                        case_yaml=dump_case(case), attachment_time=rec.t0_ns,
                        metadata={"replay_of": rec.path.name,
                                  "replay_publish_rate_hz": f"{settings.publish_rate:g}",
                                  "replay_markers": str(settings.markers).lower(),
                                  "replay_time_step_s": f"{dt:g}",
                                  "replay_source_complete": str(rec.complete).lower(),
                                  "replay_source_loss": rec.loss_report or "none"})
    for topic, (type_name, qos) in twin_topics().items():
        if input_name(topic) is None:
            logger.add_topic(topic, type_name, qos)
    for e in events:
        if not logger.declared(e.raw.topic):
            logger.add_topic(e.raw.topic, INPUTS[e.name].type_name,
                             _parse_first(rec.qos.get(e.raw.topic, "")))

    def apply(upto: int, now: float, i: int) -> int:
        """Offer every event due at step ``upto``; returns the next event index."""
        while i < len(events) and apply_at[i] <= upto:
            e = events[i]
            inputs.offer(e.name, e.value, e.t)
            logger.log(e.raw.topic, e.raw.data, e.raw.log_time, publish_time=e.raw.publish_time)
            i += 1
        new = inputs.take(now)
        if new:
            kw: dict[str, Any] = {}
            for name, key in (("vessel_offset", "vessel_offset"), ("wave", "wave"),
                              ("current", "current_velocity"), ("wind", "wind_velocity"),
                              ("current_profile", "current_profile")):
                if name in new:
                    kw[key] = new[name]
            twin.set_inputs(**kw)
        return i

    from ..model.limits import SafetyMonitor, twin_slip_speeds

    wall0 = time.perf_counter()
    twin = Twin(case)
    i = 0
    if settings.start_from_recording:
        i = apply(0, 0.0, 0)
        twin.reset(case.time.start_from_static)
    monitor = SafetyMonitor(case, prm.limits_from(params), twin.structure.tributary)
    outputs = _Outputs(logger, case, settings, params, hardware_id, node_name)
    failures = 0
    last_failure = ""
    info = None

    def statuses(snap: Any, now: float) -> list:
        s = twin.structure
        w = ei = None
        if s.drillstring is not None and s.drillstring_tension is not None:
            w = s.drillstring_tension.weight
            ei = s.drillstring.bending_stiffness
        results = monitor.evaluate(snap, twin.riser_top_tension, w, ei)
        out = [check_status(r, node_name, hardware_id) for r in results]
        level, message, kv = inputs.status(now)
        out.append(outputs.updater.status("inputs", level, message, kv))
        skv = [("model_time_s", fmt(twin.time)), ("steps", str(k)),
               ("time_step_s", fmt(dt)), ("failures", str(failures)),
               ("replay_of", rec.path.name),
               ("riser_top_tension_N", fmt(twin.riser_top_tension)),
               ("drillstring_top_tension_N", fmt(twin.drillstring_top_tension))]
        if info is not None:
            skv += [("newton_iterations", str(info.iterations)),
                    ("residual", fmt(info.residual))]
        if last_failure:
            skv.append(("last_failure", last_failure))
        lv, msg = (ERROR, f"model step failed: {last_failure}") if last_failure else (
            OK, f"replay, model t = {twin.time:.1f} s")
        out.append(outputs.updater.status("solver", lv, msg, skv))
        return out

    k = 0
    snap = twin.snapshot()
    try:
        outputs.publish(snap, rec.t0_ns, statuses(snap, 0.0), 0.0)
        for k in range(1, total + 1):
            now = (k - 1) * dt
            i = apply(k - 1, now, i)
            saved = twin.save_state()
            try:
                info = twin.step(dt)
                last_failure = ""
            except (StepFailed, np.linalg.LinAlgError, FloatingPointError) as exc:
                twin.restore_state(saved)
                failures += 1
                last_failure = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            snap = twin.snapshot()
            monitor.observe(snap, dt, twin_slip_speeds(twin))
            if k % every == 0:
                t_model = k * dt
                stamp = rec.t0_ns + int(round(t_model * 1e9))
                outputs.publish(snap, stamp, statuses(snap, t_model), t_model)
            if progress is not None:
                progress(k, total)
            if settings.rate > 0:
                ahead = k * dt / settings.rate - (time.perf_counter() - wall0)
                if ahead > 0:
                    sleep(ahead)
        apply(total + 1, total * dt, i)  # inputs after the last step boundary
    finally:
        logger.close()
    wall = time.perf_counter() - wall0
    written = _count_topics(Path(out))
    rejected = sum(s.rejected for s in inputs.slots.values())
    accepted = sum(s.accepted for s in inputs.slots.values())
    return ReplayResult(Path(out), total, total * dt, wall, written, accepted, rejected,
                        failures, rec.loss_report, rec.ignored)


def _parse_first(text: str) -> Any:
    from ..interface import SENSOR_QOS
    from ..io.mcap.qos import parse_qos_yaml

    try:
        profiles = parse_qos_yaml(text)
    except Exception:  # noqa: BLE001 - a foreign writer's odd QoS text: use sensor QoS
        profiles = []
    return profiles[0] if profiles else dict(SENSOR_QOS)


def _count_topics(path: Path) -> dict[str, int]:
    s = mcap_read.scan(path, keep_messages=False)
    return {t: d["count"] for t, d in s.topics().items()}


def payloads(path: str | Path, topics: Iterable[str] | None = None
             ) -> list[tuple[str, int, bytes]]:
    """(topic, log time [ns], payload) of every message of ``path`` in file order (for
    comparing two replays)."""
    s = mcap_read.scan(path, topics=topics)
    return [(m.topic, m.log_time, m.data) for m in s.messages]
