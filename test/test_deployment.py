"""The systemd unit in config/systemd works as written (docs/deployment.md, "Running as a
service").

systemd is not run here: the unit is parsed (configparser, with systemd's repeated keys and
line continuations), its specifiers and install prefix are mapped onto this checkout and a
temporary state directory, and its ExecStartPre and ExecStart are run as systemd would run
them (ExecStart for a few seconds, ``--duration`` added).
"""

from __future__ import annotations

import configparser
import os
import re
import shlex
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
UNIT = ROOT / "config" / "systemd" / "drillriser-node.service"
#: Where the unit expects the repository (and its .venv).
PREFIX = "/opt/drillriser_ros"
#: A domain of its own for the run (63-69 are the live-twin tests').
DOMAIN = os.environ.get("DRILLRISER_TEST_UNIT_DOMAIN_ID", "67")


class _Repeated(dict):
    """configparser section dict that keeps every value of a repeated key (Environment=)."""

    def __setitem__(self, key, value):
        if isinstance(value, list) and key in self:
            self[key].extend(value)
        else:
            super().__setitem__(key, value)


def read_unit(path: Path = UNIT) -> configparser.ConfigParser:
    unit = configparser.ConfigParser(dict_type=_Repeated, strict=False, interpolation=None,
                                     delimiters=("=",), comment_prefixes=("#", ";"))
    unit.optionxform = str  # systemd keys are case-sensitive
    unit.read_string(path.read_text())
    return unit


def values(unit, section: str, key: str) -> list[str]:
    """Every value of ``key``, continuation lines (``\\`` at the end) joined as systemd does."""
    raw = unit.get(section, key)
    return [v for v in raw.replace("\\\n", " ").split("\n") if v.strip()]


def systemd_words(line: str, dirs: dict[str, Path]) -> list[str]:
    """A command line as systemd passes it: specifiers %S/%C/%L (state, cache and logs
    roots), ``%%`` and ``$$`` unescaped, the install prefix mapped onto this checkout."""
    def specifier(m: re.Match) -> str:
        if m.group(0) == "%%":
            return "%"
        return str(dirs[m.group(0)])  # KeyError: a specifier this test does not know

    line = re.sub(r"%.", specifier, line).replace("$$", "$").replace(PREFIX, str(ROOT))
    return shlex.split(line)


@pytest.fixture
def dirs(tmp_path):
    d = {"%S": tmp_path / "lib", "%C": tmp_path / "cache", "%L": tmp_path / "log"}
    for p in d.values():
        (p / "drillriser").mkdir(parents=True)  # StateDirectory= etc. exist before ExecStartPre
    return d


def test_the_unit_restarts_on_failure_and_stops_the_whole_group():
    unit = read_unit()
    s = unit["Service"]
    assert s["Restart"] == "on-failure"
    assert s["KillMode"] == "control-group"  # the watch-circle worker goes with the node
    assert s["KillSignal"] == "SIGTERM"  # the node's clean stop (summary, fatigue state)
    assert s["RestartPreventExitStatus"] == "2"  # a bad case file is not restarted forever
    assert s["StateDirectory"] == "drillriser"
    env = dict(v.split("=", 1) for v in values(unit, "Service", "Environment"))
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    profile = f"{PREFIX}/config/dds/loopback_only.xml"
    assert env["FASTRTPS_DEFAULT_PROFILES_FILE"] == env["FASTDDS_DEFAULT_PROFILES_FILE"] \
        == profile
    assert (ROOT / profile.removeprefix(PREFIX + "/")).is_file()
    assert env["ROS_DOMAIN_ID"].isdigit()
    assert unit["Install"]["WantedBy"] == "multi-user.target"


def test_exec_start_is_a_valid_drillriser_node_command_line(dirs):
    from drillriser_ros.cli import build_parser

    (line,) = values(read_unit(), "Service", "ExecStart")
    argv = systemd_words(line, dirs)
    assert Path(argv[0]) == ROOT / ".venv" / "bin" / "drillriser"
    i = argv.index("--ros-args")  # split as drillriser_ros.cli.main does
    args, ros = build_parser().parse_args(argv[1:i]), argv[i:]
    assert args.command == "node" and args.duration is None  # runs until stopped
    assert Path(args.case).is_file()
    assert Path(args.mcap).is_relative_to(dirs["%S"] / "drillriser")
    assert Path(ros[ros.index("--params-file") + 1]).is_file()
    assert f"fatigue.state_file:={dirs['%S']}/drillriser/fatigue_state.json" in ros


def test_exec_start_pre_keeps_the_previous_recording(dirs):
    (line,) = values(read_unit(), "Service", "ExecStartPre")
    argv = systemd_words(line, dirs)
    rec = dirs["%S"] / "drillriser" / "recordings"
    subprocess.run(argv, check=True, timeout=30)  # first start: nothing to keep
    assert rec.is_dir() and not any(rec.iterdir())
    (rec / "current").mkdir()
    (rec / "current" / "twin_0000.mcap").write_bytes(b"previous run")
    subprocess.run(argv, check=True, timeout=30)
    (kept,) = list(rec.iterdir())
    assert kept.name != "current" and kept.name.endswith("Z")
    assert (kept / "twin_0000.mcap").read_bytes() == b"previous run"


@pytest.mark.ros
def test_exec_start_runs_the_node_and_writes_into_the_state_directory(dirs):
    unit = read_unit()
    env = dict(os.environ)
    for v in values(unit, "Service", "Environment"):
        key, value = systemd_words(v, dirs)[0].split("=", 1)
        env[key] = value
    env["ROS_DOMAIN_ID"] = DOMAIN  # a private domain for the test run
    (line,) = values(unit, "Service", "ExecStart")
    argv = systemd_words(line, dirs)
    argv[2:2] = ["--duration", "3"]  # after "node": stop by itself
    workdir = unit["Service"]["WorkingDirectory"].replace(PREFIX, str(ROOT))
    res = subprocess.run(argv, cwd=workdir, env=env, capture_output=True, text=True,
                         timeout=240)
    assert res.returncode == 0, res.stderr[-3000:]
    state = dirs["%S"] / "drillriser"
    assert (state / "fatigue_state.json").is_file()
    assert (state / "summary.json").is_file()
    assert (state / "recordings" / "current" / "twin_0000.mcap").stat().st_size > 0
