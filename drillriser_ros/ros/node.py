"""The live twin: an rclpy node that steps the engine in real time and raises safety alarms.

Thin by design: parameters in (:mod:`.params`), validated inputs (:mod:`.inputs`), model
steps and alarm checks on the engine thread (:mod:`.engine`), messages out
(:mod:`.conversions`) and diagnostics (:mod:`.diagnostics`, :mod:`.health`). The executor
never runs an engine step: it publishes the latest completed state at its rates. Every
received and published message is also handed to the registered *sinks* (MCAP, Rerun, ...
recorders; see :class:`Sink`).

Run it as ``drillriser node [--ros-args --params-file config/drillriser.yaml]``.
"""

from __future__ import annotations

import gc
import math
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from typing import Any, Protocol

import numpy as np
import rclpy
from builtin_interfaces.msg import Time as TimeMsg
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped, Vector3Stamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Imu, JointState, NavSatFix, PointCloud2
from std_msgs.msg import Float64, Float64MultiArray
from visualization_msgs.msg import MarkerArray

from ..case.schema import Case
from ..engine.integrator import StepFailed
from ..engine.postpro import Snapshot
from ..engine.slip import twin_slip_speeds
from ..engine.twin import Twin, warm_up_kernels
from ..interface import DIAG_TOPIC, DS_CLOUD_TOPIC, JOINT_TOPIC, MARKER_TOPIC, RISER_CLOUD_TOPIC
from ..io.case_file import load_case, parse_overrides
from ..messages import conversions as conv
from ..monitors import health
from ..monitors import params as prm
from ..monitors.alarm_log import AlarmLog
from ..monitors.cpu_latency import CpuLatencyRequest
from ..monitors.diagnostics import Status, Updater, check_status, fmt
from ..monitors.inputs import MEASURED_TOPICS, OPERATING_INPUTS, RIG_TOPICS, TOPICS, InputSet
from ..monitors.operating import OperatingFollower, operating_status
from ..monitors.runner import EngineRunner, Percentiles
from ..monitors.safety import SafetyMonitor
from .assimilation import NodeAssimilation
from .hooks import NodeHook as FatigueHook
from .hooks import attach as attach_watch_circle
from .qos import STATE_QOS

#: Node name (the params-file key).
NODE_NAME = "drillriser"
#: Input message types.
INPUT_TYPES: dict[str, type] = {"vessel_offset": PointStamped, "wave": Vector3Stamped,
                                "current": Vector3Stamped,
                                "current_profile": Float64MultiArray, "wind": Vector3Stamped}
_DECODERS: dict[str, Callable[[Any], Any]] = {
    "vessel_offset": conv.offset_from_msg, "wave": conv.wave_from_msg,
    "current": conv.velocity_from_msg, "current_profile": conv.profile_from_msg,
    "wind": conv.velocity_from_msg,
    "vessel_fix": conv.fix_from_msg, "vessel_imu": conv.yaw_from_imu_msg,
    "vessel_odometry": conv.offset_from_odometry_msg,
    "measured_joints": conv.measured_joints_from_msg,
    "measured_inclinations": conv.inclinations_from_msg,
    **dict.fromkeys(OPERATING_INPUTS, conv.value_from_msg)}
#: Message types of the rig's inputs (interface.RIG_INPUTS).
RIG_INPUT_TYPES: dict[str, type] = {"vessel_fix": NavSatFix, "vessel_imu": Imu,
                                    "vessel_odometry": Odometry,
                                    **dict.fromkeys(OPERATING_INPUTS, Float64)}
#: Message types of the measurements of the riser (interface.MEASURED_INPUTS).
MEASURED_INPUT_TYPES: dict[str, type] = {"measured_joints": JointState,
                                          "measured_inclinations": Float64MultiArray}
#: GIL switch interval while the engine thread runs [s] (Python's default is 5 ms): how long
#: the executor may wait for the GIL when a publish timer fires during pure-Python engine work.
SWITCH_INTERVAL_S = 0.001

#: Topics rclpy publishes for every node: not the twin's outputs.
RCLPY_OWN_TOPICS = ("/rosout", "/parameter_events")


