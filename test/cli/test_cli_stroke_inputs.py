"""Bad stroke, margin and capacity values end a command with one line naming the key and its
range (exit 2), before anything is written."""

from __future__ import annotations

import pytest
from cli_helpers import CASE, run_cli


@pytest.mark.parametrize("key, value, text", [
    ("stroke.telescopic_joint", "0", "is out of range (0, 100] m"),
    ("stroke.tensioner", "-1", "is out of range (0, 100] m"),
    ("stroke.telescopic_joint", "nan", ": NaN is not allowed (allowed: (0, 100] m)"),
    ("stroke.margin", "-0.1", "is out of range [0, 50] m"),
    ("stroke.margin", "10", "stroke.margin = 10 m must be below half the shorter stroke "
                            "(9.906 m)"),
    ("stack.wellhead_capacity", "0", "is out of range (0, 1e+10] N m"),
    ("stack.lmrp_connector_capacity", "NaN", ": NaN is not allowed (allowed: (0, 1e+10] N m)"),
    ("vessel.heave_amplitude", "-1", "is out of range [0, 50] m"),
])
@pytest.mark.parametrize("command", ["static", "watch-circle"])
def test_bad_stroke_or_capacity_is_one_line(tmp_path, capsys, command, key, value, text):
    out = tmp_path / "out"
    code, _, err = run_cli(capsys, command, CASE, "--set", f"{key}={value}", "--out", out)
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and f"--set {key}={value}" in lines[0] and text in lines[0], err
    assert not out.exists() or not any(out.iterdir())
