"""The examples in docs/rerun.md work: the command line, the sink specs of the table."""

from __future__ import annotations

import contextlib
import io
import re
import shlex
from pathlib import Path

import pytest
from rerun.chunk import RrdReader

from drillriser_ros.cli import main
from drillriser_ros.io.rerun.spec import SinkSpec

pytestmark = pytest.mark.io

ROOT = Path(__file__).resolve().parents[2]
DOC = (ROOT / "docs" / "rerun.md").read_text(encoding="utf-8")
#: 2 wave periods instead of the paper's 100 (the last option wins).
SHORT = ["--duration-periods", "2", "--window-periods", "1", "--no-figures"]


def test_simulate_example_records(tmp_path, monkeypatch):
    lines = [ln.strip() for block in re.findall(r"```bash\n(.*?)```", DOC, flags=re.S)
             for ln in block.splitlines() if ln.strip().startswith("drillriser ")]
    assert len(lines) == 1
    argv = shlex.split(lines[0])[1:]
    for opt in ("--out", "--rerun"):
        i = argv.index(opt)
        argv[i + 1] = str(tmp_path / argv[i + 1])
    monkeypatch.chdir(ROOT)
    so, se = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(so), contextlib.redirect_stderr(se):
        assert main(argv + SHORT) == 0, se.getvalue()
    rrd = Path(argv[argv.index("--rerun") + 1])
    assert len(RrdReader(rrd).blueprints()) == 1


def test_spec_table_parses():
    cells = re.findall(r"^\| (`[^|]*`) \|", DOC, flags=re.M)  # first column of the table
    specs = [t for cell in cells for t in re.findall(r"`([^`]+)`", cell)]
    assert len(specs) == 7
    kinds = set()
    for t in specs:
        t = t.replace("FILE", "x").replace("PATH", "x.rrd").replace("HOST", "127.0.0.1")
        kinds.add(SinkSpec.parse(t.replace("PORT", "9876")).kind)
    assert kinds == {"file", "serve", "connect", "spawn"}
