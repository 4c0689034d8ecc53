"""The engine runner: steps the twin on its own thread and hands finished states over.

No ROS imports: the node (:mod:`.node`) gives it a clock and a logger and reads
:attr:`EngineRunner.latest`, the most recent completed state, from its executor thread. Every
change to the twin (inputs, operating point, limits, time step, resync) happens on the
engine thread, so the twin needs no lock; the node hands work over with :meth:`call` and the
shared :class:`~.inputs.InputSet` is guarded by :attr:`EngineRunner.inputs_lock`.

Model time and the node clock
-----------------------------
Model time is kept on the node clock's timeline: the state at model time ``t`` is the state
of node-clock instant ``origin + t``, where ``origin`` is the node-clock time of the first
step (start time minus the twin's initial time) and moves on by every second of model time
that is skipped (a failed step, a skip-ahead). That instant is the stamp of every message
that carries the state, so ``lag = now - stamp`` is what a consumer sees. The engine steps
whenever a whole step is owed (``lag >= dt``) and otherwise waits.

Falling behind, jumps and absurd states (the resync policy)
------------------------------------------------------------
* ``lag > lag_warn``: WARN on ``solver`` with the lag; ``lag > lag_error``: ERROR.
* ``lag > resync_lag``: skip ahead. Replaying stale inputs to catch up would show the past
  late; instead the skipped time is dropped (counted), and the twin is resynchronised
  (:meth:`~drillriser_ros.engine.twin.Twin.resync`: the static state at the latest inputs,
  model clock kept, excitation ramped again), from which stepping resumes on time.
* The first ``vessel/offset`` sample, and a sample further from the last one than the vessel
  can move in the time between them (``case.vessel.max_speed`` x elapsed + ``jump_margin``),
  resynchronise the twin at the new offset instead of integrating a slam across the gap.
* ``failures_to_resync`` failed steps in a row, or a state that is absurd (a non-finite
  displacement or snapshot value, a flex-joint angle beyond ``max_angle``), resynchronise
  the twin at the latest inputs; ``solver`` reports ERROR "resynchronised after ...".
"""

from __future__ import annotations

import dataclasses
import math
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..assessments.limits import CheckResult, Limits
from ..engine.integrator import StepFailed, StepInfo
from ..engine.postpro import Snapshot
from ..engine.slip import twin_slip_speeds
from ..engine.twin import Twin
from .inputs import InputSet
from .safety import PendingAlarms, SafetyMonitor

#: Engine-thread poll period [s of wall time] while nothing is due (also the reaction time
#: to a /clock that advanced when no wake-up came).
POLL_S = 0.05
#: Failed steps are logged at most once per this many wall seconds (all are counted).
FAILURE_LOG_S = 5.0


class Percentiles:
    """Latency samples in a fixed ring buffer [s] (bounded memory)."""

    def __init__(self, size: int = 2000) -> None:
        self._buf = np.zeros(size)
        self._n = 0
        self._sorted: tuple[int, np.ndarray] = (0, self._buf[:0])

    def add(self, value: float) -> None:
        self._buf[self._n % self._buf.size] = value
        self._n += 1

    def values(self) -> np.ndarray:
        return self._buf[:min(self._n, self._buf.size)].copy()

    def percentile(self, q: float) -> float:
        """The q-th percentile of the samples (numpy's linear interpolation, 0 <= q <= 100)
        [s]; the samples are sorted once per new sample, however many percentiles are
        asked, and read off the sorted samples (``np.percentile`` would partition them
        again: 70 µs a call, five calls on every publication's statuses)."""
        n, v = self._sorted
        if n != self._n:
            n = self._n
            v = np.sort(self._buf[:min(n, self._buf.size)])
            self._sorted = (n, v)
        if not v.size:
            return math.nan
        if not 0.0 <= q <= 100.0:
            raise ValueError(f"percentile must be within [0, 100], got {q!r}")
        pos = (v.size - 1) * (q / 100.0)
        lo = math.floor(pos)
        hi = min(lo + 1, v.size - 1)
        a, b = float(v[lo]), float(v[hi])
        return a + (b - a) * (pos - lo)

    @property
    def count(self) -> int:
        return self._n


@dataclass(frozen=True)
class RunnerSettings:
    """Real-time policy of the engine runner (see the module docstring)."""

    #: Model time step [s].
    dt: float
    #: Lag [s] above which ``solver`` WARNs / ERRORs, and above which the twin skips ahead.
    lag_warn: float = 1.0
    lag_error: float = 5.0
    resync_lag: float = 10.0
    #: Failed steps in a row that trigger a resync.
    failures_to_resync: int = 5
    #: Flex-joint angle beyond which the state is absurd [rad].
    max_angle: float = math.radians(45.0)
    #: Position-reference jump margin on top of max_speed x elapsed [m].
    jump_margin: float = 5.0


