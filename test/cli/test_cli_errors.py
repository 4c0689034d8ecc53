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
    "missing file": (["static", "no/such/case.yaml"], "does not exist"),
    "unknown key": (["static", CASE, "--set", "riser.colour=red"], "unknown key riser.colour"),
    "negative thickness": (["static", CASE, "--set", "riser.wall_thickness=-0.01"],
                           "riser.wall_thickness"),
    "gap <= 0": (["modes", CASE, "--set", "drillstring.outer_diameter=0.5"], "annulus gap"),
    "NaN": (["simulate", CASE, "--set", "environment.wave.height=nan"], "NaN"),
    "bad --set syntax": (["static", CASE, "--set", "water_depth"], "key=value"),
    "window > duration": (["simulate", CASE, "--duration-periods", "2", "--window-periods", "3"],
                          "window_periods"),
    "negative duration": (["simulate", CASE, "--duration-periods", "-1"],
                          "duration_periods"),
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
        "drillriser static: error: case file missing.yaml does not exist"]
