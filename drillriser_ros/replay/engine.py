"""The replay's engine: the twin stepped through the recorded inputs, in process or in a
second process.

:func:`local_engine` and :func:`process_engine` yield the same :class:`EngineStep` sequence for
the same recording, case and settings (a test holds their outputs byte-equal): the first is
the initial state (k = 0), then one per step. The replay's main loop applies the same inputs
to its own twin (for the input statuses, the watch circle and the VIV screening, which read
the inputs and the current) and consumes the steps; with :func:`process_engine` the stepping
and the snapshots run on the other core while the main process checks, encodes and writes
(docs/mcap.md, "Replaying").
"""

from __future__ import annotations

import collections
import multiprocessing as mp
import os
import queue
import sys
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..case.schema import Case
from ..engine.integrator import StepFailed
from ..engine.postpro import PipeResponse, Snapshot
from ..engine.slip import twin_slip_speeds
from ..engine.twin import Twin
from ..monitors.inputs import InputSet
from ..monitors.lifeline import bind_to_parent
from ..monitors.operating import OperatingFollower

#: Steps sent per message from the engine process (fewer, larger messages).
BATCH = 16

#: Most batches the writer holds read ahead of the engine process (:func:`process_engine`):
#: 96 batches of 16 steps, about 64 MB for the paper's 2000 m case (42 kB per step). With
#: the queue full the engine waits on the pipe, which bounds the memory.
QUEUED_BATCHES = 96

#: The arrays of a pipe's response that change from step to step (the tensions do not), and
#: the snapshot's own: the order they are packed in (:func:`_varying`, :class:`Unpacker`).
_PIPE_VARYING = ("position", "slope", "moment", "shear", "von_mises")
_SNAP_VARYING = ("contact_force", "riser_load", "upper_joint", "lower_joint", "vessel_offset")


@dataclass(frozen=True)
class EngineStep:
    """What one step of the replay's engine gives the writer."""

    #: Step number (0: the initial state).
    k: int
    #: Model time after the step [s] (the twin's clock).
    t: float
    snap: Snapshot
    #: Drillstring sliding speed per node [m/s] (None without a drillstring).
    slip: NDArray | None
    #: Newton iterations and residual of the last successful step (None before one).
    iterations: int | None
    residual: float | None
    #: The failure message of this step ("" when it succeeded).
    failure: str


@dataclass(frozen=True)
class EngineJob:
    """Everything the engine process needs to repeat the replay's stepping."""

    case: Case
    #: (input name, value, time [s]) of every recorded input, and the step each applies at.
    events: list[tuple[str, Any, float]]
    apply_at: list[int]
    total: int
    start_from_recording: bool
    #: :class:`~drillriser_ros.monitors.inputs.InputSet` arguments (bounds, timeouts, reject hold).
    input_args: tuple
    #: :class:`~drillriser_ros.monitors.operating.OperatingFollower` arguments (the
    #: operating request of the parameters, the rate bounds); None: drilling inputs unused.
    follower_args: tuple | None = None


def input_applier(inputs: Any, twin: Any, events: list[tuple[str, Any, float]],
                  apply_at: list[int], log: Callable[[int], None] | None = None,
                  follower: OperatingFollower | None = None
                  ) -> Callable[[int, float, int], int]:
    """``apply(upto, now, i)``: offer every event due at step ``upto`` to ``inputs``, hand what
    the input slots release to ``twin.set_inputs``; returns the next event index. ``log(j)``
    is told each event offered (the writer records the input messages). The heave released
    with an offset stays in ``inputs.heave`` for the alarms (the node's runner reads it at
    the same boundary).

    With a ``follower``, the drilling values the slots release go to it and a change it
    finds due goes to ``twin.set_operating`` at the same boundary, as the live node does
    (monitors/operating.py; ``now`` is the model time here, the node clock there)."""
    keys = (("vessel_offset", "vessel_offset"), ("wave", "wave"),
            ("current", "current_velocity"), ("wind", "wind_velocity"),
            ("current_profile", "current_profile"))
    case_rpm = float(twin.case.drillstring.rpm)

    def apply(upto: int, now: float, i: int) -> int:
        while i < len(events) and apply_at[i] <= upto:
            name, value, t = events[i]
            inputs.offer(name, value, t)
            if log is not None:
                log(i)
            i += 1
        new = inputs.take(now)
        if new:
            kw = {key: new[name] for name, key in keys if name in new}
            twin.set_inputs(**kw)
        if follower is not None:
            follower.offer(inputs.take_operating(now))
            want = follower.due(now, case_rpm) if follower.live else None
            if want is not None:
                twin.set_operating(**want)
        return i
    return apply


