"""The Rerun sink wired into the commands: ``simulate --rerun`` (:class:`SimulateHook`), the
live node's output sink (:class:`NodeRerunSink`) and a one-shot ``.rrd`` writer
(:func:`write_rrd`).
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .frame import FrameLogger, extras_from_twin
from .spec import APP_ID, RerunSettings, SinkSpec, require_rerun
from .transport import RerunSink
from .watch_circle import log_to_sink

if TYPE_CHECKING:  # pragma: no cover - typing only
    from ...case.schema import Case
    from ...engine.analysis import SimulationResult
    from ...engine.postpro import Snapshot
    from ...engine.twin import Twin


# ---------------------------------------------------------------- integration helpers
class SimulateHook:
    """Per-step hook of ``drillriser simulate --rerun FILE.rrd``: ``hook(done, total)``.

    Logs ``twin`` every ``every_s`` of model time (default: 8 frames per wave period)
    with its live current and wave; ``close()`` finishes the file.
    """

    def __init__(self, spec: SinkSpec | str | os.PathLike[str], twin: Twin,
                 every_s: float | None = None) -> None:
        case = twin.case
        if every_s is None:
            every_s = max(case.time.step, case.environment.wave.period / 8.0)
        parsed = SinkSpec.parse(spec)
        self.twin = twin
        self.sink = RerunSink(parsed, case, RerunSettings.for_spec(parsed, every_s=every_s))
        self._wall0 = time.perf_counter()
        self._t0 = twin.time
        #: Wall clock spent in the per-step calls (snapshot, enqueue) [s].
        self.call_s = 0.0
        #: Wall clock :meth:`close` waited for the queued frames to be written [s].
        self.close_s = 0.0

    def __call__(self, done: int, total: int) -> None:
        start = time.perf_counter()
        tw = self.twin
        if self.sink.wants(tw.time):
            wall = start - self._wall0
            rtf = (tw.time - self._t0) / wall if wall > 0 else None
            self.sink.submit(tw.snapshot(), extras_from_twin(tw, rtf))
        self.call_s += time.perf_counter() - start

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

    def on_inputs(self, topic: str, msg: Any, stamp_ns: int) -> None:
        """Inputs are drawn through their effect on the twin (current, wave, offset)."""

    def on_outputs(self, topic: str, msg: Any, stamp_ns: int) -> None:
        """Submit a frame per JointState, text-log entries per DiagnosticArray."""
        kind = type(msg).__name__
        node = self.node
        if kind == "JointState":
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
