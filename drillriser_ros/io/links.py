"""Byte sources of the rig bridges: UDP, TCP (client or listener) and serial, each run on a
thread of its own until a stop event, reconnecting with a bounded exponential back-off.

A source calls ``on_data(data, datagram)`` with what it reads (``datagram`` True for UDP,
whose datagram ends also end lines) and ``on_end()`` when a connection ends, so a partial
line or frame is dropped. Nothing a peer or device does ends the loop: refused or lost
connections, a peer that connects and disconnects in a loop, a serial device that vanishes
are counted in :class:`LinkCounts` and retried after :class:`Backoff`'s delay.

Everything binds or connects where it is told; the commands default to 127.0.0.1.
"""

from __future__ import annotations

import socket
import threading
from collections.abc import Callable
from dataclasses import dataclass

import serial

#: First and longest wait before reconnecting [s].
BACKOFF_INITIAL_S = 0.5
BACKOFF_MAX_S = 10.0
#: How often a blocking read returns to look at the stop event [s].
POLL_S = 0.2
#: Largest read [bytes].
READ_BYTES = 65536
#: Timeout of a TCP connect [s].
CONNECT_TIMEOUT_S = 3.0

OnData = Callable[[bytes, bool], None]
OnEnd = Callable[[], None]


class Backoff:
    """Delays that double from ``initial`` to ``maximum`` [s]; :meth:`reset` after success."""

    def __init__(self, initial: float = BACKOFF_INITIAL_S,
                 maximum: float = BACKOFF_MAX_S) -> None:
        self.initial, self.maximum = float(initial), float(maximum)
        self._next = self.initial

    def next(self) -> float:
        """The next delay [s] (and double the one after, up to ``maximum``)."""
        d = self._next
        self._next = min(self.maximum, 2.0 * self._next)
        return d

    def reset(self) -> None:
        self._next = self.initial


@dataclass
class LinkCounts:
    """What the link did (read by the bridge's diagnostics)."""

    connected: bool = False
    connects: int = 0
    disconnects: int = 0
    failures: int = 0
    bytes: int = 0
    last_error: str = ""

    def as_pairs(self) -> list[tuple[str, str]]:
        return [("link.connected", str(self.connected).lower()),
                ("link.connects", str(self.connects)),
                ("link.disconnects", str(self.disconnects)),
                ("link.failures", str(self.failures)), ("link.bytes", str(self.bytes)),
                ("link.last_error", self.last_error or "none")]


def parse_endpoint(text: str, default_port: int | None = None) -> tuple[str, int]:
    """``HOST:PORT`` (or ``PORT``, or ``HOST`` with a default port) -> (host, port)."""
    host, sep, port = text.rpartition(":")
    if not sep:
        if text.isdigit():
            host, port = "127.0.0.1", text
        elif default_port is not None:
            host, port = text, str(default_port)
        else:
            raise ValueError(f"{text!r}: expected HOST:PORT")
    host = host.strip("[]") or "127.0.0.1"
    if not port.isdigit() or not 0 <= int(port) <= 65535:
        raise ValueError(f"{text!r}: port must be 0-65535")
    return host, int(port)


class Source:
    """Base of the byte sources: ``run(stop)`` until the event is set."""

    def __init__(self) -> None:
        self.counts = LinkCounts()
        self.backoff = Backoff()

    def describe(self) -> str:  # pragma: no cover - each source says what it is
        raise NotImplementedError

    def run(self, stop: threading.Event, on_data: OnData, on_end: OnEnd) -> None:
        raise NotImplementedError

    def _fail(self, exc: BaseException, stop: threading.Event) -> None:
        self.counts.failures += 1
        self.counts.connected = False
        self.counts.last_error = f"{type(exc).__name__}: {exc}"[:200]
        stop.wait(self.backoff.next())

    def start(self, stop: threading.Event, on_data: OnData, on_end: OnEnd
              ) -> threading.Thread:
        """Run on a daemon thread."""
        t = threading.Thread(target=self.run, args=(stop, on_data, on_end),
                             name=f"link {self.describe()}", daemon=True)
        t.start()
        return t


class UdpSource(Source):
    """Datagrams received on ``host:port`` (bound at construction; port 0: any free one)."""

    def __init__(self, host: str, port: int) -> None:
        super().__init__()
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.sock.bind((host, port))
        self.sock.settimeout(POLL_S)
        self.address = self.sock.getsockname()[:2]
        self.counts.connected = True

    def describe(self) -> str:
        return f"udp {self.address[0]}:{self.address[1]}"

    def run(self, stop: threading.Event, on_data: OnData, on_end: OnEnd) -> None:
        try:
            while not stop.is_set():
                try:
                    data, _ = self.sock.recvfrom(READ_BYTES)
                except TimeoutError:
                    continue
                except OSError as exc:
                    self._fail(exc, stop)
                    continue
                self.counts.bytes += len(data)
                on_data(data, True)
        finally:
            self.sock.close()


