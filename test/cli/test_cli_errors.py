"""Bad input ends with exit code 2 and one line on stderr; engine failures with exit code 1."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from cli_helpers import CASE, COARSE, ROOT, run_cli

from drillriser_ros.commands import simulate as simulate_cmd
from drillriser_ros.engine.integrator import StepFailed

BAD = {
    "missing file": (["static", "no/such/case.yaml"], "no such file: no/such/case.yaml"),
    "unknown key": (["static", CASE, "--set", "riser.colour=red"], "unknown key riser.colour"),
    "negative thickness": (["static", CASE, "--set", "riser.wall_thickness=-0.01"],
                           "riser.wall_thickness"),
    "gap <= 0": (["modes", CASE, "--set", "drillstring.outer_diameter=0.5"], "annulus gap"),
    "NaN": (["simulate", CASE, "--set", "environment.wave.height=nan"], "NaN"),
    "bad --set syntax": (["static", CASE, "--set", "water_depth"], "key=value"),
    "window > duration": (["simulate", CASE, "--duration-periods", "2", "--window-periods", "3"],
                          "window_periods"),
    "negative duration": (["simulate", CASE, "--duration-periods", "-1"],
                          "--duration-periods -1 is out of range"),
    "mode count": (["modes", CASE, "--count", "0"], "--count"),
    "compare without drillstring": (["simulate", CASE, "--set", "drillstring.enabled=false",
                                     "--compare-riser-alone"], "--compare-riser-alone"),
}


@pytest.mark.parametrize("argv, message", list(BAD.values()), ids=list(BAD))
def test_bad_input_gives_one_line_and_exit_2(argv, message, tmp_path, capsys):
    code, stdout, stderr = run_cli(capsys, *argv, "--out", tmp_path / "out")
    assert code == 2
    lines = stderr.splitlines()
    assert len(lines) == 1, stderr
    assert lines[0].startswith(f"drillriser {argv[0]}: error: ")
    assert message in lines[0]
    assert "Traceback" not in stderr


@pytest.mark.parametrize("command", ["static", "simulate", "modes"])
def test_out_not_writable(command, tmp_path, capsys):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a directory")
    for out in (blocker, blocker / "sub"):
        code, _, stderr = run_cli(capsys, command, CASE, *COARSE, "--out", out)
        assert code == 2
        assert len(stderr.splitlines()) == 1 and "--out" in stderr
        assert "Traceback" not in stderr


def test_engine_failure_gives_one_line_and_exit_1(tmp_path, capsys, monkeypatch):
    def failing(*args, **kwargs):
        raise StepFailed("Newton did not converge at t = 0.100 s")

    monkeypatch.setattr(simulate_cmd, "simulate", failing)
    code, _, stderr = run_cli(capsys, "simulate", CASE, *COARSE, "--out", tmp_path / "o")
    assert code == 1
    assert stderr.splitlines() == [
        "drillriser simulate: engine failure: Newton did not converge at t = 0.100 s"]


def _console() -> list[str]:
    """The installed ``drillriser`` script next to this interpreter, else ``python -m``."""
    script = Path(sys.executable).parent / "drillriser"
    return [str(script)] if script.is_file() else [sys.executable, "-m", "drillriser_ros.cli"]


def test_console_script(tmp_path):
    env = dict(os.environ)
    res = subprocess.run([*_console(), "--help"], capture_output=True, text=True, env=env,
                         cwd=ROOT, timeout=120)
    assert res.returncode == 0
    for name in ("static", "simulate", "modes"):
        assert name in res.stdout
    res = subprocess.run([*_console(), "static", "missing.yaml", "--out", str(tmp_path)],
                         capture_output=True, text=True, env=env, cwd=ROOT, timeout=120)
    assert res.returncode == 2
    assert res.stderr.strip().splitlines() == [
        "drillriser static: error: no such file: missing.yaml"]


#: Exactly the one line a user gets (after ``drillriser CMD: error: ``).
EXACT = {
    "misspelt --set key": (
        ["static", CASE, "--set", "riser.top_tenson_ratio=1.3", "--out", "{tmp}"],
        "--set riser.top_tenson_ratio=1.3: unknown key riser.top_tenson_ratio; did you mean "
        "riser.top_tension_ratio?"),
    "misspelt nested key": (
        ["simulate", CASE, "--set", "environment.wave.heigth=4", "--out", "{tmp}"],
        "--set environment.wave.heigth=4: unknown key environment.wave.heigth; did you mean "
        "environment.wave.height?"),
    "misspelt watch-circle key": (
        ["watch-circle", CASE, "--set", "riser.wal_thickness=0.02", "--out", "{tmp}"],
        "--set riser.wal_thickness=0.02: unknown key riser.wal_thickness; did you mean "
        "riser.wall_thickness?"),
    "flag out of range": (["simulate", CASE, "--duration-periods", "0", "--out", "{tmp}"],
                          "--duration-periods 0 is out of range (0, 1e+06]"),
    "--set out of range, dimensionless": (
        ["static", CASE, "--set", "riser.top_tension_ratio=11", "--out", "{tmp}"],
        "--set riser.top_tension_ratio=11 is out of range [0, 10]"),
    "--set out of range, with a unit": (
        ["static", CASE, "--set", "riser.wall_thickness=2", "--out", "{tmp}"],
        "--set riser.wall_thickness=2 is out of range (0, 1] m"),
    "flags against each other": (
        ["simulate", CASE, "--duration-periods", "2", "--window-periods", "3", "--out", "{tmp}"],
        "--duration-periods 2 --window-periods 3: time.window_periods = 3 must not exceed "
        "time.duration_periods = 2"),
    "missing case file": (["static", "missing.yaml", "--out", "{tmp}"],
                          "no such file: missing.yaml"),
    "missing recording (replay)": (["replay", "missing.mcap", "--out", "{tmp}/x.mcap"],
                                   "no such file: missing.mcap"),
    "missing recording (mcap-info)": (["mcap-info", "missing.mcap"],
                                      "no such file: missing.mcap"),
}


@pytest.mark.parametrize("argv, line", list(EXACT.values()), ids=list(EXACT))
def test_error_is_one_line_blaming_what_the_user_typed(argv, line, tmp_path, capsys):
    argv = [str(a).replace("{tmp}", str(tmp_path / "out")) for a in argv]
    code, stdout, stderr = run_cli(capsys, *argv)
    assert code == 2
    assert stderr.splitlines() == [f"drillriser {argv[0]}: error: {line}"]
    assert str(CASE) not in stderr  # a --set or flag error is not the case file's fault
    assert not (tmp_path / "out").exists()  # refused before anything was written


def test_missing_recording_as_a_user_runs_it(tmp_path):
    res = subprocess.run([*_console(), "replay", "missing.mcap", "--out",
                          str(tmp_path / "x.mcap")],
                         capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert res.returncode == 2
    assert res.stderr.splitlines() == ["drillriser replay: error: no such file: missing.mcap"]


def test_no_range_is_followed_by_a_stray_unit():
    """A dimensionless range ends with its bracket ("[0, 10]", never "[0, 10] -")."""
    from drillriser_ros.case.schema import field_info

    for key, unit, rng, _ in field_info():
        assert not rng.endswith(" -"), (key, rng)
        assert rng.endswith("]") == (unit == "-"), (key, rng)
