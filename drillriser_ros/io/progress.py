"""Progress of time-domain runs on stderr: a tqdm bar on a terminal, plain lines in a log.

    bar = ProgressBar(time_step=0.1, label="simulate")
    simulate(case, progress=bar)      # called as bar(done_steps, total_steps)
    bar.close()                       # final one-line summary

On a terminal, :mod:`tqdm` redraws the bar in place at most ``1 / min_interval`` times per
second; it shows steps done / total, simulated time, the estimated time to completion and
the real-time factor (simulated seconds per wall-clock second). When the stream is not a
terminal (``make demo``, a CI log, ``2> run.log``), the same text is written as a plain line
every ``log_interval`` seconds, so a log shows the run moving. :meth:`ProgressBar.close`
replaces the bar by (or, in a log, adds) one summary line.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable
from typing import Any, TextIO

from tqdm import tqdm

#: Shortest interval between two redraws on a terminal [s] (at most 10 per second).
MIN_REDRAW_INTERVAL = 0.1
#: Off a terminal, one plain progress line every this many seconds of wall clock [s].
LOG_INTERVAL = 5.0
#: Line width on a terminal that reports no width [characters].
UNKNOWN_WIDTH = 160
#: Width of the bar itself [characters].
BAR_WIDTH = 24
#: The bar's text; ``sim`` and ``rtf`` are filled in by :class:`ProgressBar`.
BAR_FORMAT = ("{desc}[{bar:" + str(BAR_WIDTH) + "}] {percentage:3.0f}% {n}/{total} steps  "
              "t = {sim}  ETA {eta}  {rtf} real time")


def format_duration(seconds: float) -> str:
    """``seconds`` [s] as ``m:ss`` or ``h:mm:ss``; ``--:--`` when unknown."""
    if not (seconds >= 0) or seconds == float("inf"):
        return "--:--"
    s = int(round(seconds))
    h, rem = divmod(s, 3600)
    m, sec = divmod(rem, 60)
    return f"{h}:{m:02d}:{sec:02d}" if h else f"{m}:{sec:02d}"


def _columns(stream: TextIO) -> int:
    """Width of the terminal behind ``stream`` [characters]; 0 when it reports none."""
    try:
        return os.get_terminal_size(stream.fileno()).columns
    except (AttributeError, OSError, ValueError):
        return 0


def _rtf_text(simulated: float, elapsed: float) -> str:
    return f"{simulated / elapsed:.1f}x" if elapsed > 0 else "--"


def _fields(n: int, total: int, elapsed: float, time_step: float) -> dict[str, str]:
    """The bar's own fields: simulated time, ETA and real-time factor."""
    eta = elapsed * (total - n) / n if n > 0 else float("inf")
    return {"sim": f"{n * time_step:.1f}/{total * time_step:.1f} s",
            "eta": format_duration(eta), "rtf": _rtf_text(n * time_step, elapsed)}


class _StepBar(tqdm):  # type: ignore[misc,type-arg]
    """tqdm with the simulated time and the real-time factor in its text."""

    def __init__(self, *args: Any, time_step: float = 0.0, **kwargs: Any) -> None:
        self.time_step = time_step  # before tqdm draws the first frame
        super().__init__(*args, **kwargs)

    @property
    def format_dict(self) -> dict[str, Any]:
        d = super().format_dict
        d.update(_fields(int(d["n"]), int(d["total"] or 0), float(d["elapsed"]),
                         self.time_step))
        return d


