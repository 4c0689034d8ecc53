"""A CPU wake-up latency request held for the life of the live twin (Linux PM QoS).

The live engine steps once per model step of the clock (every 0.1 s for the paper case) and
sleeps in between. While it sleeps its core goes idle; on a machine whose idle states are
deep (a bare-metal CPU's C-states) or whose idle vCPU is handed back to the host (a virtual
machine), the step after the sleep runs slower than the same step taken back to back:
1.5-2.4 times here (docs/model.md, design notes, "Paced steps cost more"). Linux lets a
process ask that no core enters an idle state slower to leave than a given latency: it
writes the latency in microseconds to ``/dev/cpu_dma_latency`` and keeps the file open; the
request ends when the file is closed (or the process ends). ``tuned``'s latency-performance
profile and ``cyclictest`` use the same request.

The request applies to the whole machine and costs power, so the node makes it only when
asked (``solver.cpu_latency_us`` >= 0) and reports in the ``solver`` status whether it holds
it. Writing the device needs root or a udev rule that gives the node's user write access.
No ROS imports.
"""

from __future__ import annotations

import os
import struct

#: The kernel's PM QoS CPU latency device.
DEVICE = "/dev/cpu_dma_latency"
#: Largest accepted request [µs] (the kernel's own default, "no constraint", is 2e9 µs).
MAX_US = 1_000_000


class CpuLatencyRequest:
    """Holds a CPU wake-up latency request of ``microseconds`` [µs] while open.

    ``microseconds`` < 0 makes no request (the machine's idle states are left alone).
    :meth:`open` returns None when the request is held, else why not (the node logs it and
    runs on). ``path`` is the device (another path only for tests).
    """

    def __init__(self, microseconds: int, path: str | None = None) -> None:
        if not isinstance(microseconds, int) or isinstance(microseconds, bool):
            raise TypeError(f"microseconds must be an int, got {microseconds!r}")
        if microseconds > MAX_US:
            raise ValueError(f"cpu latency request {microseconds} µs above {MAX_US} µs")
        self.microseconds = microseconds
        self.path = DEVICE if path is None else path
        self._fd: int | None = None
        #: Why the request is not held (None while held or not asked for).
        self.problem: str | None = None

    @property
    def asked(self) -> bool:
        """Whether a request was asked for (``microseconds`` >= 0)."""
        return self.microseconds >= 0

    @property
    def held(self) -> bool:
        """Whether the request is in force (the device open with the value written)."""
        return self._fd is not None

    def open(self) -> str | None:
        """Make the request (idempotent). None when held or not asked for, else the reason."""
        if not self.asked or self._fd is not None:
            return None
        try:
            fd = os.open(self.path, os.O_WRONLY)
        except OSError as exc:
            self.problem = f"cannot open {self.path}: {exc.strerror or exc}"
            return self.problem
        try:  # the device takes a native 32-bit integer
            written = os.write(fd, struct.pack("=i", self.microseconds))
        except OSError as exc:
            os.close(fd)
            self.problem = f"cannot write {self.path}: {exc.strerror or exc}"
            return self.problem
        if written != 4:
            os.close(fd)
            self.problem = f"short write to {self.path} ({written} of 4 bytes)"
            return self.problem
        self._fd = fd
        self.problem = None
        return None

    def close(self) -> None:
        """End the request (idempotent)."""
        fd, self._fd = self._fd, None
        if fd is not None:
            os.close(fd)

    def describe(self) -> str:
        """One line for the ``solver`` status: ``off``, ``N us held`` or why not held."""
        if not self.asked:
            return "off"
        if self.held:
            return f"{self.microseconds} us held"
        return f"{self.microseconds} us not held: {self.problem or 'not opened'}"

    def __enter__(self) -> CpuLatencyRequest:
        self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
