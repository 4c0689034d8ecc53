"""Drive the twin through a recording's inputs and write the node's outputs, offline.

    rec = load_recording("rig.mcap")            # any ros2-profile MCAP with the input topics
    result = replay(rec, case, "out.mcap", ReplaySettings(rate=0.0))

The inputs read, the timing and the outputs written are described in the package docstring
(:mod:`drillriser_ros.replay`).
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..case.schema import Case
from ..engine.twin import Twin
from ..interface import INPUTS, MEASURED_INPUTS, RIG_INPUTS, SENSOR_QOS, input_name
from ..io.mcap import read as mcap_read
from ..monitors.inputs import OPERATING_INPUTS, InputSet
from ..monitors.operating import OperatingFollower, operating_status
from .engine import EngineJob, input_applier, local_engine, process_engine
from .recording import InputEvent, Recording

#: Every input topic the node subscribes, by input name (the twin's and the rig's).
ALL_INPUTS = {**INPUTS, **RIG_INPUTS, **MEASURED_INPUTS}

#: Default output rate [Hz] (the node's ``publish_rate`` default).
DEFAULT_PUBLISH_RATE = 10.0
#: Shortest replay [steps] that gets its own engine process by default (starting one costs
#: about a second: the imports and the compiled kernels loaded from the cache).
ENGINE_PROCESS_MIN_STEPS = 3000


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
    #: Step the twin in a second process while this one checks and writes: True, False, or
    #: None (automatic: with two or more cores, for replays of at least
    #: :data:`ENGINE_PROCESS_MIN_STEPS` steps and not paced). The output bytes are the same.
    engine_process: bool | None = None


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
    #: CPU time of the replaying thread [s] (on a shared machine, the figure an idle core
    #: would give as wall time).
    cpu_time: float = 0.0
    #: CPU time building the twin (static start) and in ``Twin.step`` (and restoring a failed
    #: step) [s]: the engine.
    engine_time: float = 0.0
    #: CPU time in ``Twin.snapshot`` and the safety monitor [s]: the model's post-processing.
    post_time: float = 0.0
    #: The twin stepped in a second process (``engine_time`` is then that process's CPU time,
    #: snapshots included, and ``cpu_time`` the sum of both processes').
    engine_process: bool = False

    @property
    def speedup(self) -> float:
        """Model seconds per wall-clock second [-]."""
        return self.model_time / self.wall_time if self.wall_time > 0 else math.inf

    @property
    def output_time(self) -> float:
        """CPU time of everything else [s]: inputs, messages, CDR encoding, MCAP writing."""
        return max(self.cpu_time - self.engine_time - self.post_time, 0.0)

    def breakdown(self) -> str:
        """One line: where the CPU time went (engine / post-processing / output path), with
        each part's share and the speed-up that part alone would give on an idle core."""
        def share(x: float) -> str:
            pct = 100.0 * x / self.cpu_time if self.cpu_time > 0 else 0.0
            alone = f"{self.model_time / x:.0f}x" if x > 0 else "n/a"
            return f"{x:.1f} s ({pct:.0f} %, {alone})"
        where = " (its own process, snapshots included)" if self.engine_process else ""
        return (f"engine{where} {share(self.engine_time)}, snapshot + safety monitor "
                f"{share(self.post_time)}, output path {share(self.output_time)}")


