"""MCAP logging of everything the twin sees and says (``ros2`` profile), crash-tolerant.

    log = McapLogger("log/twin.mcap", case_yaml=dump_case(case))
    log.add_topic("vessel/offset", "geometry_msgs/msg/PointStamped", qos_profile_sensor_data)
    log.on_inputs("vessel/offset", msg, stamp_ns)     # the node's output-sink hook
    log.on_outputs("riser/joint_states", js, stamp_ns)
    log.stats()   # {"queued", "written", "dropped", "files", "current_file", ...}
    log.close()   # finish(): summary, footer; also on SIGINT/SIGTERM and at exit

What a file holds
    Schemas ``pkg/msg/Type`` / ``ros2msg`` with the full definition text
    (:mod:`drillriser_ros.io.mcap.schemas`); channels ``cdr`` with ``offered_qos_profiles``
    metadata in the YAML rosbag2 writes; messages with ``log_time`` = receive/publish time [ns]
    and ``publish_time`` = the header stamp when the message has one; metadata ``drillriser``
    (software version, file index, ...) and ``case`` (the case YAML), and the case YAML as
    attachment ``case.yaml``, so a file explains itself.

Crash safety
    Chunks are compressed (zstd by default) and closed at least every ``chunk_interval``
    seconds of log time (and of wall-clock time when the feed is quiet) or when they reach
    ``chunk_size`` bytes, then flushed to the OS. After ``kill -9`` every closed chunk can be
    read by a linear reader (:mod:`drillriser_ros.io.mcap.read`); only the open chunk (at most
    about a second) and the summary are lost.

Never blocking
    :meth:`McapLogger.log` only serialises the message and appends it to a bounded queue; a
    writer thread compresses and writes. When the queue is full the message is dropped and
    counted (``stats()["dropped"]``). The queue is a :class:`collections.deque` polled by the
    writer, so no lock is shared with the caller (safe to finish from a signal handler).

Profiles
    ``profile`` says what is recorded of the state outputs (:data:`RECORD_PROFILES`):
    ``inputs`` none of them, ``compact`` one message per second of each, ``full`` every
    message. The inputs, ``/diagnostics`` and the case are always recorded in full: the
    deterministic replay regenerates the outputs from them byte for byte.

Rotation
    With a ``rotation`` (a size [bytes] or a log time [s]) the log continues in
    ``<stem>_0000.mcap``, ``<stem>_0001.mcap``, ...; each file is complete in itself
    (schemas, channels, metadata, attachment repeated). Without rotation the file is ``path``.
"""

from __future__ import annotations

import atexit
import collections
import os
import signal
import sys
import threading
import time
import weakref
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from importlib.metadata import version
from pathlib import Path
from typing import Any

from ... import __version__, interface
from . import schemas
from .cdr import encode_message
from .drafts import message_class
from .qos import qos_yaml
from .writer import ChunkedWriter

#: Compression names accepted by :class:`McapLogger`.
COMPRESSIONS = ("zstd", "lz4", "none")
#: Default largest uncompressed chunk [bytes] (mcap's own default is 1 MiB).
DEFAULT_CHUNK_SIZE = 512 * 1024
#: Default longest chunk [s] of log time: a crash loses at most about this much.
DEFAULT_CHUNK_INTERVAL = 1.0
#: Default queue bound [messages] between the caller and the writer thread.
DEFAULT_QUEUE_SIZE = 10_000
#: How often the writer thread looks for work when the queue is empty [s].
POLL_INTERVAL = 0.01
#: The MCAP profile of ROS 2 recordings.
PROFILE = "ros2"
#: RMW_DURATION_INFINITE as rosbag2 writes it: {sec: 9223372036, nsec: 854775807}.


#: zstd level of the chunks [-]: -1, the first of zstd's fast levels. On 231 MB of a replay's
#: chunks it compresses 2.5x faster than zstd's default 3 (level 1: 1.8x) for files 4.5 %
#: larger (level 1: 2.2 %); docs/mcap.md, "Compression".
ZSTD_LEVEL = -1


