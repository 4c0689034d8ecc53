"""A small progress bar for time-domain runs, drawn on stderr when it is a terminal.

    bar = ProgressBar(time_step=0.1, label="simulate")
    simulate(case, progress=bar)      # called as bar(done_steps, total_steps)
    bar.close()                       # final one-line summary

On a terminal the bar is redrawn in place at most ``1 / min_interval`` times per second and
shows steps done / total, simulated time, the estimated time to completion and the
real-time factor (simulated seconds per wall-clock second). When the stream is not a
terminal nothing is drawn (or, with ``log_interval``, one plain line every so many seconds);
:meth:`ProgressBar.close` still prints one summary line.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import TextIO

#: Shortest interval between two redraws [s] (at most 10 updates per second).
MIN_REDRAW_INTERVAL = 0.1
#: Width of the bar itself [characters].
BAR_WIDTH = 24


def format_duration(seconds: float) -> str:
    """``seconds`` [s] as ``m:ss`` or ``h:mm:ss``; ``--:--`` when unknown."""
    if not (seconds >= 0) or seconds == float("inf"):
        return "--:--"
    s = int(round(seconds))
    h, rem = divmod(s, 3600)
    m, sec = divmod(rem, 60)
    return f"{h}:{m:02d}:{sec:02d}" if h else f"{m}:{sec:02d}"


class ProgressBar:
    """Progress of a stepped run; callable as ``progress(done_steps, total_steps)``.

    Parameters
    ----------
    time_step
        Simulated time per step [s], to show simulated time and the real-time factor.
    label
        Text in front of the bar (e.g. the command name).
    stream
        Where to draw (default ``sys.stderr``); drawing happens only if ``stream.isatty()``.
    min_interval
        Shortest interval between redraws [s].
    clock
        Wall clock [s] (``time.perf_counter``; replaceable for tests).
    log_interval
        Off a terminal, write the bar's text as a plain line every this many seconds of wall
        clock (for long runs whose stderr goes to a log); None (default): nothing until
        :meth:`close`.
    """

    def __init__(self, time_step: float, label: str = "", stream: TextIO | None = None,
                 min_interval: float = MIN_REDRAW_INTERVAL,
                 clock: Callable[[], float] = time.perf_counter,
                 log_interval: float | None = None) -> None:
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
        self._last_draw = -float("inf")
        self._drawn = False
        self._width = 0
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
        """Record that ``done`` of ``total`` steps are finished; redraw if it is time."""
        self.done, self.total = int(done), int(total)
        if not self.tty:
            if self.log_interval is not None and self.done < self.total:
                now = self.clock()
                if now - self._last_log >= self.log_interval:
                    self._last_log = now
                    self.stream.write(self.line(now - self.start) + "\n")
                    self.stream.flush()
            return
        now = self.clock()
        if now - self._last_draw >= self.min_interval or self.done >= self.total:
            self._last_draw = now
            self._draw(self.line(now - self.start))

    def line(self, elapsed: float | None = None) -> str:
        """The bar's text for the current state."""
        el = self.elapsed if elapsed is None else elapsed
        frac = self.done / self.total if self.total > 0 else 0.0
        filled = int(round(frac * BAR_WIDTH))
        bar = "#" * filled + "-" * (BAR_WIDTH - filled)
        head = f"{self.label} " if self.label else ""
        rtf = self.real_time_factor(el)
        rtf_text = f"{rtf:.1f}x" if rtf != float("inf") else "--"
        return (f"{head}[{bar}] {100 * frac:3.0f}% {self.done}/{self.total} steps  "
                f"t = {self.simulated:.1f}/{self.total * self.time_step:.1f} s  "
                f"ETA {format_duration(self.eta(el))}  {rtf_text} real time")

    def _draw(self, text: str) -> None:
        pad = " " * max(0, self._width - len(text))
        self.stream.write("\r" + text + pad)
        self.stream.flush()
        self._width = len(text)
        self._drawn = True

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

        With ``summary=False`` (a failed run) no summary is printed; on a terminal the bar's
        line is ended so that a following message starts on a fresh line.
        """
        if self.closed:
            return
        self.closed = True
        if not summary:
            if self.tty and self._drawn:
                self.stream.write("\n")
                self.stream.flush()
            return
        text = self.summary()
        if self.tty and self._drawn:
            pad = " " * max(0, self._width - len(text))
            self.stream.write("\r" + text + pad + "\n")
        else:
            self.stream.write(text + "\n")
        self.stream.flush()