def replay(rec: Recording, case: Case, out: str | Path, settings: ReplaySettings | None = None,
           progress: Callable[[int, int], None] | None = None,
           sleep: Callable[[float], None] = time.sleep) -> ReplayResult:
    """Drive a :class:`~drillriser_ros.engine.twin.Twin` of ``case`` through ``rec``'s inputs
    and write the node's outputs (and the inputs) to ``out``.

    ``progress(done_steps, total_steps)`` is called after every step.
    """
    # lazy: a spawned engine process imports this package, and the parts only this
    # process needs would add about 0.2 s (12 %) to its start, which the replay waits for
    from ..assessments.limits import ERROR, OK
    from ..io.case_file import dump_case
    from ..io.mcap.log import McapLogger, twin_topics
    from ..monitors import params as prm
    from ..monitors.diagnostics import check_status, fmt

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

    input_args = (prm.bounds_for(params, case), prm.timeouts_from(params),
                  float(params["inputs.reject_hold"]))
    inputs = InputSet(*input_args)
    events = [e for e in _merged(_merged(rec.events, rec.rig_events), rec.measured_events)
              if e.t <= span + 1e-9]
    # the drilling values as the node applies them (no follower: no drilling input, the
    # case's operating point, as before)
    follower_args = None
    if any(e.name in RIG_INPUTS for e in events):
        follower_args = (prm.operating_request(prm.operating_defaults(case)),
                         *prm.follower_settings(params).values())
    # the step at which each event is applied: first boundary k dt >= t
    apply_at = [max(int(math.ceil(e.t / dt - 1e-9)), 0) for e in events]

    use_process = settings.engine_process
    if use_process is None:
        use_process = (settings.rate <= 0 and total >= ENGINE_PROCESS_MIN_STEPS
                       and (os.cpu_count() or 1) >= 2)
    ev = [(e.name, e.value, e.t) for e in events]
    times = {"engine": 0.0}
    clock = time.thread_time  # CPU time of this thread: the parts add up on a loaded machine
    wall0 = time.perf_counter()
    cpu0 = clock()
    steps: Any = None
    if use_process:
        # started first, so its start (a second or so: imports, kernels, the static start)
        # overlaps this process's set-up; this process's twin only follows the inputs (for
        # the input statuses, the watch circle and VIV)
        steps = process_engine(EngineJob(case, ev, apply_at, total,
                                         settings.start_from_recording, input_args,
                                         follower_args), times)
    try:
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
                logger.add_topic(e.raw.topic, ALL_INPUTS[e.name].type_name,
                                 _parse_first(rec.qos.get(e.raw.topic, "")))

        # lazy, imported while the engine process starts: see the imports above; the
        # outputs (message packages, compiled passes) and hooks (fatigue, VIV and watch-circle
        # monitors) alone would add about 0.35 s
        from ..monitors.safety import SafetyMonitor
        from .outputs import Outputs

        t_twin = clock()
        twin = Twin(case)

        def log_input(j: int) -> None:
            raw = events[j].raw
            logger.log(raw.topic, raw.data, raw.log_time, publish_time=raw.publish_time)

        follower = None if follower_args is None else OperatingFollower(*follower_args)
        apply = input_applier(inputs, twin, ev, apply_at, log_input, follower)
        i = 0
        if settings.start_from_recording:
            i = apply(0, 0.0, 0)
            if not use_process:  # the engine process makes its own static start
                twin.reset(case.time.start_from_static)
        times["engine"] += clock() - t_twin  # building the twin and its static start: engine
        if not use_process:
            steps = local_engine(twin, dt, total, clock, times)
        monitor = SafetyMonitor(case, prm.limits_from(params), twin.structure.tributary)
        outputs = Outputs(logger, case, settings, params, hardware_id, node_name)
        updater = outputs.updater
        from .hooks import (  # lazy: see Outputs above
            ReplayAssimilation,
            ReplayHook,
            ReplayWatchCircle,
        )

        fatigue = ReplayHook(case, twin, logger)
        circle = ReplayWatchCircle(case, outputs.limits, params)
        failures = 0
        last_failure = ""
        post_time = 0.0
        st = twin.structure
        w = ei = None
        if st.drillstring is not None and st.drillstring_tension is not None:
            w = st.drillstring_tension.weight
            ei = st.drillstring.bending_stiffness

        light_statuses: dict[tuple[str, int], Any] = {}

        def light_status(check: str, level: int) -> Any:
            """A status with its name and level only (what decides whether /diagnostics is
            due), shared between publications."""
            st = light_statuses.get((check, level))
            if st is None:
                st = light_statuses[(check, level)] = updater.status(check, level, "")
            return st

        # the node's `operating` status: the parameters' ratios until a drilling input is
        # applied, then the twin's; wellhead_tension_status is memoised on its arguments
        op_params = {**prm.operating_defaults(case),
                     **{k: v for k, v in params.items() if k.startswith("operating.")}}
        base_ratios = tuple(float(op_params[f"operating.{n}"]) for n in
                            ("riser_top_tension_ratio", "drillstring_top_tension_ratio",
                             "weight_on_bit"))
        operating_memo: dict[tuple, tuple] = {}
        assimilation = ReplayAssimilation(case, params, inputs, {
            "riser_top_tension_ratio": base_ratios[0],
            "drillstring_top_tension_ratio": base_ratios[1], "weight_on_bit": base_ratios[2]})

        def operating(now: float) -> tuple:
            applied = follower.applied if follower is not None else None
            if applied is None:
                ratios = base_ratios
                wob = base_ratios[2] if follower is None else follower.base["weight_on_bit"]
            else:
                ratios = (twin.riser_top_tension_ratio, twin.drillstring_top_tension_ratio,
                          float(applied["weight_on_bit"]))
                wob = applied["weight_on_bit"]
            values = {"hook_load": twin.drillstring_top_tension, "weight_on_bit": wob,
                      "rotary_speed": twin.case.drillstring.rpm,
                      "mud_density": twin.case.fluids.mud_density,
                      "tensioner_load": twin.riser_top_tension}
            sources = {n: inputs.source(n, now) for n in OPERATING_INPUTS}
            key = (ratios, tuple(values.values()), tuple(sources.values()))
            got = operating_memo.get(key)
            if got is None:
                if len(operating_memo) > 64:  # bounded: a drilling feed changes often
                    operating_memo.clear()
                got = operating_memo[key] = operating_status(case, ratios, values, sources)
            return got

        def levels(snap: Any, now: float) -> tuple[list, Callable[[], list]]:
            """Evaluate the checks (every publication: the alarm hysteresis depends on it);
            return each status's name and level, and a function building the full statuses
            (key/values as text) for when /diagnostics is due."""
            # the heave taken with the inputs at the last step boundary, as the node's engine
            results = monitor.evaluate(snap, twin.riser_top_tension, w, ei,
                                       heave=inputs.heave)
            level = inputs.level(now)
            failed = last_failure
            solver = ERROR if failed else OK
            light = [light_status(r.name, r.level) for r in results]
            op_level, op_message, op_kv = operating(now)
            light += [light_status("inputs", level), light_status("solver", solver),
                      light_status("operating", op_level)]
            # fatigue and viv: cached, full statuses; watch_circle and tension_advice: levels
            # only here, the text when /diagnostics is due
            extra = fatigue.statuses(updater)
            measured = assimilation.statuses(updater.status, now)
            light += extra + circle.levels(updater.status, now) + measured
            model_t, n_steps, it = step.t, k, step

            def full() -> list:
                out = [check_status(r, node_name, hardware_id) for r in results]
                out.append(updater.status("inputs", *inputs.status(now)))
                skv = [("model_time_s", fmt(model_t)), ("steps", str(n_steps)),
                       ("time_step_s", fmt(dt)), ("failures", str(failures)),
                       ("replay_of", rec.path.name),
                       ("riser_top_tension_N", fmt(twin.riser_top_tension)),
                       ("drillstring_top_tension_N", fmt(twin.drillstring_top_tension))]
                if it.iterations is not None:
                    skv += [("newton_iterations", str(it.iterations)),
                            ("residual", fmt(it.residual))]
                if failed:
                    skv.append(("last_failure", failed))
                msg = f"model step failed: {failed}" if failed else \
                    f"replay, model t = {model_t:.1f} s"
                out.append(updater.status("solver", solver, msg, skv))
                out.append(updater.status("operating", op_level, op_message, op_kv))
                out += extra + circle.details(updater.status, now) + measured
                return out
            return light, full

        k = 0
        try:
            step = next(steps)
            snap = step.snap
            circle.tick(0.0, twin, snap, logger, rec.t0_ns)
            assimilation.tick(0.0, twin, snap, logger, rec.t0_ns)
            outputs.publish(snap, rec.t0_ns, *levels(snap, 0.0), 0.0)
            for k in range(1, total + 1):
                now = (k - 1) * dt
                i = apply(k - 1, now, i)
                step = next(steps)
                t1 = clock()
                if step.failure:
                    failures += 1
                last_failure = step.failure
                snap = step.snap
                monitor.observe(snap, dt, step.slip)
                fatigue.observe(snap, dt)
                t2 = clock()
                post_time += t2 - t1
                if k % every == 0:
                    t_model = k * dt
                    stamp = rec.t0_ns + int(round(t_model * 1e9))
                    circle.tick(t_model, twin, snap, logger, stamp)
                    assimilation.tick(t_model, twin, snap, logger, stamp)
                    light, full = levels(snap, t_model)
                    post_time += clock() - t2
                    outputs.publish(snap, stamp, light, full, t_model)
                    fatigue.publish(stamp, t_model)  # riser/fatigue
                if progress is not None:
                    progress(k, total)
                if settings.rate > 0:
                    ahead = k * dt / settings.rate - (time.perf_counter() - wall0)
                    if ahead > 0:
                        sleep(ahead)
            for _ in steps:  # the engine process's closing message (its CPU time)
                pass
            apply(total + 1, total * dt, i)  # inputs after the last step boundary
        finally:
            steps.close()  # an engine process still running is stopped
            logger.close()
        wall = time.perf_counter() - wall0
        # CPU of this thread, and of the engine process when there is one
        cpu = clock() - cpu0 + (times["engine"] if use_process else 0.0)
        engine_time = times["engine"]
        post_time += times.get("snapshot", 0.0)
        written = logger.counts()
        rejected = sum(s.rejected for s in inputs.slots.values())
        accepted = sum(s.accepted for s in inputs.slots.values())
        return ReplayResult(Path(out), total, total * dt, wall, written, accepted, rejected,
                            failures, rec.loss_report, rec.ignored, cpu, engine_time, post_time,
                            bool(use_process))
    except BaseException:
        if steps is not None:
            steps.close()  # e.g. the output cannot be opened: stop the engine process
        raise


def _merged(a: list[InputEvent], b: list[InputEvent]) -> list[InputEvent]:
    """Two log-time-ordered event lists as one (``a``'s first at equal log times)."""
    if not b:
        return list(a)
    return sorted([*a, *b], key=lambda e: e.raw.log_time)  # stable: a before b


def _parse_first(text: str) -> Any:
    from ..io.mcap.qos import parse_qos_yaml  # lazy: see replay() (the engine process)

    try:
        profiles = parse_qos_yaml(text)
    except Exception:  # noqa: BLE001 - a foreign writer's odd QoS text: use sensor QoS
        profiles = []
    return profiles[0] if profiles else dict(SENSOR_QOS)


def payloads(path: str | Path, topics: Iterable[str] | None = None
             ) -> list[tuple[str, int, bytes]]:
    """(topic, log time [ns], payload) of every message of ``path`` in file order (for
    comparing two replays)."""
    s = mcap_read.scan(path, topics=topics)
    return [(m.topic, m.log_time, m.data) for m in s.messages]