#: The twin's state outputs (relative names, :data:`drillriser_ros.interface.OUTPUTS` less
#: ``/diagnostics``): what a recording profile thins out. Every other topic (the inputs, the
#: rig's inputs, ``/diagnostics``, any topic outside the table) is always recorded in full.
STATE_OUTPUTS = tuple(t.name for k, t in interface.OUTPUTS.items() if k != "diagnostics")
#: Period of the state outputs in the ``compact`` profile [s]: one message per second.
COMPACT_PERIOD_S = 1.0
#: Recording profiles: {name: {state output: period [s] (0: every message) or None (not
#: recorded)}}. ``inputs``: the inputs, /diagnostics and the case only (a replay regenerates
#: the rest); ``compact``: that and each state output at 1 Hz; ``full``: every topic at its
#: rate. docs/mcap.md, "Recording profiles", gives the size per hour of each.
RECORD_PROFILES: Mapping[str, Mapping[str, float | None]] = {
    "inputs": dict.fromkeys(STATE_OUTPUTS),
    "compact": dict.fromkeys(STATE_OUTPUTS, COMPACT_PERIOD_S),
    "full": dict.fromkeys(STATE_OUTPUTS, 0.0),
}
#: The profile of ``drillriser node --mcap`` and :func:`twin_logger` (docs/mcap.md says why).
DEFAULT_RECORD_PROFILE = "compact"


def profile_period(profile: str, topic: str) -> float | None:
    """Period [s] at which ``profile`` records ``topic``: 0 every message, None none.

    A state output is matched by its name under any namespace or with a leading ``/``
    (``/riser/profile``, ``/rig1/riser/profile``); every other topic gets 0.
    """
    rules = RECORD_PROFILES[profile]
    t = topic.strip("/")
    for name, period in rules.items():
        if t == name or t.endswith("/" + name):
            return period
    return 0.0


class LogError(RuntimeError):
    """A message that cannot be logged (unknown type, unusable stamp, logger closed)."""


# ------------------------------------------------------------------ times
def to_nanoseconds(stamp: Any) -> int:
    """A time as integer nanoseconds.

    Accepts int [ns], float [s], an rclpy ``Time`` (``.nanoseconds``) or a
    ``builtin_interfaces/Time`` (``.sec``, ``.nanosec``).
    """
    if isinstance(stamp, bool):
        raise LogError(f"not a time stamp: {stamp!r}")
    if isinstance(stamp, int):
        return stamp
    if isinstance(stamp, float):
        return int(round(stamp * 1e9))
    ns = getattr(stamp, "nanoseconds", None)
    if isinstance(ns, int):
        return ns
    sec, nsec = getattr(stamp, "sec", None), getattr(stamp, "nanosec", None)
    if sec is not None and nsec is not None:
        return int(sec) * 1_000_000_000 + int(nsec)
    raise LogError(f"not a time stamp: {stamp!r}")


def header_stamp_ns(msg: Any) -> int | None:
    """The header stamp [ns] of a message with ``header.stamp``, else None (0 counts as none)."""
    header = getattr(msg, "header", None)
    stamp = getattr(header, "stamp", None)
    if stamp is None:
        return None
    try:
        ns = to_nanoseconds(stamp)
    except LogError:
        return None
    return ns or None


# ------------------------------------------------------------------ the logger
@dataclass
class _Topic:
    topic: str
    type_name: str
    qos_yaml: str


def software_metadata() -> dict[str, str]:
    """Versions of the software that wrote a file (no times, no host names)."""
    try:
        mcap_version = version("mcap")
    except Exception:  # noqa: BLE001 - metadata lookup is best effort
        mcap_version = "unknown"
    return {"software": "drillriser_ros", "version": __version__,
            "mcap_python": mcap_version, "python": sys.version.split()[0]}


@dataclass(frozen=True)
class Rotation:
    """When a log file is closed and the next one begun (0: no limit)."""

    #: Start a new file once this many bytes are written [bytes].
    max_size: int = 0
    #: Start a new file after this much log time [s].
    max_duration: float = 0.0


