"""The threaded Rerun sink: :class:`RerunSink` logs frames on its own thread from a bounded
queue, so visualisation never slows the physics.

    sink = RerunSink("out/run.rrd", case)          # or "serve", "serve:9877",
    sink.submit(twin.snapshot(), FrameExtras(rtf=3.2, alarms=[(1, "lower flex joint 3.1 deg")]))
    sink.close(timeout_s=5.0)                       # bounded, also with no viewer

``submit`` only enqueues: the oldest frames are dropped when the queue is full; a connect sink
without a reachable viewer drops frames and counts them (:class:`SinkStats`). What a frame draws
is :mod:`.frame`; where it goes, :mod:`.spec`.
"""

from __future__ import annotations

import logging
import os
import socket
import threading
import time
from collections import deque
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any
from urllib.parse import urlparse

from . import blueprint as paths
from .frame import FrameExtras, FrameLogger, Message, extras_from_twin
from .spec import APP_ID, RerunSettings, RerunUnavailable, SinkSpec, require_rerun

if TYPE_CHECKING:  # pragma: no cover - typing only
    from ...case.schema import Case
    from ...engine.postpro import Snapshot
    from ...engine.twin import Twin

logger = logging.getLogger(__name__)


# ---------------------------------------------------------------- the threaded sink
@dataclass
class _Queued:
    snapshot: Snapshot
    extras: FrameExtras
    rtf: float | None


def _free_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def _port_free(host: str, port: int) -> bool:
    """True when a TCP server could listen on host:port (nothing listens there now)."""
    with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((host, port))
        except OSError:
            return False
    return True


def _probe(url: str, timeout_s: float = 0.5) -> bool:
    """True when something accepts TCP connections at the host:port of ``url``."""
    u = urlparse(url)
    host = u.hostname or "127.0.0.1"
    port = u.port or 9876
    try:
        with socket.create_connection((host, port), timeout=timeout_s):
            return True
    except OSError:
        return False


@dataclass
class SinkStats:
    """Counters of a :class:`RerunSink` (frames)."""

    submitted: int = 0
    logged: int = 0
    #: Dropped because the queue was full (oldest first).
    dropped_full: int = 0
    #: Skipped because a newer frame was waiting (latest_only).
    dropped_stale: int = 0
    #: Dropped while no viewer was reachable (connect sinks).
    dropped_no_viewer: int = 0
    #: Exceptions raised while logging.
    errors: int = 0
    messages: int = field(default=0)