class Sink(Protocol):
    """An output sink: gets every input received and every message published.

    ``stamp_ns`` is the node clock (wall or /clock) in integer nanoseconds at the call (the
    messages' header stamps carry the model time of the state). Calls happen on the executor
    thread, never the engine thread: a slow sink must queue work to its own thread. An
    exception in a sink is logged and the sink removed; the node keeps running.
    """

    def on_inputs(self, topic: str, msg: Any, stamp_ns: int) -> None: ...

    def on_outputs(self, topic: str, msg: Any, stamp_ns: int) -> None: ...

    def close(self) -> None: ...


def _descriptor(spec: prm.ParamSpec) -> ParameterDescriptor:
    d = ParameterDescriptor(description=(f"{spec.description} [{spec.unit}]" if spec.unit
                                         else spec.description),
                            read_only=spec.read_only)
    if spec.choices:
        d.additional_constraints = "one of: " + ", ".join(spec.choices)
    if spec.lo is not None and spec.hi is not None:
        if isinstance(spec.default, bool):
            pass
        elif isinstance(spec.default, int):
            d.integer_range = [IntegerRange(from_value=int(spec.lo), to_value=int(spec.hi),
                                            step=1)]
        else:
            d.floating_point_range = [FloatingPointRange(from_value=float(spec.lo),
                                                         to_value=float(spec.hi), step=0.0)]
    return d


#: Sliding speed of the drillstring on the riser wall per node (kept as a name here).
slip_speeds = twin_slip_speeds