class McapLogger:
    """Writes ROS 2 messages to MCAP from a bounded queue on a writer thread.

    Parameters
    ----------
    path
        Output file (``.mcap``). With rotation the files are ``<stem>_0000.mcap``, ...
    compression
        ``"zstd"`` (default), ``"lz4"`` or ``"none"``.
    chunk_size
        Largest uncompressed chunk [bytes].
    chunk_interval
        Longest chunk [s] of log time (and of wall-clock time while the feed is quiet).
    rotation
        When to start a new file (:class:`Rotation`: after a size [bytes] or a log time [s]);
        None: never.
    queue_size
        Most messages waiting for the writer thread; more are dropped and counted.
    case_yaml
        The case configuration (``dump_case``) stored as metadata and attachment.
    metadata
        Extra ``{key: text}`` for the ``drillriser`` metadata record.
    threaded
        False: write in the caller's thread (nothing is dropped; for offline replay).
    handle_signals
        Finish on SIGINT/SIGTERM (chaining to the previous handlers) when called from the main
        thread and rclpy has not installed its own handlers (then the node's shutdown closes
        the sinks). The logger is always finished at interpreter exit (atexit).
    qos
        ``{topic: QoS}`` for topics logged without :meth:`add_topic`.
    clock
        Wall clock [ns] for ``log`` calls without a stamp and the attachment time.
    attachment_time
        Log/create time [ns] of the attachment (default: ``clock()`` at open).
    namespace
        Relative topic names (``riser/profile``) are recorded resolved in this namespace
        (``/riser/profile``), as ``ros2 bag record`` stores them; None keeps names as given.
    profile
        What is recorded of the state outputs (:data:`RECORD_PROFILES`): ``"full"`` (the
        default here: every message), ``"compact"`` (the first message of each second of log
        time) or ``"inputs"`` (none). Messages left out are counted (``stats()["skipped"]``),
        not dropped.
    """

    def __init__(self, path: str | os.PathLike[str], *, compression: str = "zstd",
                 chunk_size: int = DEFAULT_CHUNK_SIZE,
                 chunk_interval: float = DEFAULT_CHUNK_INTERVAL,
                 rotation: Rotation | None = None,
                 queue_size: int = DEFAULT_QUEUE_SIZE, case_yaml: str | None = None,
                 metadata: Mapping[str, str] | None = None, threaded: bool = True,
                 handle_signals: bool = True, qos: Mapping[str, Any] | None = None,
                 clock: Callable[[], int] = time.time_ns,
                 attachment_time: int | None = None, namespace: str | None = "/",
                 profile: str = "full") -> None:
        if compression not in COMPRESSIONS:
            raise ValueError(f"compression must be one of {COMPRESSIONS}, got {compression!r}")
        if chunk_size <= 0 or not chunk_interval > 0:
            raise ValueError("chunk_size and chunk_interval must be positive")
        rotation = rotation or Rotation()
        max_file_size, max_file_duration = rotation.max_size, rotation.max_duration
        if max_file_size < 0 or max_file_duration < 0 or queue_size <= 0:
            raise ValueError("rotation size and duration >= 0 and queue_size > 0 required")
        if profile not in RECORD_PROFILES:
            raise ValueError(f"profile must be one of {tuple(RECORD_PROFILES)}, got {profile!r}")
        self.path = Path(path)
        self.compression = compression
        self.chunk_size = int(chunk_size)
        self.chunk_interval_ns = int(round(chunk_interval * 1e9))
        self.max_file_size = int(max_file_size)
        self.max_file_duration_ns = int(round(max_file_duration * 1e9))
        self._rotating = self.max_file_size > 0 or self.max_file_duration_ns > 0
        self.queue_size = int(queue_size)
        self.case_yaml = case_yaml
        self.extra_metadata = dict(metadata or {})
        self.threaded = threaded
        self.clock = clock
        self.attachment_time = attachment_time
        self.namespace = namespace
        self._resolved: dict[str, str] = {}
        self.profile = profile
        #: {recorded topic: period [ns] (0: every message) or None (not recorded)}, per
        #: topic seen (the profile's rule looked up once)
        self._periods: dict[str, int | None] = {}
        self._last_bucket: dict[str, int] = {}
        self._skipped = 0
        self._qos_defaults = {self.resolve(t): q for t, q in (qos or {}).items()}
        self._topics: dict[str, _Topic] = {}
        self._queue: collections.deque = collections.deque()
        self._written = 0
        self._counts: dict[str, int] = {}
        self._dropped = 0
        self._errors = 0
        self._last_error = ""
        self._files: list[Path] = []
        self._closed = False
        self._stopping = False
        self._busy = False
        self._pending_signal: int | None = None
        self._flush_request = False
        # per-file writer state (writer thread only)
        self._writer: Any = None
        self._stream: Any = None
        self._schema_ids: dict[str, int] = {}
        self._channel_ids: dict[str, int] = {}
        self._file_start_ns: int | None = None
        self._chunk_start_ns: int | None = None
        self._chunk_wall: float = 0.0
        self._pending = 0
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._open_next()
        self._thread: threading.Thread | None = None
        if threaded:
            self._thread = threading.Thread(target=self._run, name="mcap-writer", daemon=True)
            self._thread.start()
        _LIVE.add(self)
        if handle_signals:
            install_signal_handlers()

    # ------------------------------------------------------------ public API
    @property
    def rotating(self) -> bool:
        """Whether the log is split into numbered files."""
        return self._rotating

    def resolve(self, topic: str) -> str:
        """The recorded name of ``topic`` (relative names resolved in :attr:`namespace`)."""
        name = self._resolved.get(topic)
        if name is None:
            if self.namespace is None or topic.startswith("/"):
                name = topic
            else:
                ns = self.namespace.strip("/")
                name = f"/{ns}/{topic}" if ns else f"/{topic}"
            if len(self._resolved) < 1024:  # names seen (bounded: topics are few)
                self._resolved[topic] = name
        return name

    def add_topic(self, topic: str, msg_type: str | type, qos: Any = None) -> None:
        """Declare a topic's message type (``pkg/msg/Type`` or class) and QoS before logging.

        The definition text is looked up at once so a missing .msg fails here.
        """
        topic = self.resolve(topic)
        type_name = (schemas.full_name(msg_type) if isinstance(msg_type, str)
                     else schemas.type_name_of(msg_type))
        text = schemas.definition_text(type_name)
        schemas.check_definition(type_name, text)
        if qos is None:
            qos = self._qos_defaults.get(topic, interface.default_qos(topic))
        self._topics[topic] = _Topic(topic, type_name, qos_yaml(qos))

    def declared(self, topic: str) -> bool:
        """Whether ``topic`` has a declared type."""
        return self.resolve(topic) in self._topics

    def records(self, topic: str) -> bool:
        """Whether the profile records any message of ``topic`` (a node need not build the
        messages of a topic that no reader wants)."""
        return self._period_ns(self.resolve(topic)) is not None

    def _period_ns(self, topic: str) -> int | None:
        try:
            return self._periods[topic]
        except KeyError:
            p = profile_period(self.profile, topic)
            ns = None if p is None else int(round(p * 1e9))
            if len(self._periods) < 1024:  # topics are few
                self._periods[topic] = ns
            return ns

    def _keep(self, topic: str, log_ns: int) -> bool:
        """The profile's decision for one message of ``topic`` at ``log_ns``."""
        period = self._period_ns(topic)
        if period is None:
            return False
        if period == 0:
            return True
        bucket = log_ns // period  # the first message of each whole period of log time
        if self._last_bucket.get(topic) == bucket:
            return False
        self._last_bucket[topic] = bucket
        return True

    def on_inputs(self, topic: str, msg: Any, stamp: Any) -> None:
        """Output-sink hook: an input message received at ``stamp``."""
        self.log(topic, msg, stamp)

    def on_outputs(self, topic: str, msg: Any, stamp: Any) -> None:
        """Output-sink hook: an output message published at ``stamp``."""
        self.log(topic, msg, stamp)

    def log(self, topic: str, msg: Any, stamp: Any = None, *, msg_type: str | None = None,
            publish_time: Any = None) -> bool:
        """Queue one message; returns False when it was dropped (queue full or closed), True
        when it was queued or the profile leaves it out (counted as skipped).

        Parameters
        ----------
        topic
            Topic name as published.
        msg
            An rclpy message, or its CDR bytes (then the topic must be declared or
            ``msg_type`` given).
        stamp
            Receive / publish time (log time); None: ``clock()``.
        msg_type
            ``pkg/msg/Type`` when the topic was not declared.
        publish_time
            Publish time; default: the message's header stamp, else the log time.
        """
        if self._closed or self._stopping:
            self._dropped += 1
            return False
        topic = self.resolve(topic)
        log_ns = stamp if type(stamp) is int else (
            self.clock() if stamp is None else to_nanoseconds(stamp))
        if not self._keep(topic, log_ns):
            self._skipped += 1
            return True
        info = self._topics.get(topic)
        if info is None:
            if msg_type is None and isinstance(msg, (bytes, bytearray, memoryview)):
                raise LogError(f"topic {topic!r}: raw bytes need a declared type")
            self.add_topic(topic, msg_type or message_class(msg), None)
            info = self._topics[topic]
        if self.threaded and len(self._queue) >= self.queue_size:
            self._dropped += 1
            return False
        if type(msg) is bytes:
            data: Any = msg
            pub_ns = None
        elif isinstance(msg, (bytes, bytearray, memoryview)):
            data = bytes(msg)
            pub_ns = None
        else:  # encoded on the writer thread: the caller must not change msg afterwards
            data = msg
            pub_ns = header_stamp_ns(msg) if publish_time is None else None
        if publish_time is not None:
            pub_ns = publish_time if type(publish_time) is int else \
                to_nanoseconds(publish_time)
        item = (topic, log_ns, log_ns if pub_ns is None else pub_ns, data)
        if self.threaded:
            self._queue.append(item)
        else:
            self._busy = True
            try:
                self._write(item)
            finally:
                self._busy = False
            if self._pending_signal is not None:
                signum, self._pending_signal = self._pending_signal, None
                self.close()
                _chain(signum, None)
        return True

    def stats(self) -> dict[str, Any]:
        """Counters for diagnostics: queued, written, dropped, skipped (left out by the
        profile), files, current_file, errors, profile."""
        return {"queued": len(self._queue), "written": self._written,
                "dropped": self._dropped, "skipped": self._skipped,
                "profile": self.profile, "files": len(self._files),
                "current_file": str(self._files[-1]) if self._files else "",
                "errors": self._errors, "last_error": self._last_error,
                "closed": self._closed}

    def counts(self) -> dict[str, int]:
        """{recorded topic: messages written} over all files (as the files' statistics)."""
        return dict(self._counts)

    @property
    def files(self) -> list[Path]:
        """Every file written so far, in order."""
        return list(self._files)

    def flush(self, timeout: float = 5.0) -> None:
        """Wait until the queue is written and close the open chunk (for tests and rotation)."""
        if self.threaded:
            end = time.monotonic() + timeout
            while self._queue and time.monotonic() < end:
                time.sleep(POLL_INTERVAL)
            self._flush_request = True
            while self._flush_request and time.monotonic() < end \
                    and self._thread is not None and self._thread.is_alive():
                time.sleep(POLL_INTERVAL)
        elif self._writer is not None:
            self._close_chunk()

    def close(self, timeout: float = 10.0) -> None:
        """Write everything queued, then the summary and footer (idempotent)."""
        if self._closed:
            return
        self._stopping = True
        if self._thread is not None and self._thread.is_alive() \
                and threading.current_thread() is not self._thread:
            self._thread.join(timeout)
        if self._thread is None or not self._thread.is_alive():
            self._finish_file()
        self._closed = True
        _LIVE.discard(self)

    finish = close

    def __enter__(self) -> McapLogger:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------ writer side
    def _file_path(self, index: int) -> Path:
        if not self.rotating:
            return self.path
        return self.path.with_name(f"{self.path.stem}_{index:04d}{self.path.suffix or '.mcap'}")

    def _open_next(self) -> None:
        path = self._file_path(len(self._files))
        self._stream = open(path, "wb")  # noqa: SIM115 - closed in _finish_file
        self._writer = ChunkedWriter(self._stream, chunk_size=self.chunk_size,
                                     compression=self.compression, zstd_level=ZSTD_LEVEL)
        meta = software_metadata()
        self._writer.start(profile=PROFILE,
                           library=f"drillriser_ros/{meta['version']}")
        meta.update({k: str(v) for k, v in self.extra_metadata.items()})
        meta["file_index"] = str(len(self._files))
        meta["record_profile"] = self.profile
        if self.case_yaml is not None:
            meta["case_attachment"] = "case.yaml"
        self._writer.add_metadata("drillriser", meta)
        if self.case_yaml is not None:
            self._writer.add_metadata("case", {"yaml": self.case_yaml})
            t = self.clock() if self.attachment_time is None else int(self.attachment_time)
            self._writer.add_attachment(create_time=t, log_time=t, name="case.yaml",
                                        media_type="application/yaml",
                                        data=self.case_yaml.encode("utf-8"))
        self._stream.flush()
        self._schema_ids = {}
        self._channel_ids = {}
        self._file_start_ns = None
        self._chunk_start_ns = None
        self._pending = 0
        self._files.append(path)

    def _finish_file(self) -> None:
        if self._writer is None:
            return
        try:
            self._writer.finish()
        finally:
            self._stream.close()
            self._writer = None
            self._stream = None

    def _channel(self, topic: str) -> int:
        cid = self._channel_ids.get(topic)
        if cid is not None:
            return cid
        info = self._topics[topic]
        sid = self._schema_ids.get(info.type_name)
        if sid is None:
            text = schemas.definition_text(info.type_name)
            sid = self._writer.register_schema(name=info.type_name,
                                               encoding=schemas.SCHEMA_ENCODING,
                                               data=text.encode("utf-8"))
            self._schema_ids[info.type_name] = sid
        cid = self._writer.register_channel(topic=topic,
                                            message_encoding=schemas.MESSAGE_ENCODING,
                                            schema_id=sid,
                                            metadata={"offered_qos_profiles": info.qos_yaml})
        self._channel_ids[topic] = cid
        return cid

    def _close_chunk(self) -> None:
        if self._pending:
            self._writer.flush()
            self._pending = 0
        self._chunk_start_ns = None

    def _write(self, item: tuple[str, int, int, Any]) -> None:
        topic, log_ns, pub_ns, data = item
        if type(data) is not bytes:
            data = encode_message(data, self._topics[topic].type_name)
        if self._rotating and self._file_start_ns is not None:
            too_long = (self.max_file_duration_ns > 0
                        and log_ns - self._file_start_ns >= self.max_file_duration_ns)
            too_big = self.max_file_size > 0 and self._stream.tell() >= self.max_file_size
            if too_long or too_big:
                self._finish_file()
                self._open_next()
        if self._chunk_start_ns is not None and (
                log_ns - self._chunk_start_ns >= self.chunk_interval_ns
                or log_ns < self._chunk_start_ns - self.chunk_interval_ns):
            self._close_chunk()
        cid = self._channel_ids.get(topic)
        if cid is None:
            cid = self._channel(topic)
        self._writer.add_message(cid, log_ns, data, pub_ns)
        if self._file_start_ns is None:
            self._file_start_ns = log_ns
        if self._chunk_start_ns is None:
            self._chunk_start_ns = log_ns
            self._chunk_wall = time.monotonic()
        self._pending += 1
        self._written += 1
        self._counts[topic] = self._counts.get(topic, 0) + 1

    def _run(self) -> None:
        interval_s = self.chunk_interval_ns / 1e9
        try:
            while True:
                try:
                    item = self._queue.popleft()
                except IndexError:
                    if self._stopping:
                        break
                    if self._pending and (self._flush_request
                                          or time.monotonic() - self._chunk_wall
                                          >= interval_s):
                        self._close_chunk()
                    self._flush_request = False
                    time.sleep(POLL_INTERVAL)
                    continue
                try:
                    self._write(item)
                except Exception as exc:  # noqa: BLE001 - a bad message must not stop logging
                    self._errors += 1
                    self._last_error = f"{type(exc).__name__}: {exc}"
        finally:
            self._finish_file()


