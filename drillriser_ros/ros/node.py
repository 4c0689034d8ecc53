"""The live twin: an rclpy node that steps the engine in real time and raises safety alarms.

Thin by design: parameters in (:mod:`.params`), validated inputs (:mod:`.inputs`), model
steps (:class:`~drillriser_ros.model.twin.Twin`), alarm checks
(:class:`~drillriser_ros.model.limits.SafetyMonitor`), messages out (:mod:`.conversions`)
and diagnostics (:mod:`.diagnostics`). Every received and published message is also handed
to the registered *sinks* (MCAP, Rerun, ... recorders; see :class:`Sink`).

Run it as ``drillriser node [--ros-args --params-file config/drillriser.yaml]``.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable, Iterable, Sequence
from typing import Any, Protocol

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped, Vector3Stamped
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState, PointCloud2
from std_msgs.msg import Float64MultiArray
from visualization_msgs.msg import MarkerArray

from ..interface import DIAG_TOPIC, DS_CLOUD_TOPIC, JOINT_TOPIC, MARKER_TOPIC, RISER_CLOUD_TOPIC
from ..io.case_file import load_case, parse_overrides
from ..model.config import Case
from ..model.integrator import StepFailed, StepInfo
from ..model.limits import ERROR, OK, WARN, SafetyMonitor, twin_slip_speeds
from ..model.postpro import Snapshot
from ..model.twin import Twin
from . import conversions as conv
from . import params as prm
from .diagnostics import Status, Updater, check_status, fmt
from .inputs import TOPICS, InputSet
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
    "wind": conv.velocity_from_msg}
#: Load shedding levels: 0 all outputs; 1 markers at 1/5 rate; 2 no markers, profiles at 1/2.
SHED_MAX = 2


class Sink(Protocol):
    """An output sink: gets every input received and every message published.

    ``stamp_ns`` is the node clock (wall or /clock) in integer nanoseconds. Calls happen on
    the executor thread: a slow sink must queue work to its own thread. An exception in a
    sink is logged and the sink removed; the node keeps running.
    """

    def on_inputs(self, topic: str, msg: Any, stamp_ns: int) -> None: ...

    def on_outputs(self, topic: str, msg: Any, stamp_ns: int) -> None: ...

    def close(self) -> None: ...


class Percentiles:
    """Latency samples in a fixed ring buffer [s] (bounded memory)."""

    def __init__(self, size: int = 2000) -> None:
        self._buf = np.zeros(size)
        self._n = 0

    def add(self, value: float) -> None:
        self._buf[self._n % self._buf.size] = value
        self._n += 1

    def values(self) -> np.ndarray:
        return self._buf[:min(self._n, self._buf.size)]

    def percentile(self, q: float) -> float:
        v = self.values()
        return float(np.percentile(v, q)) if v.size else math.nan

    @property
    def count(self) -> int:
        return self._n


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

    Parameters
    ----------
    case
        Case to run; default: from the ``case_file`` / ``case_overrides`` parameters.
    sinks
        Output sinks (see :class:`Sink`); more can be added with :meth:`add_sink`.
    twin_factory
        Builds the :class:`Twin` (tests inject failing twins here).
    Other keyword arguments go to :class:`rclpy.node.Node` (``context``,
    ``parameter_overrides``, ``namespace``, ...).
    """

    def __init__(self, *, case: Case | None = None, sinks: Sequence[Sink] = (),
                 twin_factory: Callable[[Case], Twin] | None = None,
                 node_name: str = NODE_NAME, **kwargs: Any) -> None:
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
        reason = prm.validate(values)
        if reason:
            raise ValueError(f"invalid parameters: {reason}")
        self.frame_id = str(values["frame_id"])
        self.hardware_id = str(values["hardware_id"])

        # ---- model
        self._failures = 0
        self._last_failure: tuple[float, str] | None = None
        factory = twin_factory or (lambda c: Twin(c))
        try:
            self.twin = factory(self.case)
        except (StepFailed, np.linalg.LinAlgError, FloatingPointError) as exc:
            self.get_logger().error(f"static start failed ({exc}); starting straight at rest")
            self.twin = Twin(self.case, start_static=False)
            self._note_failure(f"static start failed: {exc}")
        self._apply_operating(values, initial=True)
        self.limits = prm.limits_from(values)
        self.monitor = SafetyMonitor(self.case, self.limits, self.twin.structure.tributary)
        self.inputs = InputSet(prm.bounds_from(values, self.case.water_depth),
                               prm.timeouts_from(values), float(values["inputs.reject_hold"]))
        self.snapshot: Snapshot = self.twin.snapshot()
        self.results: list = []

        # ---- real-time bookkeeping
        self.dt = float(values["time_step"]) or self.case.time.step
        self.max_catchup = int(values["max_catchup_steps"])
        self._clock_ref: float | None = None
        self._elapsed = 0.0  # model time advanced since the reference [s]
        self.steps = 0
        self.overruns = 0
        self.dropped_time = 0.0
        self._last_overrun: float | None = None
        self.step_latency = Percentiles()
        self.publish_latency = Percentiles()
        self._rtf_hist: deque[tuple[float, float, float]] = deque(maxlen=64)
        self._compute = 0.0  # step compute time [s] (for compute speed)
        self._busy: deque[tuple[float, float]] = deque(maxlen=256)  # (wall, busy) per tick
        self.shed_level = 0
        self._shed_changed = time.monotonic()
        self._publish_count = 0
        self.last_info: StepInfo | None = None

        # ---- ROS interfaces
        self._subs = []
        for name, topic in TOPICS.items():
            self._subs.append(self.create_subscription(
                INPUT_TYPES[name], topic, self._input_callback(name, topic),
                qos_profile_sensor_data))
        self._pub_joint = self.create_publisher(JointState, JOINT_TOPIC, STATE_QOS)
        self._pub_riser = self.create_publisher(PointCloud2, RISER_CLOUD_TOPIC, STATE_QOS)
        self._pub_ds = self.create_publisher(PointCloud2, DS_CLOUD_TOPIC, STATE_QOS)
        self._pub_markers = self.create_publisher(MarkerArray, MARKER_TOPIC, STATE_QOS)
        self._pub_diag = self.create_publisher(DiagnosticArray, DIAG_TOPIC, STATE_QOS)
        self.updater = Updater(self.get_name(), self.hardware_id,
                               float(values["diagnostics_period"]))
        self.updater.add(self._alarm_statuses)
        self.updater.add(self._input_statuses)
        self.updater.add(self._solver_statuses)
        self.updater.add(self._recording_statuses)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._after_set_parameters)
        self._step_timer = self.create_timer(self.dt, self._on_step_timer)
        self._publish_timer = self.create_timer(1.0 / float(values["publish_rate"]),
                                                self._on_publish_timer)
        self.get_logger().info(
            f"twin of case '{self.case.name}' ({self.case.water_depth:g} m, "
            f"{self.twin.structure.nodes} node levels, drillstring "
            f"{'in' if self.case.drillstring.enabled else 'out'}), step {self.dt:g} s")

    # ------------------------------------------------------------------ set-up helpers
    def _load_case(self) -> Case:
        path = self.get_parameter("case_file").value or None
        items = [s for s in (self.get_parameter("case_overrides").value or []) if s.strip()]
        return load_case(path, parse_overrides(items))

    def _values(self) -> dict[str, Any]:
        names = [s.name for s in prm.SPECS] + [s.name for s in prm.OPERATING
                                             if self.has_parameter(s.name)]
        return {n: self.get_parameter(n).value for n in names}

    def add_sink(self, sink: Sink) -> None:
        """Register an output sink (see :class:`Sink`)."""
        self.sinks.append(sink)

    def now(self) -> float:
        """Node clock [s] (wall time, or /clock with use_sim_time)."""
        return self.get_clock().now().nanoseconds * 1e-9

    def _stamp_ns(self) -> int:
        return self.get_clock().now().nanoseconds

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

        def callback(msg: Any) -> None:
            stamp = self._stamp_ns()
            try:
                raw = decode(msg)
            except (ValueError, TypeError, AttributeError):
                raw = None
            self.inputs.offer(name, raw, stamp * 1e-9)
            if self.sinks:
                self._to_sinks("on_inputs", topic, msg, stamp)
        return callback

    def _apply_inputs(self, now: float) -> None:
        new = self.inputs.take(now)
        if not new:
            return
        kwargs: dict[str, Any] = {}
        if "vessel_offset" in new:
            kwargs["vessel_offset"] = new["vessel_offset"]
        if "wave" in new:
            kwargs["wave"] = new["wave"]
        if "current" in new:
            kwargs["current_velocity"] = new["current"]
        if "wind" in new:
            kwargs["wind_velocity"] = new["wind"]
        if "current_profile" in new:
            kwargs["current_profile"] = new["current_profile"]
        try:
            self.twin.set_inputs(**kwargs)
        except ValueError as exc:  # validated already; keep running whatever happens
            self.get_logger().error(f"model refused inputs {kwargs}: {exc}")

    # ------------------------------------------------------------------ stepping
    def _note_failure(self, message: str) -> None:
        self._failures += 1
        self._last_failure = (self.now(), message)

    def _on_step_timer(self) -> None:
        wall0 = time.perf_counter()
        now = self.now()
        if now <= 0.0:  # use_sim_time and no /clock yet
            return
        self._apply_inputs(now)
        if self._clock_ref is None:
            self._clock_ref = now
            return
        owed = (now - self._clock_ref) - self._elapsed
        if owed < -self.max_catchup * self.dt:  # the clock jumped back: re-anchor
            self._clock_ref = now - self._elapsed
            return
        due = int(math.floor(owed / self.dt + 1e-6))
        run = min(due, self.max_catchup)
        for _ in range(max(run, 0)):
            if not self._step_once():
                break
        backlog = due - run
        if backlog > 0:
            self.overruns += 1
            self._last_overrun = now
            if backlog > self.max_catchup:  # bounded: drop what one more tick can't catch up
                drop = (backlog - self.max_catchup) * self.dt
                self._clock_ref += drop
                self.dropped_time += drop
        self._rtf_hist.append((now, self._elapsed, self._compute))
        self._busy.append((time.perf_counter(), time.perf_counter() - wall0))

    def _step_once(self) -> bool:
        saved = self.twin.save_state()
        t0 = time.perf_counter()
        try:
            info = self.twin.step(self.dt)
        except StepFailed as exc:  # the twin has rolled back already
            self._step_failed(str(exc))
            return False
        except Exception as exc:  # noqa: BLE001 - the model never takes the node down
            self.twin.restore_state(saved)
            self._step_failed(f"{type(exc).__name__}: {exc}")
            return False
        self._elapsed += self.dt
        self.steps += 1
        self.last_info = info
        snap = self.twin.snapshot()
        self.snapshot = snap
        self.monitor.observe(snap, self.dt, slip_speeds(self.twin))
        # step latency: the whole per-step work (engine step, snapshot, alarm accumulation)
        dt_wall = time.perf_counter() - t0
        self.step_latency.add(dt_wall)
        self._compute += dt_wall
        return True

    def _step_failed(self, message: str) -> None:
        # time passes even when the model cannot: skip this step's worth of clock
        self._elapsed += self.dt
        self.dropped_time += self.dt
        self._note_failure(message)
        self.get_logger().error(f"model step failed, state restored: {message}",
                                throttle_duration_sec=5.0)

    # ------------------------------------------------------------------ publishing
    def _allowable(self) -> float:
        return self.limits.von_mises_fraction * self.case.riser.yield_strength

    def _on_publish_timer(self) -> None:
        wall0 = time.perf_counter()
        now = self.now()
        if now <= 0.0:
            return
        self._update_shedding()
        stamp_ns = self._stamp_ns()
        hdr = conv.header(self.get_clock().now().to_msg(), self.frame_id)
        snap = self.snapshot
        self._publish_count += 1
        k = self._publish_count
        self._publish(self._pub_joint, JOINT_TOPIC, conv.joint_state(snap, hdr), stamp_ns)
        if self.shed_level < 2 or k % 2 == 0:
            allowable = self._allowable()
            self._publish(self._pub_riser, RISER_CLOUD_TOPIC,
                          conv.riser_cloud(snap, hdr, allowable), stamp_ns)
            if snap.drillstring is not None:
                self._publish(self._pub_ds, DS_CLOUD_TOPIC,
                              conv.drillstring_cloud(snap, hdr, allowable), stamp_ns)
        markers_on = bool(self.get_parameter("markers.enabled").value)
        if markers_on and (self.shed_level == 0 or (self.shed_level == 1 and k % 5 == 0)):
            self._publish(self._pub_markers, MARKER_TOPIC, conv.markers(
                snap, hdr, float(self.get_parameter("markers.exaggeration").value),
                self._allowable()), stamp_ns)
        self.results = self._evaluate(snap)
        self.publish_latency.add(time.perf_counter() - wall0)
        statuses = self.updater.collect()
        if self.updater.due(now, statuses):
            self._publish(self._pub_diag, DIAG_TOPIC, conv.diagnostic_array(statuses, hdr),
                          stamp_ns)
            self.updater.mark_published(now, statuses)
        self._busy.append((time.perf_counter(), time.perf_counter() - wall0))

    def _evaluate(self, snap: Snapshot) -> list:
        s = self.twin.structure
        w = ei = None
        if s.drillstring is not None and s.drillstring_tension is not None:
            w = s.drillstring_tension.weight
            ei = s.drillstring.bending_stiffness
        return self.monitor.evaluate(snap, self.twin.riser_top_tension, w, ei)

    def _busy_fraction(self, span: float = 2.0) -> float:
        if len(self._busy) < 2:
            return 0.0
        t_end = self._busy[-1][0]
        recent = [(t, b) for t, b in self._busy if t >= t_end - span]
        elapsed = max(t_end - recent[0][0], 1e-3)
        return min(1.0, sum(b for _, b in recent[1:]) / elapsed)

    def _update_shedding(self) -> None:
        now_w = time.monotonic()
        if now_w - self._shed_changed < 2.0:
            return
        # wall-clock busy fraction means nothing when /clock drives time (it may race ahead
        # of wall time on purpose); then only a backlog beyond the catch-up bound counts
        sim = bool(self.get_parameter("use_sim_time").value)
        busy = 0.0 if sim else self._busy_fraction()
        lagging = self._last_overrun is not None and self.now() - self._last_overrun < 2.0
        if (busy > 0.9 or lagging) and self.shed_level < SHED_MAX:
            self.shed_level += 1
            self._shed_changed = now_w
            self.get_logger().warning(f"cannot keep up (busy {busy:.0%}); shedding visual "
                                      f"work, level {self.shed_level}")
        elif busy < 0.5 and not lagging and self.shed_level > 0 and \
                now_w - self._shed_changed > 5.0:
            self.shed_level -= 1
            self._shed_changed = now_w

    # ------------------------------------------------------------------ diagnostics
    def _alarm_statuses(self) -> list[Status]:
        return [check_status(r, self.get_name(), self.hardware_id) for r in self.results]

    def _input_statuses(self) -> list[Status]:
        level, message, kv = self.inputs.status(self.now())
        return [self.updater.status("inputs", level, message, kv)]

    def real_time_factor(self) -> float:
        """Model seconds per clock second over the last few seconds (1.0 = keeping up)."""
        if len(self._rtf_hist) < 2:
            return math.nan
        (t0, e0, _), (t1, e1, _) = self._rtf_hist[0], self._rtf_hist[-1]
        return (e1 - e0) / (t1 - t0) if t1 > t0 else math.nan

    def compute_speed(self) -> float:
        """Model seconds per second of step compute time (headroom over real time)."""
        return self._elapsed / self._compute if self._compute > 0 else math.nan

    def _solver_statuses(self) -> list[Status]:
        now = self.now()
        hold = float(self.get_parameter("solver.error_hold").value)
        lag = (now - self._clock_ref - self._elapsed) if self._clock_ref is not None else 0.0
        kv = [("model_time_s", fmt(self.twin.time)), ("steps", str(self.steps)),
              ("time_step_s", fmt(self.dt)),
              ("real_time_factor", fmt(self.real_time_factor())),
              ("compute_speed", fmt(self.compute_speed())),
              ("step_latency_p50_ms", fmt(1e3 * self.step_latency.percentile(50))),
              ("step_latency_p99_ms", fmt(1e3 * self.step_latency.percentile(99))),
              ("publish_latency_p50_ms", fmt(1e3 * self.publish_latency.percentile(50))),
              ("publish_latency_p99_ms", fmt(1e3 * self.publish_latency.percentile(99))),
              ("busy_fraction", fmt(self._busy_fraction())),
              ("lag_s", fmt(lag)), ("overruns", str(self.overruns)),
              ("dropped_model_time_s", fmt(self.dropped_time)),
              ("shed_level", str(self.shed_level)),
              ("failures", str(self._failures)), ("sink_errors", str(self._sink_errors)),
              ("riser_top_tension_N", fmt(self.twin.riser_top_tension)),
              ("drillstring_top_tension_N", fmt(self.twin.drillstring_top_tension))]
        if self.last_info is not None:
            kv += [("newton_iterations", str(self.last_info.iterations)),
                   ("residual", fmt(self.last_info.residual))]
        if self._last_failure is not None:
            kv.append(("last_failure", self._last_failure[1]))
        if self._last_failure is not None and now - self._last_failure[0] <= hold:
            level, msg = ERROR, f"model step failed, state restored: {self._last_failure[1]}"
        elif self.shed_level > 0:
            level, msg = WARN, (f"cannot keep up: shedding visual work (level "
                                f"{self.shed_level})")
        elif self._last_overrun is not None and now - self._last_overrun <= 10.0:
            level, msg = WARN, f"behind real time ({self.overruns} overruns)"
        else:
            level, msg = OK, (f"real time, model t = {self.twin.time:.1f} s, step p99 "
                              f"{1e3 * self.step_latency.percentile(99):.1f} ms")
        return [self.updater.status("solver", level, msg, kv)]

    def _recording_statuses(self) -> list[Status]:
        """``recording``: health of every sink that reports ``stats()`` (e.g. the MCAP logger).

        WARN while messages are being dropped (the disk cannot keep up) or a write failed;
        the physics never waits for a recorder.
        """
        out = []
        for sink in self.sinks:
            stats_fn = getattr(sink, "stats", None)
            if stats_fn is None:
                continue
            try:
                st = dict(stats_fn())
            except Exception as exc:  # noqa: BLE001 - a recorder must not take the node down
                st = {"error": repr(exc)}
            dropped = int(st.get("dropped", 0) or 0)
            errors = int(st.get("errors", 0) or 0)
            prev = self._recorder_dropped.get(id(sink), 0)
            self._recorder_dropped[id(sink)] = dropped
            kv = [(str(k), str(v)) for k, v in st.items()]
            name = type(sink).__name__
            if errors or "error" in st:
                level, msg = ERROR, f"{name}: write errors ({st.get('last_error', st)})"
            elif dropped > prev:
                level, msg = WARN, (f"{name}: dropping messages, the disk cannot keep up "
                                    f"({dropped} dropped so far)")
            else:
                level, msg = OK, f"{name}: {st.get('written', '?')} messages written"
            out.append(self.updater.status("recording", level, msg, kv))
        return out

    # ------------------------------------------------------------------ parameters
    def _on_set_parameters(self, changed: list[Parameter]) -> SetParametersResult:
        values = self._values()
        for p in changed:
            values[p.name] = p.value
            if isinstance(p.value, float) and not math.isfinite(p.value):
                return SetParametersResult(successful=False,
                                           reason=f"{p.name}: must be a finite number")
        reason = prm.validate(values)
        return SetParametersResult(successful=reason is None, reason=reason or "")

    def _after_set_parameters(self, changed: list[Parameter]) -> None:
        names = {p.name for p in changed}
        values = self._values()
        if any(n.startswith("operating.") for n in names):
            self._apply_operating(values)
        if any(n.startswith("alarms.") for n in names):
            self.limits = prm.limits_from(values)
            self.monitor.set_limits(self.limits)
        if any(n.startswith("inputs.") for n in names):
            for n, t in prm.timeouts_from(values).items():
                self.inputs.set_timeout(n, t)
            self.inputs.bounds = prm.bounds_from(values, self.case.water_depth)
            self.inputs.reject_hold = float(values["inputs.reject_hold"])
        if "hardware_id" in names:
            self.hardware_id = str(values["hardware_id"])
            self.updater.hardware_id = self.hardware_id
        if "diagnostics_period" in names:
            self.updater.period = float(values["diagnostics_period"])
        if "max_catchup_steps" in names:
            self.max_catchup = int(values["max_catchup_steps"])
        if "time_step" in names:
            self.dt = float(values["time_step"]) or self.case.time.step
            self.destroy_timer(self._step_timer)
            self._step_timer = self.create_timer(self.dt, self._on_step_timer)
        if "publish_rate" in names:
            self.destroy_timer(self._publish_timer)
            self._publish_timer = self.create_timer(1.0 / float(values["publish_rate"]),
                                                    self._on_publish_timer)

    def _apply_operating(self, values: dict[str, Any], initial: bool = False) -> None:
        want = {"riser_top_tension_ratio": float(values["operating.riser_top_tension_ratio"]),
                "drillstring_top_tension_ratio":
                    float(values["operating.drillstring_top_tension_ratio"]),
                "weight_on_bit": float(values["operating.weight_on_bit"])}
        if initial and want == {"riser_top_tension_ratio": self.case.riser.top_tension_ratio,
                                "drillstring_top_tension_ratio":
                                    self.case.drillstring.top_tension_ratio,
                                "weight_on_bit": self.case.drillstring.weight_on_bit}:
            return
        try:
            self.twin.set_operating(**want)
        except Exception as exc:  # noqa: BLE001 - keep running on the previous setting
            self._note_failure(f"set_operating({want}) failed: {exc}")
            self.get_logger().error(f"operating change failed: {exc}")
            return
        self.snapshot = self.twin.snapshot()
        self.get_logger().info(
            f"operating: riser top tension {self.twin.riser_top_tension / 1e3:.0f} kN, "
            f"drillstring {self.twin.drillstring_top_tension / 1e3:.0f} kN, WOB "
            f"{want['weight_on_bit'] / 1e3:.0f} kN")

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
        """Close the sinks, then destroy the node."""
        self.close_sinks()
        super().destroy_node()

    def summary(self) -> dict[str, Any]:
        """Final figures: alarm levels, real-time performance, counters (for the CLI)."""
        statuses = self.updater.collect()
        return {
            "model_time_s": self.twin.time, "steps": self.steps,
            "real_time_factor": self.real_time_factor(), "compute_speed": self.compute_speed(),
            "step_latency_p50_ms": 1e3 * self.step_latency.percentile(50),
            "step_latency_p99_ms": 1e3 * self.step_latency.percentile(99),
            "publish_latency_p50_ms": 1e3 * self.publish_latency.percentile(50),
            "publish_latency_p99_ms": 1e3 * self.publish_latency.percentile(99),
            "overruns": self.overruns, "failures": self._failures,
            "inputs_accepted": {n: s.accepted for n, s in self.inputs.slots.items()},
            "inputs_rejected": {n: s.rejected for n, s in self.inputs.slots.items()},
            "diagnostics": {s.name: {"level": s.level, "message": s.message}
                            for s in statuses},
        }


def spin(node: Node, duration: float | None = None,
         extra_nodes: Iterable[Node] = ()) -> None:
    """Spin ``node`` (and ``extra_nodes``) until shutdown or ``duration`` wall seconds."""
    from rclpy.executors import SingleThreadedExecutor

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
    from rclpy.executors import ExternalShutdownException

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
