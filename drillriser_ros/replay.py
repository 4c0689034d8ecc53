"""Replay a recording through the twin: the same inputs at their recorded times, offline.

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

from .io import mcap_read, mcap_schemas
from .model.config import Case
from .model.integrator import StepFailed

#: Input name -> (topic, message type) the replay drives the engine with.
INPUTS: dict[str, tuple[str, str]] = {
    "vessel_offset": ("vessel/offset", "geometry_msgs/msg/PointStamped"),
    "wave": ("sea_state/wave", "geometry_msgs/msg/Vector3Stamped"),
    "current": ("sea_state/current", "geometry_msgs/msg/Vector3Stamped"),
    "current_profile": ("sea_state/current_profile", "std_msgs/msg/Float64MultiArray"),
    "wind": ("sea_state/wind", "geometry_msgs/msg/Vector3Stamped"),
}
#: Default output rate [Hz] (the node's ``publish_rate`` default).
DEFAULT_PUBLISH_RATE = 10.0


def input_name(topic: str) -> str | None:
    """The input fed by ``topic`` (exact, with a leading ``/`` or under a namespace), or None."""
    t = topic.strip("/")
    for name, (base, _) in INPUTS.items():
        if t == base or t.endswith("/" + base):
            return name
    return None


def _value(name: str, msg: Any) -> Any:
    from .ros import conversions as conv

    if name == "vessel_offset":
        return conv.offset_from_msg(msg)
    if name == "wave":
        return conv.wave_from_msg(msg)
    if name in ("current", "wind"):
        return conv.velocity_from_msg(msg)
    return conv.profile_from_msg(msg)


@dataclass(frozen=True)
class InputEvent:
    """One recorded input sample."""

    #: Seconds since the first message of the recording [s].
    t: float
    name: str
    #: Decoded value, or None when the message could not be decoded.
    value: Any
    raw: mcap_read.RawMessage


@dataclass
class Recording:
    """The inputs of one recording, in log-time order, and what the file holds besides."""

    path: Path
    #: Log time of the first message of the file [ns] (model time 0).
    t0_ns: int
    #: Log time of the last message of the file [ns].
    end_ns: int
    events: list[InputEvent]
    #: Topics not used, with the reason.
    ignored: dict[str, str]
    #: Case YAML stored in the file (our own recordings), else None.
    case_yaml: str | None
    #: What could not be read ('' for a complete file).
    loss_report: str
    complete: bool
    #: Channel QoS text per input topic.
    qos: dict[str, str] = field(default_factory=dict)

    @property
    def duration(self) -> float:
        """Span of the recording [s]."""
        return (self.end_ns - self.t0_ns) / 1e9

    def counts(self) -> dict[str, int]:
        """{input name: samples}."""
        out = {n: 0 for n in INPUTS}
        for e in self.events:
            out[e.name] += 1
        return out


def load_recording(path: str | Path) -> Recording:
    """Read the input topics of ``path`` robustly (a truncated file gives what is there).

    Raises
    ------
    mcap_read.McapReadError
        If the file is not MCAP, or holds no message at all.
    """
    s = mcap_read.scan(path, topics=lambda t: input_name(t) is not None)
    msgs = mcap_read.sorted_messages(s)
    if s.first_ns is None or s.last_ns is None:
        raise mcap_read.McapReadError(f"{path}: no readable messages"
                                      + (f" ({s.loss_report()})" if s.loss_report() else ""))
    t0, end = s.first_ns, s.last_ns
    ignored: dict[str, str] = {}
    use: dict[int, str] = {}
    qos: dict[str, str] = {}
    for cid, ch in s.channels.items():
        name = input_name(ch.topic)
        sch = s.schemas.get(ch.schema_id)
        if name is None:
            ignored.setdefault(ch.topic, "not an input topic")
            continue
        want = INPUTS[name][1]
        have = sch.name if sch else ""
        try:
            ok = mcap_schemas.full_name(have) == want
        except mcap_schemas.SchemaError:
            ok = False
        if not ok or ch.message_encoding != "cdr":
            ignored[ch.topic] = f"type {have or '?'} ({ch.message_encoding}), expected {want}"
            continue
        use[cid] = name
        qos[ch.topic] = ch.metadata.get("offered_qos_profiles", "")
    decoders: dict[int, Any] = {}
    events: list[InputEvent] = []
    for m in msgs:
        name = use.get(m.channel_id)
        if name is None:
            continue
        dec = decoders.get(m.channel_id)
        if dec is None:
            ch = s.channels[m.channel_id]
            dec = decoders[m.channel_id] = mcap_read.decoder_for(s.schemas[ch.schema_id], ch)
        try:
            value = _value(name, dec(m.data))
        except Exception:  # noqa: BLE001 - a malformed sample is rejected like the node does
            value = None
        events.append(InputEvent((m.log_time - t0) / 1e9, name, value, m))
    case_meta = s.metadata_dict("case")
    return Recording(Path(path), t0, end, events, ignored,
                     case_meta.get("yaml") if case_meta else None, s.loss_report(), s.complete,
                     qos)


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
        from .ros import conversions as conv
        from .ros import params as prm
        from .ros.diagnostics import Updater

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
    from .io.case_file import dump_case
    from .io.mcap_log import McapLogger, twin_topics
    from .model.limits import ERROR, OK
    from .model.twin import Twin
    from .ros import params as prm
    from .ros.diagnostics import check_status, fmt
    from .ros.inputs import InputSet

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

    inputs = InputSet(prm.bounds_from(params, case.water_depth, case.gravity),
                      prm.timeouts_from(params),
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
            logger.add_topic(e.raw.topic, INPUTS[e.name][1],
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

    from .model.limits import SafetyMonitor, twin_slip_speeds

    wall0 = time.perf_counter()
    twin = Twin(case)
    i = 0
    if settings.start_from_recording:
        i = apply(0, 0.0, 0)
        twin.reset(case.time.start_from_static)
    monitor = SafetyMonitor(case, prm.limits_from(params), twin.structure.tributary)
    outputs = _Outputs(logger, case, settings, params, hardware_id, node_name)
    from .ros.fatigue_hooks import ReplayHook  # issue 13: fatigue and VIV monitoring
    fatigue = ReplayHook(case, twin, logger)
    from .ros.watch_circle import ReplayWatchCircle  # issue 12: the watch circle, in process

    circle = ReplayWatchCircle(case, outputs.limits, params)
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
        out.extend(fatigue.statuses(outputs.updater))  # issue 13
        out += circle.statuses(outputs.updater.status, now)  # issue 12
        return out

    k = 0
    snap = twin.snapshot()
    try:
        circle.tick(0.0, twin, snap, logger, rec.t0_ns)  # issue 12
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
            fatigue.observe(snap, dt)  # issue 13
            if k % every == 0:
                t_model = k * dt
                stamp = rec.t0_ns + int(round(t_model * 1e9))
                circle.tick(t_model, twin, snap, logger, stamp)  # issue 12
                outputs.publish(snap, stamp, statuses(snap, t_model), t_model)
                fatigue.publish(stamp, t_model)  # issue 13: riser/fatigue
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
    from .io.mcap_log import SENSOR_QOS, parse_qos_yaml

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


# ------------------------------------------------------------------ live playback
def publish(rec_path: str | Path, rate: float = 1.0, all_topics: bool = False,
            context: Any = None, stop: Callable[[], bool] | None = None,
            node_name: str = "drillriser_replay", wait_subscribers: float = 0.0
            ) -> dict[str, int]:
    """Play a recording onto live ROS topics at its recorded timing (like ``ros2 bag play``).

    Each topic gets a publisher of its recorded type with the QoS recorded in its channel's
    ``offered_qos_profiles`` (sensor-data QoS when there is none). Payloads are published as
    recorded (raw CDR). Only the input topics unless ``all_topics``.

    Parameters
    ----------
    rate
        Playback speed (1 = recorded timing; 0 = as fast as possible).
    context
        An initialised rclpy Context (default: the global one).
    stop
        Called between messages; True stops the playback.
    wait_subscribers
        Wait up to this long [s] for every publisher to have a subscriber before playing
        (volatile topics: messages sent before discovery are lost).

    Returns
    -------
    {topic: messages published}
    """
    import importlib

    import rclpy

    from .io.mcap_log import SENSOR_QOS, parse_qos_yaml, rclpy_qos

    s = mcap_read.scan(rec_path)
    msgs = mcap_read.sorted_messages(s)
    node = rclpy.create_node(node_name, context=context)
    pubs: dict[int, Any] = {}
    count: dict[str, int] = {}
    try:
        for cid, ch in s.channels.items():
            if not all_topics and input_name(ch.topic) is None:
                continue
            sch = s.schemas.get(ch.schema_id)
            if sch is None or ch.message_encoding != "cdr":
                continue
            pkg, typ = mcap_schemas.split_type(sch.name)
            cls = getattr(importlib.import_module(f"{pkg}.msg"), typ)
            try:
                profiles = parse_qos_yaml(ch.metadata.get("offered_qos_profiles", ""))
            except Exception:  # noqa: BLE001
                profiles = []
            qos = rclpy_qos(profiles[0] if profiles else SENSOR_QOS)
            pubs[cid] = node.create_publisher(cls, ch.topic, qos)
            count[ch.topic] = 0
        if not msgs:
            return count
        if wait_subscribers > 0:
            from rclpy.executors import SingleThreadedExecutor

            ex = SingleThreadedExecutor(context=node.context)
            ex.add_node(node)
            end = time.monotonic() + wait_subscribers
            while time.monotonic() < end and any(p.get_subscription_count() == 0
                                                 for p in pubs.values()):
                ex.spin_once(timeout_sec=0.05)
            ex.shutdown()
        t0 = msgs[0].log_time
        wall0 = time.perf_counter()
        for m in msgs:
            pub = pubs.get(m.channel_id)
            if pub is None:
                continue
            if stop is not None and stop():
                break
            if rate > 0:
                ahead = (m.log_time - t0) / 1e9 / rate - (time.perf_counter() - wall0)
                if ahead > 0:
                    time.sleep(ahead)
            pub.publish(m.data)
            count[m.topic] += 1
    finally:
        node.destroy_node()
    return count


# ------------------------------------------------------------------ synthetic recordings
def write_synthetic_recording(path: str | Path, duration: float, *, offset_rate: float = 1.0,
                              sea_state_every: float = 60.0, water_depth: float = 2000.0,
                              start_ns: int = 1_700_000_000_000_000_000,
                              profile: bool = True) -> int:
    """A rig feed written by another writer (``mcap_ros2.writer.Writer``, as ``ros2 bag
    record`` would: ros2 profile, no QoS metadata): vessel offset at ``offset_rate`` [Hz],
    wave, current, wind (and a current profile) every ``sea_state_every`` [s].

    The values are smooth deterministic functions of time (slow drift of the vessel within
    1 % of ``water_depth``, a sea that builds and eases). Returns the number of messages.
    """
    from mcap_ros2.writer import Writer

    defs = {t: mcap_schemas.definition_text(t) for t in
            ("geometry_msgs/msg/PointStamped", "geometry_msgs/msg/Vector3Stamped",
             "std_msgs/msg/Float64MultiArray")}
    n = 0
    with open(path, "wb") as f:
        w = Writer(f)
        sch = {t: w.register_msgdef(t, d) for t, d in defs.items()}

        def header(t_ns: int) -> dict[str, Any]:
            return {"stamp": {"sec": t_ns // 1_000_000_000, "nanosec": t_ns % 1_000_000_000},
                    "frame_id": "well"}

        def vec(topic: str, t_ns: int, x: float, y: float, z: float) -> None:
            w.write_message(topic, sch["geometry_msgs/msg/Vector3Stamped"],
                            {"header": header(t_ns), "vector": {"x": x, "y": y, "z": z}},
                            log_time=t_ns, publish_time=t_ns)

        steps = int(math.floor(duration * offset_rate + 1e-9))
        sea_period = max(int(round(sea_state_every * offset_rate)), 1)
        for j in range(steps + 1):
            t = j / offset_rate
            t_ns = start_ns + int(round(t * 1e9))
            if j % sea_period == 0:
                build = 0.5 * (1 - math.cos(2 * math.pi * t / 3600.0))
                vec("/sea_state/wave", t_ns, 2.5 + 1.5 * build, 8.5 + 1.0 * build,
                    10.0 * math.sin(2 * math.pi * t / 1800.0))
                ang = math.radians(15.0 * math.sin(2 * math.pi * t / 2400.0))
                speed = 1.0 + 0.2 * build
                vec("/sea_state/current", t_ns, speed * math.cos(ang), speed * math.sin(ang), 0.0)
                vec("/sea_state/wind", t_ns, 5.0 + 3.0 * build, 1.0, 0.0)
                n += 3
                if profile:
                    rows = [(0.0, speed, 0.0), (0.3 * water_depth, 0.6 * speed, 0.05),
                            (water_depth, 0.0, 0.0)]
                    data = [float(v) for r in rows for v in r]
                    w.write_message("/sea_state/current_profile",
                                    sch["std_msgs/msg/Float64MultiArray"],
                                    {"layout": {"dim": [
                                        {"label": "depth", "size": len(rows),
                                         "stride": len(data)},
                                        {"label": "depth_m,east_m_s,north_m_s", "size": 3,
                                         "stride": 3}], "data_offset": 0}, "data": data},
                                    log_time=t_ns, publish_time=t_ns)
                    n += 1
            x = water_depth * (0.004 + 0.003 * math.sin(2 * math.pi * t / 600.0))
            y = water_depth * 0.002 * math.sin(2 * math.pi * t / 900.0)
            w.write_message("/vessel/offset", sch["geometry_msgs/msg/PointStamped"],
                            {"header": header(t_ns), "point": {"x": x, "y": y, "z": 0.0}},
                            log_time=t_ns, publish_time=t_ns)
            n += 1
        w.finish()
    return n