def local_engine(twin: Any, dt: float, total: int, clock: Callable[[], float],
                 times: dict[str, float]) -> Iterator[EngineStep]:
    """Step ``twin`` in this process; the caller has applied the inputs of step k - 1 before
    asking for step k. ``times['engine']`` and ``times['snapshot']`` get the CPU time of the
    steps and of the snapshots [s]. The twin's step slots are made before the first step
    (:meth:`~drillriser_ros.engine.twin.Twin.prepare_steps`), in the initial state's time."""
    times.setdefault("snapshot", 0.0)
    t0 = clock()
    twin.prepare_steps(dt)
    times["engine"] += clock() - t0
    yield EngineStep(0, twin.time, twin.snapshot(), None, None, None, "")
    its: int | None = None
    res: float | None = None
    for k in range(1, total + 1):
        t0 = clock()
        info, failure = _step(twin, dt)
        if info is not None:
            its, res = info.iterations, info.residual
        t1 = clock()
        snap = twin.snapshot()
        slip = twin_slip_speeds(twin)
        times["engine"] += t1 - t0
        times["snapshot"] += clock() - t1
        yield EngineStep(k, twin.time, snap, slip, its, res, failure)


def _step(twin: Any, dt: float) -> tuple[Any, str]:
    """One step: (its StepInfo, ""), or (None, the message) with the state restored."""
    saved = twin.save_state()
    try:
        return twin.step(dt), ""
    except (StepFailed, np.linalg.LinAlgError, FloatingPointError) as exc:
        twin.restore_state(saved)
        return None, str(exc).splitlines()[0] if str(exc) else type(exc).__name__


def _worker(job_conn: Any, conn: Any, parent_pid: int) -> None:
    """The engine process: the :class:`EngineJob` read from ``job_conn``, the replay's
    stepping sent back on ``conn`` in batches; finally the CPU time [s] (or the error text,
    prefixed with "error: "). It ends with the replay that started it, however that one
    ends (:func:`~drillriser_ros.monitors.lifeline.bind_to_parent`)."""
    bind_to_parent(parent_pid)
    try:
        cpu0 = time.process_time()
        job: EngineJob = job_conn.recv()
        job_conn.close()
        dt = job.case.time.step
        twin = Twin(job.case)
        inputs = InputSet(*job.input_args)
        follower = None if job.follower_args is None else OperatingFollower(*job.follower_args)
        apply = input_applier(inputs, twin, job.events, job.apply_at, follower=follower)
        i = 0
        if job.start_from_recording:
            i = apply(0, 0.0, 0)
            twin.reset(job.case.time.start_from_static)
        # the same stepping as in process; the inputs of step k - 1 go in before step k
        steps = local_engine(twin, dt, job.total, time.process_time, {"engine": 0.0})
        packer = Packer(conn)
        packer.add(next(steps))
        for k in range(1, job.total + 1):
            i = apply(k - 1, (k - 1) * dt, i)
            packer.add(next(steps))
        packer.flush()
        conn.send(time.process_time() - cpu0)
    except Exception as exc:  # noqa: BLE001 - reported to the writer, which raises it
        conn.send(f"error: {type(exc).__name__}: {exc}")
    finally:
        conn.close()


