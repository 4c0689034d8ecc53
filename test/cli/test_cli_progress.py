"""The progress bar: throttled redraws on a terminal, one summary line otherwise."""

from __future__ import annotations

import io

import pytest

from drillriser_ros.io.progress import ProgressBar, format_duration


class FakeTTY(io.StringIO):
    def isatty(self) -> bool:
        return True


class Clock:
    """A wall clock advanced by hand [s]."""

    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def test_terminal_bar_is_throttled_and_informative():
    stream, clock = FakeTTY(), Clock()
    bar = ProgressBar(0.1, label="simulate", stream=stream, clock=clock)
    total = 1000
    for done in range(1, total + 1):
        clock.t += 0.002  # 2 ms per step: 500 steps per second of wall clock
        bar(done, total)
    # 2 s of wall clock at most 10 redraws per second, plus the final one
    redraws = stream.getvalue().count("\r")
    assert 2 <= redraws <= 2 * 10 + 1
    last = stream.getvalue().split("\r")[-1]
    assert "1000/1000 steps" in last
    assert "t = 100.0/100.0 s" in last
    assert "ETA 0:00" in last
    assert "50.0x real time" in last  # 100 s simulated in 2 s
    bar.close()
    text = stream.getvalue()
    assert text.endswith("\n")
    assert text.split("\r")[-1].startswith(
        "simulate: 1000 steps, 100.0 s simulated in 2.0 s wall clock (50.0x real time)")


def test_eta_midway():
    stream, clock = FakeTTY(), Clock()
    bar = ProgressBar(0.1, stream=stream, clock=clock)
    clock.t += 10.0
    bar(250, 1000)
    assert bar.eta() == pytest.approx(30.0)
    assert "ETA 0:30" in stream.getvalue()
    assert "25%" in stream.getvalue()


def test_not_a_terminal_prints_only_the_summary():
    stream, clock = io.StringIO(), Clock()
    bar = ProgressBar(0.5, label="run", stream=stream, clock=clock)
    for done in range(1, 101):
        clock.t += 0.5
        bar(done, 100)
    assert stream.getvalue() == ""
    bar.close()
    bar.close()  # idempotent
    assert stream.getvalue() == "run: 100 steps, 50.0 s simulated in 50.0 s wall clock " \
                                "(1.0x real time)\n"


def test_format_duration():
    assert format_duration(0) == "0:00"
    assert format_duration(75.4) == "1:15"
    assert format_duration(3725) == "1:02:05"
    assert format_duration(float("inf")) == "--:--"


def test_failed_run_prints_no_summary():
    plain, tty, clock = io.StringIO(), FakeTTY(), Clock()
    for stream in (plain, tty):
        bar = ProgressBar(0.1, stream=stream, clock=clock)
        clock.t += 1.0
        bar(5, 10)
        bar.close(summary=False)
    assert plain.getvalue() == ""
    assert tty.getvalue().startswith("\r[") and tty.getvalue().endswith("\n")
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
