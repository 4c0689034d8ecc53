"""The Rerun sink wired into the commands: ``simulate --rerun`` (:class:`SimulateHook`), the
live node's output sink (:class:`NodeRerunSink`) and a one-shot ``.rrd`` writer
(:func:`write_rrd`).
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ...assessments import operability as op
from ...assessments.current_estimate import ANGLE_NAMES
from ...assessments.limits import Limits
from ...engine.twin import Twin
from . import measured
from .frame import FrameLogger, extras_from_twin
from .spec import APP_ID, RerunSettings, SinkSpec, require_rerun
from .transport import RerunSink
from .watch_circle import log_to_sink, log_vessel, log_watch_circle

if TYPE_CHECKING:  # pragma: no cover - typing only
    from ...assessments.operability import WatchCircle
    from ...case.schema import Case
    from ...engine.analysis import SimulationResult
    from ...engine.postpro import Snapshot

logger = logging.getLogger(__name__)


def _circle_or_none(case: Case, limits: Limits) -> WatchCircle | None:
    """The case's watch circle as ``drillriser watch-circle`` computes it (default settings,
    its coarse mesh), or None when the engine fails on it (the recording goes on)."""
    settings = op.Operability()
    try:
        return op.watch_circle(Twin(op.circle_case(case, settings)), limits, settings)
    except Exception:  # noqa: BLE001 - an offline drawing aid: never fatal
        return None


# ---------------------------------------------------------------- integration helpers
class SimulateHook:
    """Per-step hook of ``drillriser simulate --rerun FILE.rrd``: ``hook(done, total)``.

    Logs ``twin`` every ``every_s`` of model time (default: 8 frames per wave period)
    with its live current and wave; ``close()`` finishes the file. With ``alarms`` (a
    callable ``alarms(twin, snap, dt)`` returning ``(severity, text)`` lines, such as
    :class:`drillriser_ros.monitors.safety.StepAlarms`: the node's alarm checks run on every
    step) each level change goes to ``log/alarms``, so the recording carries the alarms the
    node would raise. With ``watch_circle`` the case's watch circle at its current (the
    ``watch-circle`` command's, on its coarse mesh, with ``limits``, default
    :class:`~drillriser_ros.assessments.limits.Limits`) is drawn once at the start, and the
    vessel's offset on it with every frame.
    """

    def __init__(self, spec: SinkSpec | str | os.PathLike[str], twin: Twin,
                 every_s: float | None = None, limits: Limits | None = None,
                 watch_circle: bool = True,
                 alarms: Callable[[Twin, Snapshot, float], list[tuple[str, str]]] | None = None
                 ) -> None:

        case = twin.case
        if every_s is None:
            every_s = max(case.time.step, case.environment.wave.period / 8.0)
        parsed = SinkSpec.parse(spec)
        self.twin = twin
        self.sink = RerunSink(parsed, case, RerunSettings.for_spec(parsed, every_s=every_s))
        limits = Limits() if limits is None else limits
        self.alarms = alarms
        self._last_t = twin.time
        #: The watch circle drawn (None: not asked for, or it could not be computed).
        self.circle: op.WatchCircle | None = None
        if watch_circle:
            self.circle = _circle_or_none(case, limits)
        self._circle_logged = False
        self._wall0 = time.perf_counter()
        self._t0 = twin.time
        #: Wall clock spent in the per-step calls (snapshot, alarms, enqueue) [s].
        self.call_s = 0.0
        #: Wall clock :meth:`close` waited for the queued frames to be written [s].
        self.close_s = 0.0

    def __call__(self, done: int, total: int) -> None:
        start = time.perf_counter()
        tw = self.twin
        dt = tw.time - self._last_t
        if dt <= 0:
            return
        self._last_t = tw.time
        snap = tw.snapshot()
        if self.alarms is not None:
            lines = self.alarms(tw, snap, dt)
            if lines:
                self.sink.post_messages(tw.time, alarms=lines)
        if self.sink.wants(tw.time):
            wall = start - self._wall0
            rtf = (tw.time - self._t0) / wall if wall > 0 else None
            self.sink.submit(snap, extras_from_twin(tw, rtf))
            self._log_circle(snap)
        self.call_s += time.perf_counter() - start

    def _log_circle(self, snap: Snapshot) -> None:
        circle = self.circle
        if circle is None:
            return
        rec, L = self.sink.rec, float(self.twin.case.water_depth)
        offset = (float(snap.vessel_offset[0]), float(snap.vessel_offset[1]))
        try:
            if not self._circle_logged:
                log_watch_circle(rec, snap.t, circle, offset, L)
                self._circle_logged = True
            else:
                r_max = float(max(circle.drilling.max(), circle.red.max(), 1.0))
                log_vessel(rec, snap.t, offset, L, r_max)
        except Exception as exc:  # noqa: BLE001 - visualisation is never fatal
            self.circle = None
            self.sink.post_messages(snap.t, notes=[("WARN", f"watch circle not drawn: "
                                                   f"{type(exc).__name__}: {exc}")])

    def close(self, timeout_s: float = 60.0) -> bool:
        """Finish the file (waits for the queued frames, at most ``timeout_s`` [s])."""
        start = time.perf_counter()
        try:
            return self.sink.close(timeout_s)
        finally:
            self.close_s += time.perf_counter() - start


class NodeRerunSink:
    """Adapter for the live node's output-sink protocol (``on_inputs``, ``on_outputs``,
    ``close``; see :class:`drillriser_ros.ros.node.Sink`).

    Every published ``JointState`` (one per publish tick) submits the node's latest
    snapshot (``node.snapshot``, already computed: nothing extra runs on the executor
    thread but an enqueue) with the twin's live current and wave and
    ``node.real_time_factor()``. Every ``DiagnosticArray`` becomes text-log entries, one per
    status whose level changed (``...: inputs`` statuses go to ``log/inputs``, the others to
    ``log/alarms``; a return to OK is logged as INFO). Messages are recognised by type name,
    so this module needs no rclpy.

        node.add_sink(NodeRerunSink(node, "serve:0.0.0.0:9876"))   # rig network
    """

    def __init__(self, node: Any, spec: SinkSpec | str | os.PathLike[str],
                 settings: RerunSettings | None = None, close_timeout_s: float = 3.0) -> None:
        self.node = node
        self.sink = RerunSink(spec, node.case, settings)
        self.close_timeout_s = float(close_timeout_s)
        self._levels: dict[str, int] = {}
        self._styled = False

    def on_inputs(self, topic: str, msg: Any, stamp_ns: int) -> None:
        """Inputs are drawn through their effect on the twin (current, wave, offset)."""

    def on_outputs(self, topic: str, msg: Any, stamp_ns: int) -> None:
        """Submit a frame per JointState, text-log entries per DiagnosticArray; the measured
        angles beside the model's per ``riser/measured/residuals``, the fitted current per
        ``sea_state/current_estimate``."""
        kind = type(msg).__name__
        node = self.node
        if topic.endswith("measured/residuals") or topic.endswith("current_estimate"):
            self._log_measured(topic, msg)
        elif kind == "JointState":
            twin = node.twin
            if not self.sink.wants(twin.time):
                return
            rtf_fn = getattr(node, "real_time_factor", None)
            rtf = float(rtf_fn()) if callable(rtf_fn) else None
            self.sink.submit(node.snapshot, extras_from_twin(twin, rtf))
        elif kind == "MarkerArray" and topic.endswith("watch_circle"):
            log_to_sink(self.sink, node.twin.time, msg)
        elif kind == "DiagnosticArray":
            alarms, notes = [], []
            for st in msg.status:
                level = st.level if isinstance(st.level, int) else int.from_bytes(
                    bytes(st.level), "little")
                name = str(st.name)
                if self._levels.get(name, 0) == level:
                    continue
                self._levels[name] = level
                text = f"{name}: {st.message}" if level else f"{name}: OK ({st.message})"
                (notes if name.endswith(": inputs") else alarms).append((level, text))
            if alarms or notes:
                self.sink.post_messages(node.twin.time, alarms, notes)

    def _log_measured(self, topic: str, msg: Any) -> None:
        """The node's latest measured sample (its assimilation window) or estimate."""
        sink, node = self.sink, self.node
        assim = getattr(node, "assimilation", None)
        if assim is None or not getattr(sink, "_connected", True) or \
                getattr(sink, "_closed", False):
            return
        try:
            if not self._styled:
                measured.log_styles(sink.rec, ANGLE_NAMES)
                self._styled = True
            if topic.endswith("measured/residuals"):
                samples = assim.residuals.samples
                if samples:
                    t, meas, mod, _ = samples[-1]
                    measured.log_measured(sink.rec, t, ANGLE_NAMES, meas, mod)
            else:
                v = msg.vector
                measured.log_estimate(sink.rec, node.twin.time, (float(v.x), float(v.y)),
                                      tuple(node.twin.inputs.current_velocity))
        except Exception as exc:  # noqa: BLE001 - visualisation is never fatal
            logger.warning("Rerun: measured angles not drawn (%s: %s)", type(exc).__name__,
                           exc)

    def close(self) -> None:
        """Close the Rerun sink (bounded by ``close_timeout_s``)."""
        self.sink.close(self.close_timeout_s)