class RerunSink:
    """Streams snapshots of a twin to Rerun without ever blocking the caller.

    Parameters
    ----------
    spec
        Where to: a :class:`SinkSpec` or a string for :meth:`SinkSpec.parse`
        (``FILE.rrd``, ``serve[:[HOST:]PORT]``, ``rerun+http://HOST:PORT/proxy``, ``spawn``).
    case
        The case being run (water depth, yield strengths for the allowable stress, the
        default current and wave).
    settings
        Drawing and rate settings; default :meth:`RerunSettings.for_spec`.
    recording_id
        Rerun recording id (default: a fresh one).

    Raises
    ------
    RerunUnavailable
        rerun-sdk missing, or ``spawn`` without a display.
    """

    def __init__(self, spec: SinkSpec | str | os.PathLike[str], case: Case,
                 settings: RerunSettings | None = None, recording_id: str | None = None
                 ) -> None:
        rr = require_rerun()
        self.spec = SinkSpec.parse(spec)
        self.settings = settings or RerunSettings.for_spec(self.spec)
        self.case = case
        self.stats = SinkStats()
        self.rec = rr.RecordingStream(APP_ID, recording_id=recording_id)
        self.frame_logger = FrameLogger(self.rec, case, self.settings)
        self.uri: str | None = None
        self._connected = False
        self._warned: set[str] = set()
        self._queue: deque[_Queued] = deque(maxlen=int(self.settings.queue_size))
        self._messages: deque[tuple[float, str, Message]] = deque(maxlen=1000)
        self._last_msgs: dict[str, set[Message]] = {paths.ALARMS: set(), paths.INPUTS: set()}
        self._cond = threading.Condition()
        self._stop = threading.Event()
        self._closed = False
        self._last_t: float | None = None
        self._rtf_window: deque[tuple[float, float]] = deque(maxlen=20)
        self._open()
        self._thread = threading.Thread(target=self._run, name="rerun-sink", daemon=True)
        self._thread.start()

    # ------------------------------------------------------------ opening the sink
    def _open(self) -> None:
        rr, spec = require_rerun(), self.spec
        # the layout depends on the first frame (exaggeration, camera): FrameLogger sends it
        bp = None
        if spec.kind == "file":
            assert spec.path is not None
            spec.path.parent.mkdir(parents=True, exist_ok=True)
            self.rec.save(str(spec.path), default_blueprint=bp)
            self.uri = str(spec.path)
            self._on_connected()
        elif spec.kind == "serve":
            if not _port_free(spec.host, int(spec.port)):
                raise RerunUnavailable(
                    f"cannot serve Rerun on {spec.host}:{spec.port}: the port is in use "
                    "(another viewer or twin?); choose another with serve:HOST:PORT")
            server = rr.GrpcServerSink(bind_ip=spec.host, port=int(spec.port),
                                       server_memory_limit=spec.memory_limit)
            self.rec.set_sinks(server, default_blueprint=bp)
            self.uri = server.uri
            logger.info("Rerun: serving the twin at %s (memory limit %s); open it with "
                        "`rerun %s`", self.uri, spec.memory_limit, self.uri)
            self._on_connected()
        elif spec.kind == "spawn":
            if not _free_display():
                raise RerunUnavailable(
                    "cannot spawn a Rerun viewer: no display (DISPLAY / WAYLAND_DISPLAY unset). "
                    "Use a file (--rerun run.rrd, then `rerun run.rrd`) or serve "
                    "(serve:9876, then `rerun rerun+http://HOST:9876/proxy` elsewhere).")
            self.rec.spawn(port=int(spec.port), memory_limit=spec.memory_limit,
                           default_blueprint=bp)
            self._on_connected()
        # connect: done by the logging thread once a viewer answers (see _ensure_viewer)

    def _on_connected(self) -> None:
        self.frame_logger.log_static()
        self._connected = True

    def _ensure_viewer(self) -> bool:
        """Connect sinks: connect when the viewer's port answers; never buffer without one."""
        if self.spec.kind != "connect":
            return True
        now = time.monotonic()
        if now < getattr(self, "_next_probe", 0.0):
            return self._connected
        self._next_probe = now + self.settings.probe_interval_s
        url = self.spec.url
        assert url is not None
        up = _probe(url)
        if up and not self._connected:
            fl = self.frame_logger
            self.rec.connect_grpc(url, default_blueprint=fl.blueprint() if fl.prepared else None)
            self.uri = url
            self._on_connected()
            self._warned.discard("no-viewer")
            logger.info("Rerun: connected to the viewer at %s", url)
        elif not up and self._connected:
            # the viewer went away: drop the gRPC sink so nothing piles up in memory
            self.rec.set_sinks()
            self._connected = False
        if not up:
            self._warn_once("no-viewer",
                            "Rerun: no viewer listening at %s; frames are dropped until one "
                            "appears (checked every %g s)", url, self.settings.probe_interval_s)
        return self._connected

    def _warn_once(self, key: str, msg: str, *args: Any) -> None:
        if key not in self._warned:
            self._warned.add(key)
            logger.warning(msg, *args)

    # ------------------------------------------------------------ producer side
    def wants(self, t: float) -> bool:
        """Whether a frame at model time t [s] would be accepted (skip the snapshot if not)."""
        if self._closed:
            return False
        every = self.settings.every_s
        return self._last_t is None or every <= 0 or t >= self._last_t + every - 1e-9 \
            or t < self._last_t

    def submit(self, snapshot: Snapshot, extras: FrameExtras | Mapping[str, Any] | None = None
               ) -> bool:
        """Enqueue a snapshot (never blocks); returns False when the frame was not accepted.

        Alarms and notes are never dropped with stale frames: they are queued apart and
        logged at the model time they were submitted, each only when it was not in the
        previous submission (pass the active list or the transitions, either works).
        """
        ex = FrameExtras.coerce(extras)
        t = float(snapshot.t)
        wall = time.monotonic()
        with self._cond:
            self._queue_messages(t, ex.alarms, ex.notes)
            if not self.wants(t):
                if self._messages:
                    self._cond.notify()
                return False
            rtf = ex.rtf
            if rtf is None:
                self._rtf_window.append((t, wall))
                (t0, w0), (t1, w1) = self._rtf_window[0], self._rtf_window[-1]
                rtf = (t1 - t0) / (w1 - w0) if w1 > w0 and t1 > t0 else None
            if len(self._queue) == self._queue.maxlen:
                self.stats.dropped_full += 1
            self._queue.append(_Queued(snapshot, ex, rtf))
            self._last_t = t
            self.stats.submitted += 1
            self._cond.notify()
        return True

    def _queue_messages(self, t: float, alarms: Sequence[Message], notes: Sequence[Message]
                        ) -> None:
        for path, msgs in ((paths.ALARMS, alarms), (paths.INPUTS, notes)):
            for m in msgs:
                if m not in self._last_msgs[path]:
                    self._messages.append((t, path, m))
            self._last_msgs[path] = set(msgs)

    def post_messages(self, t: float, alarms: Iterable[Message] = (),
                      notes: Iterable[Message] = ()) -> None:
        """Queue alarms / input problems at model time t [s] without a frame (never blocks).

        As with :meth:`submit`, a message equal to one in the previous call is not repeated.
        """
        if self._closed:
            return
        with self._cond:
            self._queue_messages(float(t), tuple(alarms), tuple(notes))
            self._cond.notify()

    def submit_twin(self, twin: Twin, rtf: float | None = None,
                    alarms: Iterable[Message] = (), notes: Iterable[Message] = ()) -> bool:
        """Snapshot ``twin`` (only when a frame is wanted) and submit it with its inputs."""
        alarms, notes = tuple(alarms), tuple(notes)
        if not self.wants(twin.time) and not alarms and not notes:
            return False
        return self.submit(twin.snapshot(), extras_from_twin(twin, rtf, alarms, notes))

    # ------------------------------------------------------------ consumer side
    def _take(self) -> tuple[_Queued | None, list[tuple[float, str, Message]], bool]:
        with self._cond:
            while not self._queue and not self._messages and not self._stop.is_set():
                self._cond.wait(timeout=self.settings.probe_interval_s)
                if self.spec.kind == "connect" and not self._connected:
                    break
            msgs = list(self._messages)
            self._messages.clear()
            item = None
            if self._queue:
                if self.settings.latest_only:
                    item = self._queue.pop()
                    self.stats.dropped_stale += len(self._queue)
                    self._queue.clear()
                else:
                    item = self._queue.popleft()
            stop = self._stop.is_set() and not self._queue
            return item, msgs, stop

    def _run(self) -> None:
        period = 1.0 / self.settings.rate_hz if self.settings.rate_hz > 0 else 0.0
        while True:
            item, msgs, stop = self._take()
            try:
                ok = self._ensure_viewer()
            except Exception as exc:  # noqa: BLE001 - visualisation must never be fatal
                ok = False
                self._warn_once("connect", "Rerun: cannot connect (%s: %s)",
                                type(exc).__name__, exc)
            if item is not None or msgs:
                if ok:
                    self._log(item, msgs)
                elif item is not None:
                    self.stats.dropped_no_viewer += 1
            if stop:
                break
            if period and item is not None:
                self._stop.wait(period)
        self._finish()

    def _log(self, item: _Queued | None, msgs: Sequence[tuple[float, str, Message]]) -> None:
        fl = self.frame_logger
        try:
            for t, path, m in msgs:
                fl.log_messages(t, path, [m])
                self.stats.messages += 1
            if item is not None:
                fl.log_frame(item.snapshot, item.extras, item.rtf)
                self.stats.logged += 1
        except Exception as exc:  # noqa: BLE001 - visualisation must never be fatal
            self.stats.errors += 1
            self._warn_once(f"log-{type(exc).__name__}", "Rerun: logging failed (%s: %s); "
                            "further errors of this kind are not reported",
                            type(exc).__name__, exc)

    def _finish(self) -> None:
        s = self.stats
        if s.dropped_full or s.dropped_no_viewer:
            logger.info("Rerun: %d frames logged, %d dropped (queue full), %d dropped (no "
                        "viewer), %d stale skipped", s.logged, s.dropped_full,
                        s.dropped_no_viewer, s.dropped_stale)
        if not self._connected:
            return
        try:
            self.rec.flush(timeout_sec=self._flush_timeout)
        except Exception as exc:  # noqa: BLE001
            self._warn_once("flush", "Rerun: flush incomplete at close (%s)", exc)
        try:
            self.rec.disconnect()
        except Exception as exc:  # noqa: BLE001  # pragma: no cover
            self._warn_once("disconnect", "Rerun: disconnect failed (%s)", exc)

    # ------------------------------------------------------------ closing
    _flush_timeout = 2.0

    def close(self, timeout_s: float = 5.0) -> bool:
        """Stop logging and release the sink, waiting at most ``timeout_s`` [s].

        File sinks first log what is queued. Returns True when everything finished in time;
        otherwise the logging thread (a daemon) is abandoned and a warning is logged.
        """
        if not self._closed:
            self._closed = True
            self._flush_timeout = max(0.1, 0.4 * float(timeout_s))
            with self._cond:
                self._stop.set()
                self._cond.notify_all()
        self._thread.join(timeout=max(0.0, float(timeout_s)))
        if self._thread.is_alive():
            self._warn_once("close", "Rerun: sink did not finish within %.1f s; abandoning "
                            "it (queued frames are lost)", timeout_s)
            return False
        return True

    @property
    def connected(self) -> bool:
        """Whether frames currently reach a file, server or viewer."""
        return self._connected

    def __enter__(self) -> RerunSink:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