def process_engine(job: EngineJob, times: dict[str, float],
                   queued_batches: int | None = None) -> Iterator[EngineStep]:
    """Start the stepping of ``job`` in a second process (forked or spawned,
    :func:`start_method`; no state is shared) at once, and return an iterator of its steps
    in order (``close()`` stops the process, also before the first step was taken);
    ``times['engine']`` gets that process's CPU time [s] at the end. Starting it before the
    caller's own set-up lets the two overlap.

    A thread of this process reads the pipe as fast as the engine sends, into a queue of at
    most ``queued_batches`` batches (default :data:`QUEUED_BATCHES`), so the engine can run
    ahead while the caller is slower (a calm stretch of the feed, few substeps) and the caller
    can catch up while the engine is slower (an offset step, more substeps): the two even out
    over that many steps instead of over the pipe's few. When the queue is full the engine
    waits: the memory stays bounded.

    Iterating raises RuntimeError if the engine process fails or dies.
    """
    return _ProcessSteps(job, times, queued_batches or QUEUED_BATCHES)


def _send_job(conn: Any, job: EngineJob) -> None:
    """Send ``job`` to the engine process and close ``conn``; a process that died first is
    reported by the steps' reader (the pipe's end of file)."""
    try:
        conn.send(job)
    except (BrokenPipeError, ConnectionResetError, EOFError, OSError):
        pass
    finally:
        conn.close()


def start_method() -> str:
    """How the engine process starts: forked where that is safe (Linux, and this process runs
    no other thread yet, so no lock can be copied held), else spawned. A forked process
    starts with this one's imports (about 0.8 s of a spawned one's 1.3 s start: the main
    module and the package imported again); it shares nothing with it (copy on write)."""
    if sys.platform.startswith("linux") and threading.active_count() == 1:
        return "fork"
    return "spawn"


class _ProcessSteps:
    """The iterator :func:`process_engine` returns."""

    def __init__(self, job: EngineJob, times: dict[str, float], queued_batches: int) -> None:
        ctx = mp.get_context(start_method())
        self._recv, send = ctx.Pipe(duplex=False)
        job_recv, job_send = ctx.Pipe(duplex=False)
        self._proc = ctx.Process(target=_worker, args=(job_recv, send, os.getpid()),
                                 name="drillriser-replay-engine", daemon=True)
        self._proc.start()
        send.close()
        job_recv.close()
        # the job goes over a pipe of its own from a thread: a spawned process reads its
        # arguments only after importing the main module (0.4-0.5 s), and a job larger than
        # the pipe's buffer (a recording's events) would hold this process that long
        self._sender = threading.Thread(target=_send_job, args=(job_send, job),
                                        name="drillriser-replay-engine-job", daemon=True)
        self._sender.start()
        self._times = times
        self._batches: queue.Queue = queue.Queue(maxsize=max(int(queued_batches), 1))
        self._stop = threading.Event()
        self._reader = threading.Thread(target=_drain,
                                        args=(self._recv, self._batches, self._stop),
                                        name="drillriser-replay-engine-pipe", daemon=True)
        self._reader.start()
        self._unpack = Unpacker()
        self._ready: collections.deque[EngineStep] = collections.deque()
        self._done = False  # the closing message came
        self._closed = False

    def __iter__(self) -> _ProcessSteps:
        return self

    def __next__(self) -> EngineStep:
        while not self._ready:
            if self._closed:
                raise StopIteration
            try:
                self._take(self._batches.get())
            except BaseException:
                self.close()
                raise
        return self._ready.popleft()

    def _take(self, item: Any) -> None:
        if isinstance(item, EOFError):
            raise RuntimeError("the replay's engine process ended without its results "
                               f"(exit code {self._proc.exitcode})") from item
        if isinstance(item, tuple):  # a batch: its steps' numbers, then their arrays
            self._ready.extend(self._unpack(*item))
        elif isinstance(item, str):
            raise RuntimeError(f"the replay's engine process failed: {item[7:]}")
        else:
            self._times["engine"] += float(item)
            self._done = True
            self.close()

    def close(self) -> None:
        """Stop the reader and the process (idempotent); steps not yet taken are dropped."""
        if self._closed:
            return
        self._closed = True
        self._ready.clear()
        self._stop.set()
        if not self._done and self._proc.is_alive():
            self._proc.terminate()  # stopped early: its remaining steps are not wanted
        self._reader.join(timeout=5.0)
        self._recv.close()
        self._proc.join(timeout=5.0)
        if self._proc.is_alive():
            self._proc.terminate()
        self._sender.join(timeout=5.0)  # ends with the process's end of the job's pipe


