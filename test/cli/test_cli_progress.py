"""The progress bar: a throttled tqdm bar on a terminal, plain lines at an interval in a log."""

from __future__ import annotations

import io

import pytest

from drillriser_ros.io.progress import LOG_INTERVAL, ProgressBar, format_duration


class FakeTTY(io.StringIO):
    def isatty(self) -> bool:
        return True


class Clock:
    """A wall clock advanced by hand [s]."""

    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def _redraws(text: str) -> int:
    return text.count("\r")


def test_terminal_bar_is_throttled_by_min_interval():
    """1000 steps in far less than an hour: with ``min_interval`` = 1 h the bar is drawn
    once at the start and once at the end; with 0 every step redraws it."""
    slow, fast = FakeTTY(), FakeTTY()
    for stream, interval in ((slow, 3600.0), (fast, 0.0)):
        bar = ProgressBar(0.1, label="simulate", stream=stream, min_interval=interval)
        for done in range(1, 1001):
            bar(done, 1000)
        bar.close()
    assert _redraws(slow.getvalue()) <= 4
    assert _redraws(fast.getvalue()) >= 1000


def test_terminal_bar_is_informative_and_replaced_by_the_summary():
    stream = FakeTTY()
    bar = ProgressBar(0.1, label="simulate", stream=stream, min_interval=0.0)
    for done in range(1, 1001):
        bar(done, 1000)
    drawn = stream.getvalue().split("\r")
    last = next(s for s in reversed(drawn) if "steps" in s)
    assert last.startswith("simulate [" + "#" * 24 + "] 100% 1000/1000 steps")
    assert "t = 100.0/100.0 s" in last
    assert "ETA 0:00" in last and "x real time" in last
    bar.close()
    text = stream.getvalue()
    assert text.endswith("\n")
    summary = text.splitlines()[-1].split("\r")[-1]
    assert summary.startswith("simulate: 1000 steps, 100.0 s simulated in ")
    assert summary.endswith("x real time)")


def test_line_midway_has_eta_and_real_time_factor():
    stream, clock = io.StringIO(), Clock()
    bar = ProgressBar(0.1, stream=stream, clock=clock, log_interval=None)
    clock.t += 10.0
    bar(250, 1000)
    assert bar.eta() == pytest.approx(30.0)
    line = bar.line()
    assert " 25% 250/1000 steps" in line
    assert "t = 25.0/100.0 s" in line
    assert "ETA 0:30" in line and "2.5x real time" in line


def test_without_log_interval_a_log_gets_only_the_summary():
    stream, clock = io.StringIO(), Clock()
    bar = ProgressBar(0.5, label="run", stream=stream, clock=clock, log_interval=None)
    for done in range(1, 101):
        clock.t += 0.5
        bar(done, 100)
    assert stream.getvalue() == ""
    bar.close()
    bar.close()  # idempotent
    assert stream.getvalue() == "run: 100 steps, 50.0 s simulated in 50.0 s wall clock " \
                                "(1.0x real time)\n"


def test_a_log_gets_a_plain_line_every_few_seconds_by_default():
    """``make demo`` (stderr not a terminal): a 36 s run shows progress in the log."""
    stream, clock = io.StringIO(), Clock()
    bar = ProgressBar(0.1, label="simulate", stream=stream, clock=clock)
    for done in range(1, 1801):
        clock.t += 0.02  # 36 s of wall clock in all
        bar(done, 1800)
    bar.close()
    lines = stream.getvalue().splitlines()
    assert "\r" not in stream.getvalue()
    assert len(lines) == int(36 // LOG_INTERVAL) + 1  # every LOG_INTERVAL, then the summary
    assert all(s.startswith("simulate [") and "/1800 steps" in s for s in lines[:-1])
    assert lines[-1].startswith("simulate: 1800 steps, 180.0 s simulated in 36.0 s")


def test_format_duration():
    assert format_duration(0) == "0:00"
    assert format_duration(75.4) == "1:15"
    assert format_duration(3725) == "1:02:05"
    assert format_duration(float("inf")) == "--:--"


def test_failed_run_prints_no_summary():
    plain, tty, clock = io.StringIO(), FakeTTY(), Clock()
    for stream in (plain, tty):
        bar = ProgressBar(0.1, stream=stream, clock=clock, min_interval=0.0)
        clock.t += 1.0
        bar(5, 10)
        bar.close(summary=False)
    assert plain.getvalue() == ""
    # the bar stays on the terminal and its line is ended
    assert tty.getvalue().startswith("\r[") and tty.getvalue().endswith("\n")
    assert "5/10 steps" in tty.getvalue()
    assert "steps, " not in tty.getvalue()


def test_not_a_terminal_with_log_interval_prints_plain_lines_at_that_interval():
    """A long run whose stderr goes to a log: one plain line (no carriage return) per
    ``log_interval`` of wall clock, then the summary."""
    stream, clock = io.StringIO(), Clock()
    bar = ProgressBar(0.1, label="replay", stream=stream, clock=clock, log_interval=10.0)
    for done in range(1, 3601):
        clock.t += 1 / 64  # exact in binary: 56.25 s of wall clock in all
        bar(done, 3600)
    bar.close()
    lines = stream.getvalue().splitlines()
    assert "\r" not in stream.getvalue()
    assert len(lines) == 5 + 1  # at 10, 20, 30, 40, 50 s, then the summary
    assert lines[0].startswith("replay [") and "640/3600 steps" in lines[0]
    assert "6.4x real time" in lines[0]
    assert lines[-1].startswith("replay: 3600 steps, 360.0 s simulated in 56.2 s")


def test_a_terminal_that_reports_no_width_still_gets_the_bar():
    """A pseudo-terminal of 0 columns (some CI runners, `docker run -t`): tqdm would draw an
    empty line; the bar falls back to a fixed width."""
    import os
    import pty
    import select

    master, slave = pty.openpty()  # a fresh pty reports 0 x 0
    with os.fdopen(slave, "w") as stream:
        bar = ProgressBar(0.1, label="simulate", stream=stream, min_interval=3600.0)
        assert bar.tty
        for done in range(1, 101):
            bar(done, 100)
        bar.close()
    chunks = []  # one read returns what the pty holds at that moment: read to the end
    while select.select([master], [], [], 2.0)[0]:
        try:
            data = os.read(master, 65536)
        except OSError:  # the slave side is closed and drained
            break
        if not data:
            break
        chunks.append(data)
    text = b"".join(chunks).decode()
    os.close(master)
    assert "simulate [" in text and "0/100 steps" in text
    assert "simulate: 100 steps, 10.0 s simulated in " in text