def write_rrd(result_or_snapshots: SimulationResult | Iterable[Snapshot], path: str | Path,
              case: Case | None = None, settings: RerunSettings | None = None) -> Path:
    """Write snapshots to an .rrd file synchronously (every snapshot, in order).

    Parameters
    ----------
    result_or_snapshots
        A :class:`~drillriser_ros.engine.analysis.SimulationResult` (its ``kept`` snapshots,
        or its ``final`` one when none were kept) or an iterable of snapshots.
    path
        Output file (parents created).
    case
        The case; required with plain snapshots (a result carries its own).
    """
    rr = require_rerun()
    snaps: list[Snapshot]
    if hasattr(result_or_snapshots, "final") and hasattr(result_or_snapshots, "case"):
        res = result_or_snapshots
        case = case or res.case  # type: ignore[union-attr]
        kept = list(getattr(res, "kept", None) or [])
        snaps = kept or [res.final]  # type: ignore[union-attr]
    else:
        snaps = list(result_or_snapshots)  # type: ignore[arg-type]
    if case is None:
        raise ValueError("write_rrd needs the case when given plain snapshots")
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    spec = SinkSpec("file", path=out)
    rec = rr.RecordingStream(APP_ID)
    fl = FrameLogger(rec, case, settings or RerunSettings.for_spec(spec))
    rec.save(str(out))
    try:
        fl.log_static()
        for snap in snaps:
            fl.log_frame(snap)
        rec.flush(timeout_sec=30.0)
    finally:
        rec.disconnect()
    return out