def _drain(recv: Any, batches: queue.Queue, stop: threading.Event) -> None:
    """The pipe reader of :func:`process_engine`: each batch as (heads, raw bytes), then
    the engine's closing message (its CPU time, or its error text), or the EOFError of a
    pipe that closed first; returns after either, or once ``stop`` is set."""
    while not stop.is_set():
        try:
            item = recv.recv()
            if isinstance(item, tuple):
                item = (item, recv.recv_bytes())
        except (EOFError, OSError) as exc:
            item = exc if isinstance(exc, EOFError) else EOFError(str(exc))
        while True:
            try:
                batches.put(item, timeout=0.1)
                break
            except queue.Full:
                if stop.is_set():
                    return
        if not isinstance(item, tuple):
            return


def _varying(snap: Snapshot, slip: NDArray | None) -> list[NDArray]:
    """The arrays of a step that change from step to step, in the order they are packed."""
    out = [getattr(snap.riser, f) for f in _PIPE_VARYING]
    if snap.drillstring is not None:
        out += [getattr(snap.drillstring, f) for f in _PIPE_VARYING]
    out += [getattr(snap, f) for f in _SNAP_VARYING]
    if slip is not None:
        out.append(slip)
    return out


def _same_layout(a: EngineStep, b: EngineStep, shapes: list[tuple], row: list[NDArray]
                 ) -> bool:
    """Whether step ``b`` has ``a``'s constants (node heights, tensions, joint stiffnesses,
    riser span) and array shapes (``shapes``: ``a``'s varying arrays' shapes and dtypes;
    ``row``: ``b``'s varying arrays), so it can travel as its varying arrays alone."""
    sa, sb = a.snap, b.snap
    if (sa.drillstring is None) != (sb.drillstring is None) or \
            (a.slip is None) != (b.slip is None):
        return False
    if (sa.upper_joint_stiffness, sa.lower_joint_stiffness, sa.riser_first, sa.riser_last) != \
            (sb.upper_joint_stiffness, sb.lower_joint_stiffness, sb.riser_first, sb.riser_last):
        return False
    pipes = [(sa.riser, sb.riser)]
    if sa.drillstring is not None:
        pipes.append((sa.drillstring, sb.drillstring))
    # a twin's snapshots share these arrays (read-only) until its structure changes: the
    # identity test settles nearly every step, the comparison the rest
    if not _same(sa.z, sb.z) or not all(
            _same(pa.effective_tension, pb.effective_tension)
            and _same(pa.wall_tension, pb.wall_tension) for pa, pb in pipes):
        return False
    return len(row) == len(shapes) and all(
        x.shape == shape and x.dtype == dtype
        for x, (shape, dtype) in zip(row, shapes, strict=True))


def _same(a: NDArray, b: NDArray) -> bool:
    return a is b or np.array_equal(a, b)


