"""The static example of docs/sweeps.md runs as written (output in a temporary directory, in
this process, report without figures: the Dask path and the figures are tested elsewhere)."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

from drillriser_ros.cli import main

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "sweeps.md"


def doc_commands() -> list[list[str]]:
    block = re.search(r"```sh\n(.*?)```", DOC.read_text(), re.S)
    assert block is not None
    return [shlex.split(line) for line in block.group(1).splitlines() if line.strip()]


def test_static_sea_depth_example_and_its_report(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(ROOT)
    commands = doc_commands()
    sweep, report = commands[0], commands[1]
    assert sweep[:2] == ["drillriser", "sweep"] and "--analysis" in sweep
    assert report[:2] == ["drillriser", "report"]
    out = sweep[sweep.index("--out") + 1]
    assert report[2] == out
    target = str(tmp_path / "sea_depth")
    args = [target if a == out else a for a in sweep[1:]]
    # the Dask path is tested in test_dask.py; here the cases run in this process
    assert main([*args, "--workers", "0"]) == 0
    # figures are checked in test_dask.py; here the table only, to keep the suite short
    assert main(["report", target, "--no-figures"]) == 0
    assert "3 cases, 3 computed ok" in capsys.readouterr().out
    text = (tmp_path / "sea_depth" / "report.md").read_text()
    assert text.count("| ok |") == 3