# ------------------------------------------------------------------ exit and signals
_LIVE: weakref.WeakSet[McapLogger] = weakref.WeakSet()
_PREVIOUS: dict[int, Any] = {}


def close_all() -> None:
    """Finish every open logger (registered with atexit)."""
    for logger in list(_LIVE):
        try:
            logger.close()
        except Exception:  # noqa: BLE001 - at exit, finish what can be finished
            pass


atexit.register(close_all)


def _chain(signum: int, frame: Any) -> None:
    prev = _PREVIOUS.get(signum, signal.SIG_DFL)
    if callable(prev):
        prev(signum, frame)
    elif prev == signal.SIG_DFL:
        signal.signal(signum, signal.SIG_DFL)
        os.kill(os.getpid(), signum)


def _on_signal(signum: int, frame: Any) -> None:
    deferred = False
    for logger in list(_LIVE):
        if logger._busy:  # a synchronous write is in progress: finish right after it
            logger._pending_signal = signum
            deferred = True
        else:
            try:
                logger.close()
            except Exception:  # noqa: BLE001 - still deliver the signal
                pass
    if not deferred:
        _chain(signum, frame)


def _rclpy_handles_signals() -> bool:
    if "rclpy" not in sys.modules:
        return False
    try:
        # rclpy is optional here: asked only when the process has already imported it
        from rclpy.signals import SignalHandlerOptions, get_current_signal_handlers_options

        return get_current_signal_handlers_options() != SignalHandlerOptions.NO
    except Exception:  # noqa: BLE001 - older rclpy: assume it handles them
        return True