class Packer:
    """The engine process's side of the pipe: steps go in batches of :data:`BATCH`, each as
    a small pickled tuple (per step: its number, clocks, Newton figures, failure text, and
    the full step when its layout is new) and then one float64 buffer of every other step's
    varying arrays, sent as raw bytes. Pickling every step's dataclasses whole cost more
    than the snapshots themselves (docs/mcap.md, "Replaying")."""

    def __init__(self, conn: Any) -> None:
        self.conn = conn
        self.layout: EngineStep | None = None
        self.shapes: list[tuple] = []  # the layout's varying arrays' shapes and dtypes
        self.heads: list[tuple] = []
        self.rows: list[list[NDArray]] = []

    def add(self, step: EngineStep) -> None:
        """Queue one step; sends a batch when :data:`BATCH` are queued."""
        head = (step.k, step.t, step.snap.t, step.iterations, step.residual, step.failure)
        row = _varying(step.snap, step.slip)
        if self.layout is None or not _same_layout(self.layout, step, self.shapes, row):
            self.layout = step
            self.shapes = [(x.shape, x.dtype) for x in row]
            self.heads.append(head + (step,))
        else:
            self.heads.append(head + (None,))
            self.rows.append(row)
        if len(self.heads) >= BATCH:
            self.flush()

    def flush(self) -> None:
        """Send what is queued."""
        if not self.heads:
            return
        data = np.concatenate([a.ravel() for row in self.rows for a in row]) if self.rows \
            else np.zeros(0)
        self.conn.send(tuple(self.heads))
        self.conn.send_bytes(memoryview(data))  # float64, contiguous
        self.heads = []
        self.rows = []


class Unpacker:
    """The writer's side: rebuilds the :class:`EngineStep` sequence from :class:`Packer`'s
    batches. The constants of a layout (node heights, tensions) are shared by its steps and
    read-only; every step's varying arrays are views of its batch's buffer (read-only too)."""

    def __init__(self) -> None:
        self.layout: EngineStep | None = None
        self.shapes: list[tuple[int, int, tuple[int, ...]]] = []
        self.width = 0

    def __call__(self, heads: tuple, raw: bytes) -> list[EngineStep]:
        flat = np.frombuffer(raw, dtype=np.float64)
        at = 0
        out = []
        for k, t, snap_t, its, res, failure, whole in heads:
            if whole is not None:
                self._new_layout(whole)
                out.append(whole)
                continue
            arrays = [flat[at + a:at + b].reshape(shape) for a, b, shape in self.shapes]
            at += self.width
            out.append(self._step(k, t, snap_t, its, res, failure, arrays))
        return out

    def _new_layout(self, step: EngineStep) -> None:
        self.layout = step
        self.shapes = []  # (start, stop, shape) of each array in a step's row
        at = 0
        for a in _varying(step.snap, step.slip):
            self.shapes.append((at, at + a.size, a.shape))
            at += a.size
        self.width = at
        for pipe in (step.snap.riser, step.snap.drillstring):
            if pipe is not None:
                pipe.effective_tension.setflags(write=False)
                pipe.wall_tension.setflags(write=False)
        step.snap.z.setflags(write=False)

    def _step(self, k: int, t: float, snap_t: float, its: int | None, res: float | None,
              failure: str, arrays: list[NDArray]) -> EngineStep:
        ref = self.layout.snap  # type: ignore[union-attr]
        # in _varying's order; each zip takes its names' count (names first: it stops there)
        parts = iter(arrays)

        def pipe(p: PipeResponse) -> PipeResponse:
            return PipeResponse(**dict(zip(_PIPE_VARYING, parts, strict=False)),
                                effective_tension=p.effective_tension,
                                wall_tension=p.wall_tension)
        riser = pipe(ref.riser)
        ds = None if ref.drillstring is None else pipe(ref.drillstring)
        own = dict(zip(_SNAP_VARYING, parts, strict=False))
        slip = next(parts, None)
        snap = Snapshot(t=snap_t, z=ref.z, riser=riser, drillstring=ds,
                        upper_joint_stiffness=ref.upper_joint_stiffness,
                        lower_joint_stiffness=ref.lower_joint_stiffness,
                        riser_first=ref.riser_first, riser_last=ref.riser_last, **own)
        return EngineStep(k, t, snap, slip, its, res, failure)