class ProgressBar:
    """Progress of a stepped run; callable as ``progress(done_steps, total_steps)``.

    Parameters
    ----------
    time_step
        Simulated time per step [s], to show simulated time and the real-time factor.
    label
        Text in front of the bar (e.g. the command name).
    stream
        Where to write (default ``sys.stderr``); a tqdm bar if ``stream.isatty()``.
    min_interval
        Shortest interval between redraws on a terminal [s].
    clock
        Wall clock of the plain lines and the summary [s] (``time.perf_counter``;
        replaceable for tests).
    log_interval
        Off a terminal, one plain line every this many seconds of wall clock [s]; None: no
        lines, only the summary.
    """

    def __init__(self, time_step: float, label: str = "", stream: TextIO | None = None,
                 min_interval: float = MIN_REDRAW_INTERVAL,
                 clock: Callable[[], float] = time.perf_counter,
                 log_interval: float | None = LOG_INTERVAL) -> None:
        self.time_step = float(time_step)
        self.label = label
        self.stream = sys.stderr if stream is None else stream
        self.min_interval = float(min_interval)
        self.clock = clock
        isatty = getattr(self.stream, "isatty", None)
        self.tty = bool(isatty()) if callable(isatty) else False
        self.log_interval = None if log_interval is None else float(log_interval)
        self.start = clock()
        self._last_log = self.start
        self.done = 0
        self.total = 0
        self._bar: _StepBar | None = None
        self.closed = False

    # ------------------------------------------------------------------ figures
    @property
    def elapsed(self) -> float:
        """Wall-clock time since the bar was created [s]."""
        return self.clock() - self.start

    @property
    def simulated(self) -> float:
        """Simulated time of the steps done so far [s]."""
        return self.done * self.time_step

    def real_time_factor(self, elapsed: float | None = None) -> float:
        """Simulated seconds per wall-clock second [-] (inf before any wall time passed)."""
        el = self.elapsed if elapsed is None else elapsed
        return self.simulated / el if el > 0 else float("inf")

    def eta(self, elapsed: float | None = None) -> float:
        """Estimated wall-clock time to completion [s] (inf before the first step)."""
        el = self.elapsed if elapsed is None else elapsed
        if self.done <= 0:
            return float("inf")
        return el * (self.total - self.done) / self.done

    # ------------------------------------------------------------------ drawing
    def __call__(self, done: int, total: int) -> None:
        """Record that ``done`` of ``total`` steps are finished; draw if it is time."""
        self.done, self.total = int(done), int(total)
        if self.tty:
            bar = self._bar
            if bar is None:
                bar = self._bar = self._open_bar()
            if bar.total != self.total:
                bar.total = self.total
            bar.update(self.done - bar.n)
            return
        if self.log_interval is not None and self.done < self.total:
            now = self.clock()
            if now - self._last_log >= self.log_interval:
                self._last_log = now
                self.stream.write(self.line(now - self.start) + "\n")
                self.stream.flush()

    def _open_bar(self) -> _StepBar:
        # follow the terminal's width; a terminal that reports none (a pty of 0 columns)
        # would make tqdm draw nothing
        width = {"dynamic_ncols": True} if _columns(self.stream) > 0 else \
            {"ncols": UNKNOWN_WIDTH}
        bar = _StepBar(total=self.total, desc=f"{self.label} " if self.label else "",
                       file=self.stream, mininterval=self.min_interval, miniters=1,
                       bar_format=BAR_FORMAT, ascii=" #", leave=False,
                       time_step=self.time_step, **width)
        return bar

    def line(self, elapsed: float | None = None) -> str:
        """The bar's text for the current state (what a log gets as one line)."""
        el = self.elapsed if elapsed is None else elapsed
        return tqdm.format_meter(self.done, self.total, el, ascii=" #",
                                 prefix=f"{self.label} " if self.label else "",
                                 bar_format=BAR_FORMAT,
                                 **_fields(self.done, self.total, el, self.time_step))

    def summary(self, elapsed: float | None = None) -> str:
        """One-line summary: steps, simulated time, wall time, real-time factor."""
        el = self.elapsed if elapsed is None else elapsed
        head = f"{self.label}: " if self.label else ""
        rtf = self.real_time_factor(el)
        rtf_text = f"{rtf:.1f}x real time" if rtf != float("inf") else "real time factor n/a"
        return (f"{head}{self.done} steps, {self.simulated:.1f} s simulated in "
                f"{el:.1f} s wall clock ({rtf_text})")

    def close(self, summary: bool = True) -> None:
        """Replace the bar by (or, off a terminal, just print) the one-line summary.

        With ``summary=False`` (a failed run) no summary is printed; on a terminal the bar
        stays, so that the following message starts on a fresh line below it.
        """
        if self.closed:
            return
        self.closed = True
        elapsed = self.elapsed
        if self._bar is not None:
            self._bar.leave = not summary
            self._bar.close()
        if summary:
            self.stream.write(self.summary(elapsed) + "\n")
            self.stream.flush()