class TwinNode(Node):
    """The drillriser live twin node.

    The engine steps on its own thread (:class:`~.engine.EngineRunner`); this node's
    executor only takes inputs, answers parameter changes and publishes the latest completed
    state at ``publish_rate`` and ``/diagnostics`` every ``diagnostics_period``, whatever a
    step costs.

    Parameters
    ----------
    case
        Case to run; default: from the ``case_file`` / ``case_overrides`` parameters.
    sinks
        Output sinks (see :class:`Sink`); more can be added with :meth:`add_sink`.
    twin_factory
        Builds the :class:`Twin` (tests inject failing or slow twins here).
    start_engine
        Start the engine thread at once (False: call :meth:`start_engine` later).
    Other keyword arguments go to :class:`rclpy.node.Node` (``context``,
    ``parameter_overrides``, ``namespace``, ...).
    """

    def __init__(self, *, case: Case | None = None, sinks: Sequence[Sink] = (),
                 twin_factory: Callable[[Case], Twin] | None = None,
                 node_name: str = NODE_NAME, start_engine: bool = True,
                 **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        self.sinks: list[Sink] = list(sinks)
        self._sink_errors = 0
        self._recorder_dropped: dict[int, int] = {}
        for spec in prm.SPECS:
            self.declare_parameter(spec.name, spec.default, _descriptor(spec))
        self.case = case if case is not None else self._load_case()
        for spec in prm.OPERATING:
            default = prm.operating_defaults(self.case)[spec.name]
            self.declare_parameter(spec.name, float(default), _descriptor(spec))
        values = self._values()
        reason = prm.validate(values) or prm.position_problem(values, self.case)
        if reason:
            raise ValueError(f"invalid parameters: {reason}")
        self.frame_id = str(values["frame_id"])
        self.hardware_id = str(values["hardware_id"])

        # ---- model
        start_failure = None
        factory = twin_factory or (lambda c: Twin(c))
        try:
            twin = factory(self.case)
        except (StepFailed, np.linalg.LinAlgError, FloatingPointError) as exc:
            self.get_logger().error(f"static start failed ({exc}); starting straight at rest")
            twin = Twin(self.case, start_static=False)
            start_failure = f"static start failed: {exc}"
        # the stepping kernels compile (an empty numba cache) or load now, not in the engine
        # thread's first step, where they would hold the GIL and the engine back
        ready = warm_up_kernels(self.case) + conv.warm_up_kernels(twin.snapshot())
        self.get_logger().info(f"engine kernels ready in {ready:.1f} s")
        self.limits = prm.limits_from(values)
        monitor = SafetyMonitor(self.case, self.limits, twin.structure.tributary)
        inputs = InputSet(prm.bounds_for(values, self.case), prm.timeouts_from(values),
                          float(values["inputs.reject_hold"]))
        #: The drilling values in use and when the twin takes them (monitors/operating.py).
        self.operating = OperatingFollower(prm.operating_request(values),
                                           **prm.follower_settings(values))
        self.dt = float(values["time_step"]) or self.case.time.step
        self.engine = EngineRunner(twin, monitor, inputs, self.now,
                                   prm.runner_settings_from(values, self.dt), self.get_logger())
        #: The CPU wake-up latency request (``solver.cpu_latency_us``; made at the engine's
        #: start, ended at :meth:`destroy_node`).
        self.cpu_latency = CpuLatencyRequest(int(values["solver.cpu_latency_us"]))
        if start_failure:
            self.engine.counters.failures += 1
            self.engine.counters.last_failure = (self.now(), start_failure)
        self._apply_operating(values, initial=True)
        self.publish_latency = Percentiles()
        self._publish_count = 0

        # ---- ROS interfaces
        self._subs = []
        for name, topic in TOPICS.items():
            self._subs.append(self.create_subscription(
                INPUT_TYPES[name], topic, self._input_callback(name, topic),
                qos_profile_sensor_data))
        for name, topic in RIG_TOPICS.items():  # GNSS, heading, DP, drilling data
            self._subs.append(self.create_subscription(
                RIG_INPUT_TYPES[name], topic, self._input_callback(name, topic),
                qos_profile_sensor_data))
        for name, topic in MEASURED_TOPICS.items():  # the riser's own inclinometers
            self._subs.append(self.create_subscription(
                MEASURED_INPUT_TYPES[name], topic, self._input_callback(name, topic),
                qos_profile_sensor_data))
        self._pub_joint = self.create_publisher(JointState, JOINT_TOPIC, STATE_QOS)
        self._pub_riser = self.create_publisher(PointCloud2, RISER_CLOUD_TOPIC, STATE_QOS)
        self._pub_ds = self.create_publisher(PointCloud2, DS_CLOUD_TOPIC, STATE_QOS)
        self._pub_markers = self.create_publisher(MarkerArray, MARKER_TOPIC, STATE_QOS)
        self._pub_diag = self.create_publisher(DiagnosticArray, DIAG_TOPIC, STATE_QOS)
        self.updater = Updater(self.get_name(), self.hardware_id,
                               float(values["diagnostics_period"]))
        self._alarm_log = AlarmLog()  # the levels last logged, by status name
        self.updater.add(self._alarm_statuses)
        self.updater.add(self._input_statuses)
        self.updater.add(self._solver_statuses)
        self.updater.add(self._recording_statuses)
        self.updater.add(self._operating_statuses)  # tension plausibility (WARN)
        # ---- fatigue and VIV monitoring (ros/hooks.py), fed by the engine
        self.fatigue = FatigueHook(self)
        self.engine.observers.append(self.fatigue.observe)
        self.engine.resync_observers.append(self.fatigue.resync)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._after_set_parameters)
        # a cheap tick at the step period wakes the engine (matters under /clock)
        self._wake_timer = self.create_timer(self.dt, self.engine.wake)
        self._publish_timer = self.create_timer(1.0 / float(values["publish_rate"]),
                                                self._on_publish_timer)
        # ---- watch circle + tension advice, computed in a background process
        self.watch_circle = attach_watch_circle(self)
        # ---- measured angles against the model, the current fitted to them (background)
        self.assimilation = NodeAssimilation(self)
        self.get_logger().info(
            f"twin of case '{self.case.name}' ({self.case.water_depth:g} m, "
            f"{twin.structure.nodes} node levels, drillstring "
            f"{'in' if self.case.drillstring.enabled else 'out'}), step {self.dt:g} s; "
            f"publishing {', '.join(self.published_topics())}")
        if start_engine:
            self.start_engine()

    # ------------------------------------------------------------------ set-up helpers
    def published_topics(self) -> list[str]:
        """The topics this node publishes, from the publishers it created (in that order);
        rclpy's own ``/rosout`` and ``/parameter_events`` are left out."""
        return [p.topic_name for p in self.publishers
                if p.topic_name not in RCLPY_OWN_TOPICS]

    def _load_case(self) -> Case:
        path = self.get_parameter("case_file").value or None
        items = [s for s in (self.get_parameter("case_overrides").value or []) if s.strip()]
        return load_case(path, parse_overrides(items))

    def _values(self) -> dict[str, Any]:
        names = [s.name for s in prm.SPECS] + [s.name for s in prm.OPERATING
                                             if self.has_parameter(s.name)]
        return {n: self.get_parameter(n).value for n in names}

    def start_engine(self) -> None:
        """Start the engine thread; shorten the GIL switch interval and freeze the start-up
        objects out of the garbage collector (see docs/ros_interface.md, "Threads")."""
        if sys.getswitchinterval() > SWITCH_INTERVAL_S:
            sys.setswitchinterval(SWITCH_INTERVAL_S)
        # A full collection walks every object of the process (case, structure, rclpy,
        # numpy...): 25-50 ms with the GIL held, measured as a 1.7-period gap in joint states.
        # Frozen, the start-up objects are never walked again (0.2 ms per full collection).
        gc.collect()
        gc.freeze()
        if self.cpu_latency.asked:
            problem = self.cpu_latency.open()
            if problem is None:
                self.get_logger().info(f"holding a CPU wake-up latency request of "
                                       f"{self.cpu_latency.microseconds} us")
            else:
                self.get_logger().warning(f"solver.cpu_latency_us: {problem}; the machine's "
                                          "idle states are left as they are")
        self.engine.start()

    def add_sink(self, sink: Sink) -> None:
        """Register an output sink (see :class:`Sink`)."""
        self.sinks.append(sink)

    def now(self) -> float:
        """Node clock [s] (wall time, or /clock with use_sim_time)."""
        return self.get_clock().now().nanoseconds * 1e-9

    def _stamp_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    # ------------------------------------------------------------------ views of the engine
    @property
    def twin(self) -> Twin:
        """The engine (owned by the engine thread: read it, change it through ``engine``)."""
        return self.engine.twin

    @property
    def inputs(self) -> InputSet:
        """The live input slots (guarded by ``engine.inputs_lock``)."""
        return self.engine.inputs

    @property
    def monitor(self) -> SafetyMonitor:
        return self.engine.monitor

    @property
    def snapshot(self) -> Snapshot:
        """The latest completed state's snapshot."""
        return self.engine.latest.snapshot

    @property
    def results(self) -> list:
        """Alarm results of the latest completed state."""
        return list(self.engine.latest.results)

    @property
    def steps(self) -> int:
        return self.engine.counters.steps

    @property
    def step_latency(self) -> Percentiles:
        return self.engine.step_latency

    @property
    def dropped_time(self) -> float:
        return self.engine.counters.dropped_time

    @property
    def overruns(self) -> int:
        return self.engine.counters.overruns

    def real_time_factor(self) -> float:
        """Model seconds per clock second over the last few seconds (1.0 = keeping up)."""
        return self.engine.real_time_factor()

    def compute_speed(self) -> float:
        """Model seconds per second of step compute time (headroom over real time)."""
        return self.engine.compute_speed()

    # ------------------------------------------------------------------ sinks
    def _to_sinks(self, kind: str, topic: str, msg: Any, stamp_ns: int) -> None:
        for sink in list(self.sinks):
            try:
                getattr(sink, kind)(topic, msg, stamp_ns)
            except Exception as exc:  # noqa: BLE001 - a sink must never take the node down
                self._sink_errors += 1
                self.get_logger().error(f"sink {type(sink).__name__} failed ({exc!r}); removed")
                self.sinks.remove(sink)

    def _publish(self, pub: Any, topic: str, msg: Any, stamp_ns: int) -> None:
        pub.publish(msg)
        if self.sinks:
            self._to_sinks("on_outputs", topic, msg, stamp_ns)

    # ------------------------------------------------------------------ inputs
    def _input_callback(self, name: str, topic: str) -> Callable[[Any], None]:
        decode = _DECODERS[name]
        lock = self.engine.inputs_lock
        inputs = self.engine.inputs

        operating = name in OPERATING_INPUTS

        def callback(msg: Any) -> None:
            stamp = self._stamp_ns()
            with lock:
                # frame, stamp, decoding (with the exact reason) and values in one place
                accepted = inputs.offer_message(name, msg, decode, stamp * 1e-9)
            if operating and accepted:
                self._follow_operating(stamp * 1e-9)
            if self.sinks:
                self._to_sinks("on_inputs", topic, msg, stamp)
        return callback

    def _follow_operating(self, now: float) -> None:
        """Hand the drilling values in use to the engine when a change is due (at most once
        per ``inputs.operating_interval``; see monitors/operating.py)."""
        with self.engine.inputs_lock:
            self.operating.offer(self.inputs.take_operating(now))
            want = self.operating.due(now, self.case.drillstring.rpm)
        if want is not None:
            self.engine.set_operating(want)

    # ------------------------------------------------------------------ publishing
    def _allowable(self) -> float:
        return self.limits.von_mises_fraction * self.case.riser.yield_strength

    def _wanted(self, pub: Any) -> bool:
        """Whether a message for ``pub`` has a reader (a subscriber, or a sink that records
        its topic: ``sink.records(topic)`` when the sink has it, e.g. an MCAP logger whose
        profile leaves the topic out): the profiles and markers are not built for nobody."""
        if pub.get_subscription_count() > 0:
            return True
        return any(getattr(sink, "records", None) is None or sink.records(pub.topic_name)
                   for sink in self.sinks)

    def _on_publish_timer(self) -> None:
        wall0 = time.perf_counter()
        now_ns = self._stamp_ns()
        if now_ns <= 0:
            return
        done = self.engine.latest  # one reference: a consistent state whatever the engine does
        snap = done.snapshot
        sec, nsec = divmod(done.stamp_ns or now_ns, 1_000_000_000)
        hdr = conv.header(TimeMsg(sec=sec, nanosec=nsec), self.frame_id)
        self._publish_count += 1
        self._publish(self._pub_joint, JOINT_TOPIC, conv.joint_state(snap, hdr), now_ns)
        allowable = self._allowable()
        wanted = self._wanted
        if wanted(self._pub_riser):
            self._publish(self._pub_riser, RISER_CLOUD_TOPIC,
                          conv.riser_cloud(snap, hdr, allowable), now_ns)
        if snap.drillstring is not None and wanted(self._pub_ds):
            self._publish(self._pub_ds, DS_CLOUD_TOPIC,
                          conv.drillstring_cloud(snap, hdr, allowable), now_ns)
        if bool(self.get_parameter("markers.enabled").value) and wanted(self._pub_markers):
            self._publish(self._pub_markers, MARKER_TOPIC, conv.markers(
                snap, hdr, float(self.get_parameter("markers.exaggeration").value),
                allowable), now_ns)
        self.fatigue.publish(hdr, now_ns, now_ns * 1e-9)  # riser/fatigue
        self.publish_latency.add(time.perf_counter() - wall0)
        now = now_ns * 1e-9
        if self.operating.live:  # a change held back by the rate bound
            self._follow_operating(now)
        statuses = self.updater.collect()
        self._log_level_changes(statuses)
        if self.updater.due(now, statuses):
            sec, nsec = divmod(now_ns, 1_000_000_000)
            dhdr = conv.header(TimeMsg(sec=sec, nanosec=nsec), self.frame_id)
            self._publish(self._pub_diag, DIAG_TOPIC, conv.diagnostic_array(statuses, dhdr),
                          now_ns)
            self.updater.mark_published(now, statuses)

    def _log_level_changes(self, statuses: list[Status]) -> None:
        """One log line per status whose level changed (WARN and ERROR on a rise, INFO on a
        recovery or STALE; monitors/alarm_log.py)."""
        log = self.get_logger()
        # one call site per severity: rclpy's logger fixes a call site's severity
        for severity, text in self._alarm_log.update({s.name: (s.level, s.message)
                                                      for s in statuses}):
            if severity == "ERROR":
                log.error(text)
            elif severity == "WARN":
                log.warning(text)
            else:
                log.info(text)

    # ------------------------------------------------------------------ diagnostics
    def _alarm_statuses(self) -> list[Status]:
        return [check_status(r, self.get_name(), self.hardware_id)
                for r in self.engine.latest.results]

    def _input_statuses(self) -> list[Status]:
        return [health.input_status(self.engine, self.updater, self.now())]

    def _solver_statuses(self) -> list[Status]:
        hold = float(self.get_parameter("solver.error_hold").value)
        extra = [("publish_latency_p50_ms", fmt(1e3 * self.publish_latency.percentile(50))),
                 ("publish_latency_p99_ms", fmt(1e3 * self.publish_latency.percentile(99))),
                 ("sink_errors", str(self._sink_errors)),
                 ("cpu_latency_request", self.cpu_latency.describe())]
        return [health.solver_status(self.engine, self.updater, self.now(), hold, extra)]

    def _recording_statuses(self) -> list[Status]:
        return health.recording_statuses(self.sinks, self.updater, self._recorder_dropped)

    def _operating_statuses(self) -> list[Status]:
        """``operating``: WARN when the tension setting compresses the riser at the
        wellhead (engine/plausibility.py; refused offline, reported live); the operating
        values in use and where each comes from (parameter, topic, stale)."""
        applied = self.operating.applied
        if applied is None:  # the parameters alone
            ratios = tuple(float(self.get_parameter(f"operating.{n}").value) for n in
                           ("riser_top_tension_ratio", "drillstring_top_tension_ratio",
                            "weight_on_bit"))
        else:  # the ratios the twin runs at, from the drilling inputs in use
            twin = self.twin
            ratios = (twin.riser_top_tension_ratio, twin.drillstring_top_tension_ratio,
                      float(applied["weight_on_bit"]))
        latest = self.engine.latest
        case = self.twin.case
        wob = (self.operating.applied or self.operating.base)["weight_on_bit"]
        values = {"hook_load": latest.drillstring_top_tension, "weight_on_bit": wob,
                  "rotary_speed": case.drillstring.rpm,
                  "mud_density": case.fluids.mud_density,
                  "tensioner_load": latest.riser_top_tension}
        now = self.now()
        with self.engine.inputs_lock:
            sources = {n: self.inputs.source(n, now) for n in OPERATING_INPUTS}
        level, message, kv = operating_status(self.case, ratios, values, sources)
        return [self.updater.status("operating", level, message, kv)]

    # ------------------------------------------------------------------ parameters
    def _on_set_parameters(self, changed: list[Parameter]) -> SetParametersResult:
        values = self._values()
        for p in changed:
            values[p.name] = p.value
            if isinstance(p.value, float) and not math.isfinite(p.value):
                return SetParametersResult(successful=False,
                                           reason=f"{p.name}: must be a finite number")
        reason = prm.validate(values) or prm.position_problem(values, self.case)
        return SetParametersResult(successful=reason is None, reason=reason or "")

    def _after_set_parameters(self, changed: list[Parameter]) -> None:
        names = {p.name for p in changed}
        values = self._values()
        engine = self.engine
        if any(n.startswith("operating.") for n in names):
            self._apply_operating(values)
        if any(n.startswith(("inputs.operating", "inputs.rotary_speed")) for n in names):
            settings = prm.follower_settings(values)
            with engine.inputs_lock:
                for k, v in settings.items():
                    setattr(self.operating, k, v)
        if any(n.startswith("alarms.") for n in names):
            self.limits = prm.limits_from(values)
            engine.set_limits(self.limits, then=self.updater.request)
        if any(n.startswith("inputs.") for n in names):
            with engine.inputs_lock:
                source_was = engine.inputs.bounds.position_source
                for n, t in prm.timeouts_from(values).items():
                    engine.inputs.set_timeout(n, t)
                engine.inputs.bounds = prm.bounds_for(values, self.case)
                engine.inputs.reject_hold = float(values["inputs.reject_hold"])
                source = engine.inputs.bounds.position_source
            if source != source_was:
                self._restart_position(source_was, source)
        if "hardware_id" in names:
            self.hardware_id = str(values["hardware_id"])
            self.updater.hardware_id = self.hardware_id
        if "diagnostics_period" in names:
            self.updater.period = float(values["diagnostics_period"])
        if "time_step" in names:
            self.dt = float(values["time_step"]) or self.case.time.step
            self.destroy_timer(self._wake_timer)
            self._wake_timer = self.create_timer(self.dt, engine.wake)
        if "time_step" in names or any(n.startswith(("solver.", "inputs.jump")) for n in names):
            engine.set_settings(prm.runner_settings_from(values, self.dt))
        if "publish_rate" in names:
            self.destroy_timer(self._publish_timer)
            self._publish_timer = self.create_timer(1.0 / float(values["publish_rate"]),
                                                    self._on_publish_timer)

    def _apply_operating(self, values: dict[str, Any], initial: bool = False) -> None:
        # a top tension in newtons (> 0) is used instead of the ratio; a drilling input in
        # use stays in force over its parameter
        base = prm.operating_request(values)
        with self.engine.inputs_lock:
            self.operating.set_base(base)
            want = self.operating.request() if self.operating.applied is not None else base
            if self.operating.applied is not None:
                self.operating.applied = dict(want)
        if initial and want == prm.operating_request(prm.operating_defaults(self.case)):
            return
        self.engine.set_operating(want)

    def _restart_position(self, old: str, new: str) -> None:
        """A change of position source: the new source's first sample resynchronises the
        twin at its offset (the runner's first-sample path), as at the start; the model
        never integrates across the step between two sources."""
        engine = self.engine
        self.get_logger().info(f"inputs.position_source {old} -> {new}: the twin is "
                               f"resynchronised at the first {new} sample")
        engine.call(engine.forget_position)

    # ------------------------------------------------------------------ shutdown
    def close_sinks(self) -> None:
        """Close every sink (errors logged, never raised)."""
        for sink in self.sinks:
            try:
                sink.close()
            except Exception as exc:  # noqa: BLE001
                self.get_logger().error(f"closing sink {type(sink).__name__}: {exc!r}")
        self.sinks = []

    def destroy_node(self) -> None:
        """Stop the engine thread, close the sinks, then destroy the node."""
        self.engine.stop()
        if getattr(self, "cpu_latency", None) is not None:
            self.cpu_latency.close()
        if getattr(self, "fatigue", None) is not None:  # save the fatigue state
            self.fatigue.close()
        if getattr(self, "watch_circle", None) is not None:  # stop the worker process
            self.watch_circle.close()
        if getattr(self, "assimilation", None) is not None:  # and the estimator's
            self.assimilation.close()
        self.close_sinks()
        super().destroy_node()

    def summary(self) -> dict[str, Any]:
        """Final figures: alarm levels, real-time performance, counters (for the CLI)."""
        statuses = self.updater.collect()
        e = self.engine
        with e.inputs_lock:
            accepted = {n: s.accepted for n, s in e.inputs.slots.items()}
            rejected = {n: s.rejected for n, s in e.inputs.slots.items()}
        return {
            "model_time_s": e.latest.snapshot.t, "steps": e.counters.steps,
            "lag_s": e.lag(self.now()),
            "real_time_factor": self.real_time_factor(), "compute_speed": self.compute_speed(),
            "step_latency_p50_ms": 1e3 * e.step_latency.percentile(50),
            "step_latency_p99_ms": 1e3 * e.step_latency.percentile(99),
            "publish_latency_p50_ms": 1e3 * self.publish_latency.percentile(50),
            "publish_latency_p99_ms": 1e3 * self.publish_latency.percentile(99),
            **health.summary_counters(e),
            "inputs_accepted": accepted, "inputs_rejected": rejected,
            "diagnostics": {s.name: {"level": s.level, "message": s.message}
                            for s in statuses},
        }


def spin(node: Node, duration: float | None = None,
         extra_nodes: Iterable[Node] = ()) -> None:
    """Spin ``node`` (and ``extra_nodes``) until shutdown or ``duration`` wall seconds."""
    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    for n in extra_nodes:
        executor.add_node(n)
    deadline = None if duration is None else time.monotonic() + duration
    try:
        while node.context.ok() and (deadline is None or time.monotonic() < deadline):
            executor.spin_once(timeout_sec=0.05)
    finally:
        executor.shutdown()


def main(args: Sequence[str] | None = None) -> int:
    """Entry point for colcon / ``python -m drillriser_ros.ros.node`` (ROS args only)."""
    rclpy.init(args=list(args) if args is not None else None)
    node = None
    try:
        node = TwinNode()
        spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