@dataclass(frozen=True)
class Completed:
    """One completed state, ready to publish."""

    #: Sequence number (increments with every hand-over).
    seq: int
    snapshot: Snapshot
    #: Node-clock instant of the state [ns] (origin + model time): the message stamp.
    stamp_ns: int
    #: The alarm checks of this state, run when first read (:attr:`results`).
    alarms: PendingAlarms
    info: StepInfo | None
    riser_top_tension: float
    drillstring_top_tension: float

    @property
    def results(self) -> tuple[CheckResult, ...]:
        """Alarm results of this state: the checks run on the first read, by the
        publication that needs them (on its thread), so a state nobody publishes, e.g. one
        of the steps of a catch-up, costs no evaluation."""
        return self.alarms.results()


@dataclass(frozen=True)
class Resync:
    """A record of one resynchronisation."""

    #: Node-clock time [s].
    time: float
    #: ``first_sample``, ``jump``, ``lag``, ``failures`` or ``absurd``.
    kind: str
    message: str
    #: Whether the static solve succeeded.
    ok: bool = True


@dataclass
class Counters:
    """What the engine did, for diagnostics and the summary (written on the engine thread)."""

    steps: int = 0
    failures: int = 0
    consecutive_failures: int = 0
    #: Node-clock time [s] and message of the latest failed step.
    last_failure: tuple[float, str] | None = None
    #: Model time dropped by failed steps and skip-aheads [s].
    dropped_time: float = 0.0
    #: Episodes of lag above lag_warn.
    overruns: int = 0
    jumps: int = 0
    last_jump: tuple[float, str] | None = None
    resyncs: dict[str, int] = field(default_factory=lambda: dict.fromkeys(
        ("first_sample", "jump", "lag", "failures", "absurd"), 0))
    last_resync: Resync | None = None
    #: Step compute time [s] and model time stepped [s] (compute speed).
    compute: float = 0.0
    stepped: float = 0.0