def install_signal_handlers() -> bool:
    """Finish all loggers on SIGINT / SIGTERM, then run the previous handler.

    Does nothing (returns False) off the main thread or when rclpy's own signal handlers are
    installed: replacing them would stop rclpy from shutting down, and the node's shutdown
    closes its sinks anyway.
    """
    if threading.current_thread() is not threading.main_thread() or _rclpy_handles_signals():
        return False
    for sig in (signal.SIGINT, signal.SIGTERM):
        current = signal.getsignal(sig)
        if current is _on_signal:
            continue
        if current is None:  # installed from C: we cannot chain to it
            continue
        _PREVIOUS[sig] = current
        signal.signal(sig, _on_signal)
    return True


# ------------------------------------------------------------------ the twin's topics
def twin_topics() -> dict[str, tuple[str, Any]]:
    """{topic: (``pkg/msg/Type``, QoS)} of every topic the live node subscribes or publishes.

    Read from :mod:`drillriser_ros.interface`, the table the node itself is built from, so the
    channels carry the QoS the node really uses.
    """
    return {name: (t.type_name, t.qos) for name, t in interface.topics().items()}


def twin_logger(path: str | os.PathLike[str], case_yaml: str | None = None,
                profile: str = DEFAULT_RECORD_PROFILE, **kwargs: Any) -> McapLogger:
    """A :class:`McapLogger` with every topic of the live node declared (types and QoS).

    ``node.add_sink(twin_logger("log/twin.mcap", dump_case(node.case)))``; ``profile`` is
    :data:`DEFAULT_RECORD_PROFILE` unless given (:data:`RECORD_PROFILES`); keyword arguments
    go to :class:`McapLogger` (rotation, compression, queue size, ...). Topics the profile
    never records get no channel.
    """
    logger = McapLogger(path, case_yaml=case_yaml, profile=profile, **kwargs)
    for topic, (type_name, qos) in twin_topics().items():
        if logger.records(topic):
            logger.add_topic(topic, type_name, qos)
    return logger


