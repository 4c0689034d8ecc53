"""The node's health statuses ``solver`` and ``inputs`` from the engine runner (no ROS imports).

``solver`` levels, first match wins (``hold`` = parameter ``solver.error_hold``):

* ERROR when the engine thread has stopped;
* ERROR "resynchronised after ..." within ``hold`` of a resync for failed steps in a row or
  an absurd state;
* ERROR "model step failed, state restored: ..." within ``hold`` of a failed step;
* ERROR "behind real time by X s" when the lag exceeds ``solver.lag_error``;
* WARN "skipped ahead ..." within ``hold`` of a skip-ahead (lag beyond ``solver.resync_lag``);
* WARN "behind real time by X s" when the lag exceeds ``solver.lag_warn``;
* OK otherwise.

``inputs`` is :meth:`~.inputs.InputSet.status` raised to WARN for ``inputs.reject_hold``
seconds after a position-reference jump.
"""

from __future__ import annotations

import math
from typing import Any

from ..assessments.limits import ERROR, OK, WARN
from .diagnostics import Status, Updater, fmt
from .runner import EngineRunner


def solver_status(runner: EngineRunner, updater: Updater, now: float, hold: float,
                  extra: list[tuple[str, str]] = ()) -> Status:
    """The ``solver`` status at node time ``now`` [s]."""
    c = runner.counters
    s = runner.settings
    latest = runner.latest
    lag = runner.lag(now)
    twin = runner.twin
    kv = [("model_time_s", fmt(latest.snapshot.t)), ("stamp_s", fmt(latest.stamp_ns * 1e-9)),
          ("lag_s", fmt(lag)), ("lag_warn_s", fmt(s.lag_warn)),
          ("lag_error_s", fmt(s.lag_error)), ("resync_lag_s", fmt(s.resync_lag)),
          ("steps", str(c.steps)), ("time_step_s", fmt(s.dt)),
          ("real_time_factor", fmt(runner.real_time_factor())),
          ("compute_speed", fmt(runner.compute_speed())),
          ("step_latency_p50_ms", fmt(1e3 * runner.step_latency.percentile(50))),
          ("step_latency_p99_ms", fmt(1e3 * runner.step_latency.percentile(99))),
          ("overruns", str(c.overruns)), ("dropped_model_time_s", fmt(c.dropped_time)),
          ("failures", str(c.failures)),
          ("consecutive_failures", str(c.consecutive_failures)),
          *((f"resyncs.{k}", str(v)) for k, v in c.resyncs.items()),
          ("resyncs_total", str(sum(c.resyncs.values()))),
          ("riser_top_tension_N", fmt(latest.riser_top_tension)),
          ("drillstring_top_tension_N", fmt(latest.drillstring_top_tension)),
          ("engine_thread", "running" if runner.running else "stopped"), *extra]
    if latest.info is not None:
        kv += [("newton_iterations", str(latest.info.iterations)),
               ("residual", fmt(latest.info.residual)),
               ("substeps", str(getattr(twin, "last_substeps", 1)))]
    if c.last_failure is not None:
        kv.append(("last_failure", c.last_failure[1]))
    r = c.last_resync
    if r is not None:
        kv.append(("last_resync", f"{r.kind}: {r.message}"))
    recent = (lambda t: now - t <= hold)  # noqa: E731
    if runner.started and not runner.running:
        level, msg = ERROR, "the engine thread is not running: the state is frozen"
    elif r is not None and r.kind in ("failures", "absurd") and recent(r.time):
        level, msg = ERROR, f"resynchronised after {r.message}"
        if not r.ok:
            msg = f"resync failed after {r.message}"
    elif c.last_failure is not None and recent(c.last_failure[0]):
        level, msg = ERROR, f"model step failed, state restored: {c.last_failure[1]}"
    elif lag > s.lag_error:
        level, msg = ERROR, (f"behind real time by {lag:.1f} s (ERROR above {s.lag_error:g} s; "
                             f"skips ahead above {s.resync_lag:g} s)")
    elif r is not None and r.kind == "lag" and recent(r.time):
        level, msg = WARN, f"resynchronised after {r.message}; behind by {lag:.1f} s"
    elif lag > s.lag_warn:
        level, msg = WARN, f"behind real time by {lag:.1f} s"
    else:
        p99 = runner.step_latency.percentile(99)
        level, msg = OK, (f"real time, model t = {latest.snapshot.t:.1f} s, lag {lag:.2f} s, "
                          f"step p99 {1e3 * p99:.1f} ms" if math.isfinite(p99) else
                          f"real time, model t = {latest.snapshot.t:.1f} s")
    return updater.status("solver", level, msg, kv)


def input_status(runner: EngineRunner, updater: Updater, now: float) -> Status:
    """The ``inputs`` status at node time ``now`` [s] (with position-reference jumps)."""
    with runner.inputs_lock:
        level, message, kv = runner.inputs.status(now)
        hold = runner.inputs.reject_hold
    c = runner.counters
    kv = [*kv, ("vessel_offset.jumps", str(c.jumps)),
          ("vessel_offset.max_speed_m_s", fmt(runner.twin.case.vessel.max_speed)),
          ("vessel_offset.jump_margin_m", fmt(runner.settings.jump_margin))]
    if c.last_jump is not None:
        kv.append(("vessel_offset.last_jump", c.last_jump[1]))
        if now - c.last_jump[0] <= hold:
            level = max(level, WARN)
            message = (f"{message}; vessel/offset {c.last_jump[1]}: twin resynchronised "
                       f"({c.jumps} jumps so far)")
    return updater.status("inputs", level, message, kv)


def summary_counters(runner: EngineRunner) -> dict[str, Any]:
    """Engine counters for the node's summary."""
    c = runner.counters
    return {"failures": c.failures, "overruns": c.overruns, "jumps": c.jumps,
            "resyncs": dict(c.resyncs), "dropped_model_time_s": c.dropped_time}



def recording_statuses(sinks: list[Any], updater: Updater, seen_dropped: dict[int, int]
                       ) -> list[Status]:
    """``recording``: health of every sink that reports ``stats()`` (e.g. the MCAP logger).

    WARN while messages are being dropped (the disk cannot keep up) or a write failed; the
    physics never waits for a recorder. ``seen_dropped`` keeps the drop count per sink
    between calls.
    """
    out = []
    for sink in sinks:
        stats_fn = getattr(sink, "stats", None)
        if stats_fn is None:
            continue
        try:
            st = dict(stats_fn())
        except Exception as exc:  # noqa: BLE001 - a recorder must not take the node down
            st = {"error": repr(exc)}
        dropped = int(st.get("dropped", 0) or 0)
        errors = int(st.get("errors", 0) or 0)
        prev = seen_dropped.get(id(sink), 0)
        seen_dropped[id(sink)] = dropped
        kv = [(str(k), str(v)) for k, v in st.items()]
        name = type(sink).__name__
        if errors or "error" in st:
            level, msg = ERROR, f"{name}: write errors ({st.get('last_error', st)})"
        elif dropped > prev:
            level, msg = WARN, (f"{name}: dropping messages, the disk cannot keep up "
                                f"({dropped} dropped so far)")
        else:
            level, msg = OK, f"{name}: {st.get('written', '?')} messages written"
        out.append(updater.status("recording", level, msg, kv))
    return out