class EngineRunner:
    """Steps ``twin`` on a worker thread against ``clock`` and hands over completed states.

    Parameters
    ----------
    twin, monitor, inputs
        The engine, its alarm monitor and the live input slots (guarded by
        :attr:`inputs_lock`).
    clock
        Node clock [s] (wall time or /clock; <= 0 while a simulated clock has not started).
    settings
        The real-time policy.
    logger
        An object with ``info``, ``warning`` and ``error`` methods (the node's logger).
    """

    def __init__(self, twin: Twin, monitor: SafetyMonitor, inputs: InputSet,
                 clock: Callable[[], float], settings: RunnerSettings, logger: Any) -> None:
        self.twin = twin
        self.monitor = monitor
        self.inputs = inputs
        self.inputs_lock = threading.Lock()
        self.clock = clock
        self.settings = settings
        self.log = logger
        self.counters = Counters()
        self.step_latency = Percentiles()
        self._rtf_hist: deque[tuple[float, float]] = deque(maxlen=64)
        self._commands: deque[Callable[[], None]] = deque()
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        #: Whether :meth:`start` was called (a started engine that is not running is a fault).
        self.started = False
        self._origin_ns: int | None = None
        self._last_offset: tuple[np.ndarray, float] | None = None
        self._lagging = False
        self._seq = 0
        self._last_failure_log = -math.inf
        #: Called on the engine thread after every completed step with (snapshot, dt [s])
        #: (fatigue counting); an observer's exception is logged, never raised.
        self.observers: list[Callable[[Snapshot, float], None]] = []
        #: Called on the engine thread after every successful resync (the state jumped).
        self.resync_observers: list[Callable[[], None]] = []
        #: Node-clock time [s] up to which the engine has nothing left to do (tests wait on it).
        self.idle_until = -math.inf
        #: Heave of the riser top [m] (positive up) the alarms use: :attr:`InputSet.heave
        #: <.inputs.InputSet.heave>` as taken with the latest inputs (engine thread).
        self.heave = 0.0
        self.latest: Completed = self._complete()

    # ------------------------------------------------------------------ control
    def start(self) -> None:
        """Start the engine thread (daemon: a step that never returns cannot block exit)."""
        if self._thread is None:
            self.started = True
            self._prepare_steps()
            self._thread = threading.Thread(target=self._run, name="drillriser-engine",
                                            daemon=True)
            self._thread.start()

    def _prepare_steps(self) -> None:
        """Have the twin make what its first step of the runner's step would make, so that
        step costs what every step costs (:meth:`.Twin.prepare_steps`)."""
        try:
            self.twin.prepare_steps(self.settings.dt)
        except Exception as exc:  # noqa: BLE001 - the first step makes them all the same
            self.log.warning(f"preparing the steps failed: {type(exc).__name__}: {exc}")

    def stop(self, timeout: float = 5.0) -> None:
        """Stop the engine thread (waits up to ``timeout`` s for the step in progress)."""
        self._stop.set()
        self._wake.set()
        if self._thread is not None:
            self._thread.join(timeout)
            self._thread = None

    def wake(self) -> None:
        """Have the engine look at the clock now (e.g. a /clock tick)."""
        self._wake.set()

    def call(self, fn: Callable[[], None]) -> None:
        """Run ``fn()`` on the engine thread before its next step (exceptions are logged)."""
        self._commands.append(fn)
        self._wake.set()
        if self._thread is None:  # not started (or stopped): run it here and now
            self._run_commands()

    @property
    def running(self) -> bool:
        """Whether the engine thread is alive."""
        return self._thread is not None and self._thread.is_alive()

    # ------------------------------------------------------------------ timeline
    def stamp_ns(self) -> int:
        """Node-clock instant [ns] of the twin's present state (0 before the start)."""
        if self._origin_ns is None:
            return 0
        return self._origin_ns + int(round(self.twin.time * 1e9))

    def lag(self, now: float) -> float:
        """How far the latest completed state is behind the node clock ``now`` [s]."""
        if self._origin_ns is None or not self.latest.stamp_ns:
            return 0.0
        return now - self.latest.stamp_ns * 1e-9

    def real_time_factor(self) -> float:
        """Model seconds per clock second over the last few seconds (1.0 = keeping up)."""
        if len(self._rtf_hist) < 2:
            return math.nan
        (t0, e0), (t1, e1) = self._rtf_hist[0], self._rtf_hist[-1]
        return (e1 - e0) / (t1 - t0) if t1 > t0 else math.nan

    def compute_speed(self) -> float:
        """Model seconds per second of step compute time (headroom over real time)."""
        c = self.counters
        return c.stepped / c.compute if c.compute > 0 else math.nan

    # ------------------------------------------------------------------ the thread
    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                wait = self._tick()
            except Exception as exc:  # noqa: BLE001 - the engine thread must never die
                self.log.error(f"engine thread: unexpected {type(exc).__name__}: {exc}")
                wait = POLL_S
            if wait > 0:
                self._wake.wait(wait)
                self._wake.clear()

    def _tick(self) -> float:
        """One pass: commands, inputs, at most one step. Returns how long to wait [s]."""
        self._run_commands()
        now = self.clock()
        if now <= 0.0:  # simulated clock not started
            return POLL_S
        s = self.settings
        if self._origin_ns is None:
            self._origin_ns = int(round(now * 1e9)) - int(round(self.twin.time * 1e9))
            with self.inputs_lock:
                self.inputs.started = now
            self.latest = self._complete()  # the start state, stamped on the timeline
        self._apply_inputs(now)
        lag = now - self.stamp_ns() * 1e-9
        if lag < -s.resync_lag:  # the clock jumped back: re-anchor, nothing to replay
            self._origin_ns = int(round(now * 1e9)) - int(round(self.twin.time * 1e9))
            self.log.warning(f"node clock jumped back {-lag:.1f} s; model time re-anchored")
            return 0.0
        if lag > s.lag_warn and not self._lagging:
            self._lagging = True
            self.counters.overruns += 1
            self.log.warning(f"engine behind real time by {lag:.2f} s")
        elif lag <= s.lag_warn:
            self._lagging = False
        if lag > s.resync_lag:
            self._skip_ahead(now, lag)
            return 0.0
        if lag + 1e-9 < s.dt:
            self.idle_until = now
            return min(POLL_S, s.dt - lag)
        self._step_once(now)
        return 0.0

    def _run_commands(self) -> None:
        while self._commands:
            fn = self._commands.popleft()
            try:
                fn()
            except Exception as exc:  # noqa: BLE001 - a bad request must not stop the engine
                self.log.error(f"engine request failed: {type(exc).__name__}: {exc}")

    # ------------------------------------------------------------------ inputs
    def _apply_inputs(self, now: float) -> None:
        with self.inputs_lock:
            new = self.inputs.take(now)
            received = self.inputs.slots["vessel_offset"].received
            self.heave = self.inputs.heave
        if not new:
            return
        kwargs: dict[str, Any] = {}
        names = {"vessel_offset": "vessel_offset", "wave": "wave",
                 "current": "current_velocity", "wind": "wind_velocity",
                 "current_profile": "current_profile"}
        for name, arg in names.items():
            if name in new:
                kwargs[arg] = new[name]
        try:
            self.twin.set_inputs(**kwargs)
        except ValueError as exc:  # validated already; keep running whatever happens
            self.log.error(f"model refused inputs {kwargs}: {exc}")
            return
        if "vessel_offset" in new:
            self._check_offset(np.asarray(new["vessel_offset"], float),
                               now if received is None else received, now)

    def forget_position(self) -> None:
        """Treat the next offset sample as the first (a resync at it, never a jump): for a
        change of position source. Call on the engine thread (:meth:`call`)."""
        self._last_offset = None

    def _check_offset(self, xy: np.ndarray, t_sample: float, now: float) -> None:
        """Resync on the first offset sample and on a position-reference jump."""
        last = self._last_offset
        self._last_offset = (xy.copy(), t_sample)
        if last is None:
            self._resync(now, "first_sample", f"first vessel/offset sample "
                         f"({xy[0]:.1f}, {xy[1]:.1f}) m")
            return
        dist = float(np.hypot(*(xy - last[0])))
        elapsed = max(t_sample - last[1], 0.0)
        allowed = self.twin.case.vessel.max_speed * elapsed + self.settings.jump_margin
        if dist > allowed:
            msg = (f"position-reference jump of {dist:.1f} m in {elapsed:.2f} s (the vessel "
                   f"can move {allowed:.1f} m)")
            self.counters.jumps += 1
            self.counters.last_jump = (now, msg)
            self.log.warning(f"{msg}: resynchronising the twin")
            self._resync(now, "jump", msg)

    # ------------------------------------------------------------------ stepping
    def _step_once(self, now: float) -> None:
        twin = self.twin
        dt = self.settings.dt
        saved = twin.save_state()
        t0 = time.perf_counter()
        try:
            info = twin.step(dt)
        except StepFailed as exc:  # the twin has rolled back already
            self._step_failed(now, str(exc))
            return
        except Exception as exc:  # noqa: BLE001 - the model never takes the node down
            twin.restore_state(saved)
            self._step_failed(now, f"{type(exc).__name__}: {exc}")
            return
        snap = twin.snapshot()
        absurd = self._absurd(snap)
        if absurd:  # the model clock advanced: resync from there (nothing to skip)
            self.counters.failures += 1
            self.counters.last_failure = (now, absurd)
            self.log.error(f"absurd state after a step: {absurd}")
            self._resync(now, "absurd", f"an absurd state ({absurd})")
            return
        self.counters.consecutive_failures = 0
        self.monitor.observe(snap, dt, twin_slip_speeds(twin))
        for observe in self.observers:
            try:
                observe(snap, dt)
            except Exception as exc:  # noqa: BLE001 - a monitor never stops the engine
                self.log.error(f"step observer failed: {type(exc).__name__}: {exc}")
        self.counters.steps += 1
        self.latest = self._complete(snap, info)
        # step latency: the whole per-step work (step, snapshot, windows and observers,
        # hand-over); the alarm checks run when a publication reads them
        wall = time.perf_counter() - t0
        self.step_latency.add(wall)
        self.counters.compute += wall
        self.counters.stepped += dt
        self._rtf_hist.append((now, self.counters.stepped))

    def _absurd(self, snap: Snapshot) -> str | None:
        # a sum is finite only if every term is (a NaN or an infinity carries through; a
        # finite sum that overflows is absurd too): one pass per array, no temporaries, and
        # the ufunc's reduce itself (np.sum's wrapper costs as much again)
        add = np.add.reduce
        if not math.isfinite(add(self.twin.state.u, None)):
            return "non-finite displacement"
        for name in ("riser_load", "contact_force", "upper_joint", "lower_joint"):
            if not math.isfinite(add(getattr(snap, name), None)):
                return f"non-finite {name}"
        angle = max(snap.upper_joint_angle, snap.lower_joint_angle)
        if not angle <= self.settings.max_angle:
            return (f"flex-joint angle {math.degrees(angle):.1f} deg beyond "
                    f"{math.degrees(self.settings.max_angle):g} deg")
        return None

    def _step_failed(self, now: float, message: str) -> None:
        c = self.counters
        c.failures += 1
        c.last_failure = (now, message)
        # time passes even when the model cannot: this step's worth of clock is skipped
        self._skip(self.settings.dt)
        c.consecutive_failures += 1
        wall = time.monotonic()
        if wall - self._last_failure_log >= FAILURE_LOG_S:  # a failing run must not flood
            self._last_failure_log = wall
            self.log.error(f"model step failed, state restored: {message} "
                           f"({c.failures} failed steps so far)")
        if c.consecutive_failures >= self.settings.failures_to_resync:
            n = c.consecutive_failures
            c.consecutive_failures = 0
            self._resync(now, "failures", f"{n} failed steps in a row (last: {message})")

    def _skip(self, seconds: float) -> None:
        """Drop ``seconds`` of model time: the present state now stands for a later instant."""
        assert self._origin_ns is not None
        self._origin_ns += int(round(seconds * 1e9))
        self.counters.dropped_time += seconds
        self.latest = dataclasses.replace(self.latest, stamp_ns=self.stamp_ns())

    def _skip_ahead(self, now: float, lag: float) -> None:
        dt = self.settings.dt
        skipped = math.floor(lag / dt + 1e-9) * dt
        self._skip(skipped)
        self._resync(now, "lag", f"skipping {skipped:.1f} s ahead (lag {lag:.1f} s)")

    def _resync(self, now: float, kind: str, why: str) -> None:
        """Static state at the latest inputs (clock kept); stepping resumes from it."""
        c = self.counters
        c.resyncs[kind] += 1
        try:
            self.twin.resync()
        except Exception as exc:  # noqa: BLE001 - keep the last state and keep trying
            c.last_resync = Resync(now, kind, f"{why}; static solve failed: {exc}", ok=False)
            self.log.error(f"resync after {why} failed: {exc}")
            return
        c.last_resync = Resync(now, kind, why)
        for observe in self.resync_observers:
            try:
                observe()
            except Exception as exc:  # noqa: BLE001 - a monitor never stops the engine
                self.log.error(f"resync observer failed: {type(exc).__name__}: {exc}")
        self.latest = self._complete()
        # (rclpy refuses two severities from one call site: two calls)
        if kind == "first_sample":
            self.log.info(f"resynchronised after {why}")
        else:
            self.log.warning(f"resynchronised after {why}")

    def _complete(self, snap: Snapshot | None = None, info: StepInfo | None = None
                  ) -> Completed:
        twin = self.twin
        snap = twin.snapshot() if snap is None else snap
        s = twin.structure
        w = ei = None
        if s.drillstring is not None and s.drillstring_tension is not None:
            w = s.drillstring_tension.weight
            ei = s.drillstring.bending_stiffness
        alarms = self.monitor.pending(snap, twin.riser_top_tension, w, ei, heave=self.heave)
        self._seq += 1
        return Completed(self._seq, snap, self.stamp_ns(), alarms, info,
                         twin.riser_top_tension, twin.drillstring_top_tension)

    # ------------------------------------------------------------------ requests
    def set_operating(self, want: dict[str, float]) -> None:
        """Change the operating point (on the engine thread; the state is kept)."""
        def apply() -> None:
            try:
                self.twin.set_operating(**want)
            except Exception as exc:  # noqa: BLE001 - keep running on the previous setting
                self.counters.failures += 1
                self.counters.last_failure = (self.clock(), f"set_operating({want}) failed: "
                                                            f"{exc}")
                self.log.error(f"operating change failed: {exc}")
                return
            self._prepare_steps()  # the structure was rebuilt
            self.latest = self._complete()
            self.log.info(
                f"operating: riser top tension {self.twin.riser_top_tension / 1e3:.0f} kN, "
                f"drillstring {self.twin.drillstring_top_tension / 1e3:.0f} kN, WOB "
                f"{want['weight_on_bit'] / 1e3:.0f} kN")
        self.call(apply)

    def set_limits(self, limits: Limits, then: Callable[[], None] | None = None) -> None:
        """Adopt new alarm limits and re-evaluate the latest state with them (engine thread);
        ``then()`` runs after that (e.g. ask for a diagnostics publication)."""
        def apply() -> None:
            self.monitor.set_limits(limits)
            self.latest = self._complete()
            if then is not None:
                then()
        self.call(apply)

    def set_settings(self, settings: RunnerSettings) -> None:
        """Adopt a new real-time policy (time step, lag bounds, ...)."""
        def apply() -> None:
            changed = settings.dt != self.settings.dt
            self.settings = settings
            if changed:
                self._prepare_steps()
        self.call(apply)