def _read_stream(sock: socket.socket, src: Source, stop: threading.Event,
                 on_data: OnData) -> None:
    """Read a connected stream until it ends or ``stop``; resets the back-off once data came."""
    sock.settimeout(POLL_S)
    while not stop.is_set():
        try:
            data = sock.recv(READ_BYTES)
        except TimeoutError:
            continue
        if not data:
            return
        src.backoff.reset()  # the peer delivers: a later loss starts from the first delay
        src.counts.bytes += len(data)
        on_data(data, False)


class TcpClientSource(Source):
    """A TCP connection to a server (how rig data acquisition systems serve WITS)."""

    def __init__(self, host: str, port: int) -> None:
        super().__init__()
        self.host, self.port = host, int(port)

    def describe(self) -> str:
        return f"tcp {self.host}:{self.port}"

    def run(self, stop: threading.Event, on_data: OnData, on_end: OnEnd) -> None:
        while not stop.is_set():
            try:
                sock = socket.create_connection((self.host, self.port), CONNECT_TIMEOUT_S)
            except OSError as exc:
                self._fail(exc, stop)
                continue
            self.counts.connects += 1
            self.counts.connected = True
            try:
                _read_stream(sock, self, stop, on_data)
                if stop.is_set():
                    return
                self.counts.last_error = "peer closed the connection"
            except OSError as exc:
                self.counts.last_error = f"{type(exc).__name__}: {exc}"[:200]
            finally:
                sock.close()
                on_end()
            self.counts.disconnects += 1
            self.counts.connected = False
            stop.wait(self.backoff.next())


class TcpListenSource(Source):
    """A TCP listener on ``host:port`` serving one sender at a time (bound at construction)."""

    def __init__(self, host: str, port: int) -> None:
        super().__init__()
        self.server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.server.bind((host, port))
        self.server.listen(4)
        self.server.settimeout(POLL_S)
        self.address = self.server.getsockname()[:2]

    def describe(self) -> str:
        return f"tcp listen {self.address[0]}:{self.address[1]}"

    def run(self, stop: threading.Event, on_data: OnData, on_end: OnEnd) -> None:
        try:
            while not stop.is_set():
                try:
                    sock, _ = self.server.accept()
                except TimeoutError:
                    continue
                except OSError as exc:
                    self._fail(exc, stop)
                    continue
                self.counts.connects += 1
                self.counts.connected = True
                try:
                    _read_stream(sock, self, stop, on_data)
                except OSError as exc:
                    self.counts.last_error = f"{type(exc).__name__}: {exc}"[:200]
                finally:
                    sock.close()
                    on_end()
                self.counts.disconnects += 1
                self.counts.connected = False
        finally:
            self.server.close()


class SerialSource(Source):
    """A serial device (or any pyserial URL, e.g. ``socket://host:port``), reopened with
    back-off when it fails or vanishes."""

    def __init__(self, device: str, baud: int) -> None:
        super().__init__()
        self.device, self.baud = device, int(baud)

    def describe(self) -> str:
        return f"serial {self.device} {self.baud} Bd"

    def run(self, stop: threading.Event, on_data: OnData, on_end: OnEnd) -> None:
        while not stop.is_set():
            try:
                port = serial.serial_for_url(self.device, baudrate=self.baud, timeout=POLL_S)
            except (serial.SerialException, OSError, ValueError) as exc:
                self._fail(exc, stop)
                continue
            self.counts.connects += 1
            self.counts.connected = True
            try:
                while not stop.is_set():
                    # what is waiting (at least one byte, or nothing after the timeout):
                    # a large read would wait for all of it, and lose it if the port fails
                    data = port.read(min(READ_BYTES, max(1, port.in_waiting)))
                    if data:
                        self.backoff.reset()
                        self.counts.bytes += len(data)
                        on_data(data, False)
                    elif not port.is_open:
                        break
            except (serial.SerialException, OSError) as exc:
                self.counts.last_error = f"{type(exc).__name__}: {exc}"[:200]
            finally:
                try:
                    port.close()
                except (serial.SerialException, OSError):
                    pass
                on_end()
            if stop.is_set():
                return
            self.counts.disconnects += 1
            self.counts.connected = False
            stop.wait(self.backoff.next())
