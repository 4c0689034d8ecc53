"""Case files that cannot hurt: each hostile file ends the command with one line naming the
file and the reason, exit code 2, no traceback, before anything big is built.

The alias bombs are the 2.5 KB "billion laughs" chains (10 levels of 10 aliases:
1e10 leaves if expanded); the strict reader refuses the first anchor, so they cost a parse.
"""

from __future__ import annotations

import pytest
from cli_helpers import CASE, run_cli

from drillriser_ros.io import safe_yaml


def _bomb(key_path: list[str]) -> str:
    """A billion-laughs chain as the value of ``key_path`` (e.g. ["water_depth"])."""
    lines = ['a0: &a0 "lol"']
    for i in range(1, 10):
        refs = ", ".join([f"*a{i - 1}"] * 10)
        lines.append(f"a{i}: &a{i} [{refs}]")
    # the chain hangs under the known key; the helper keys sit inside the same value
    body = "\n".join("  " * len(key_path) + ln for ln in lines)
    head = "".join("  " * i + f"{k}:\n" for i, k in enumerate(key_path))
    return head + body + "\n"


HOSTILE = {
    "alias bomb under name": (_bomb(["name"]), "anchors are not allowed"),
    "alias bomb under water_depth": (_bomb(["water_depth"]), "anchors are not allowed"),
    "alias bomb under the profile": (_bomb(["environment", "current", "profile"]),
                                     "anchors are not allowed"),
    "alias": ("x: &a 1\nname: *a\n", "anchors are not allowed"),
    "merge key": ("riser:\n  <<: {density: 1}\n", "merge keys"),
    "duplicate key": ("water_depth: 500\nwater_depth: 1000\n", "duplicate key 'water_depth'"),
    "nested duplicate": ("riser:\n  density: 7000\n  density: 8000\n", "duplicate key"),
    "deep nesting": ("name: " + "[" * 100_000 + "]" * 100_000 + "\n", "nested deeper than"),
    "deep block nesting": ("".join("  " * i + f"k{i}:\n" for i in range(60)) + "  " * 60 + "1\n",
                           "nested deeper than"),
    "empty": ("", "is empty"),
    "only a comment": ("# nothing here\n", "is empty"),
    "not a mapping": ("- 1\n- 2\n", "must be a mapping"),
    "python tag": ("name: !!python/object/apply:os.system ['true']\n", "not valid YAML"),
    "huge integer": ("water_depth: " + "9" * 5000 + "\n", "unreadable value"),
    "tab indentation": ("riser:\n\tdensity: 1\n", "not valid YAML"),
}


@pytest.mark.timeout(60)
@pytest.mark.parametrize("text, words", list(HOSTILE.values()), ids=list(HOSTILE))
def test_hostile_case_file_one_line_exit_2(text, words, tmp_path, capsys):
    path = tmp_path / "case.yaml"
    path.write_text(text)
    code, _, stderr = run_cli(capsys, "static", path, "--out", tmp_path / "out",
                              "--no-figures")
    assert code == 2, stderr
    lines = stderr.splitlines()
    assert len(lines) == 1 and "Traceback" not in stderr, stderr
    assert str(path) in lines[0] and words in lines[0], lines[0]
    assert len(lines[0]) < 400


@pytest.mark.parametrize("data, words", [
    (b"\x89PNG\r\n\x1a\n" + bytes(range(256)) * 10, "not UTF-8"),
    (b"name: caf\xe9\n", "not UTF-8 text (byte 0xe9 at offset 9)"),
    (b"name: a\x00b\n", "NUL byte"),
])
def test_binary_case_file_one_line(data, words, tmp_path, capsys):
    path = tmp_path / "case.yaml"
    path.write_bytes(data)
    code, _, stderr = run_cli(capsys, "static", path, "--out", tmp_path / "out")
    assert code == 2 and len(stderr.splitlines()) == 1, stderr
    assert words in stderr and str(path) in stderr


def test_large_file_refused_by_size_before_reading(tmp_path, capsys):
    path = tmp_path / "case.yaml"
    with path.open("w") as fh:
        fh.write("name: big\n")
        fh.write("# padding\n" * (safe_yaml.MAX_FILE_BYTES // 10 + 1))
    code, _, stderr = run_cli(capsys, "static", path, "--out", tmp_path / "out")
    assert code == 2 and "larger than the limit" in stderr and str(path) in stderr


@pytest.mark.timeout(30)
def test_special_files_refused(tmp_path, capsys):
    import os

    fifo = tmp_path / "case.fifo"
    os.mkfifo(fifo)  # reading it would block for ever
    for path in (fifo, "/dev/zero"):
        code, _, stderr = run_cli(capsys, "static", path, "--out", tmp_path / "out")
        assert code == 2 and "not a regular file" in stderr, stderr


@pytest.mark.parametrize("value, words", [
    ("&a [1, *a]", "anchors are not allowed"),
    ("{a: 1, a: 2}", "duplicate key"),
    ("[" * 1000 + "]" * 1000, "nested deeper"),
    ("1e308", "out of range"),
])
def test_set_values_go_through_the_same_reader(value, words, tmp_path, capsys):
    code, _, stderr = run_cli(capsys, "static", CASE, "--set", f"vessel.offset_x={value}",
                              "--out", tmp_path / "out")
    assert code == 2 and len(stderr.splitlines()) == 1, stderr
    assert words in stderr and len(stderr) < 300


def test_sweep_and_params_files_use_the_strict_reader(tmp_path, capsys):
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text("name: s\nname: t\n")
    code, _, stderr = run_cli(capsys, "sweep", sweep, "--out", tmp_path / "out")
    assert code == 2 and "duplicate key 'name'" in stderr and str(sweep) in stderr
    params = tmp_path / "params.yaml"
    params.write_text(_bomb(["drillriser", "ros__parameters", "hardware_id"]))
    from drillriser_ros.case.schema import ConfigError

    with pytest.raises(ConfigError, match=f"params file {params}: anchors"):
        safe_yaml.check_params_files(["--params-file", str(params)])