def rerecord(src: str | os.PathLike[str], dst: str | os.PathLike[str], profile: str,
             **kwargs: Any) -> McapLogger:
    """Write the recording ``src`` again to ``dst`` with ``profile`` (a full recording thinned
    for a rig's disk): the case, the ``drillriser`` metadata (and ``rerecord_of``), every kept
    message with its log and publish times and its payload bytes unchanged, the channels
    with their recorded QoS.

    Reads what is readable of ``src`` (a killed recording too); keyword arguments go to
    :class:`McapLogger` (compression, rotation). Returns the closed logger (``counts()``,
    ``stats()["skipped"]``, ``files``).
    """
    from . import read as mcap_read  # lazy: the reader is needed only here
    from .qos import parse_qos_yaml

    s = mcap_read.scan(src)
    case = s.metadata_dict("case") or {}
    att = next((a for a in s.attachments if a.name == "case.yaml"), None)
    # the source's own metadata (a replay's settings, ...), this file's software and profile
    own = {*software_metadata(), "file_index", "record_profile", "case_attachment"}
    meta = {k: v for k, v in (s.metadata_dict("drillriser") or {}).items() if k not in own}
    meta.update({"rerecord_of": Path(src).name, **kwargs.pop("metadata", {})})
    logger = McapLogger(dst, case_yaml=case.get("yaml"), metadata=meta, threaded=False,
                        handle_signals=False, namespace=None, profile=profile,
                        attachment_time=None if att is None else att.log_time, **kwargs)
    try:
        for ch in s.channels.values():
            sch = s.schemas.get(ch.schema_id)
            if sch is None or not logger.records(ch.topic):
                continue
            try:
                qos: Any = parse_qos_yaml(ch.metadata.get("offered_qos_profiles", ""))[0]
            except Exception:  # noqa: BLE001 - no or foreign QoS text: the topic's default
                qos = None
            logger.add_topic(ch.topic, sch.name, qos)
        for m in mcap_read.sorted_messages(s):
            logger.log(m.topic, m.data, m.log_time, publish_time=m.publish_time)
    finally:
        logger.close()
    return logger
