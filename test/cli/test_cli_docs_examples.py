"""Every ``drillriser`` command line in docs/offline.md runs (time-domain ones shortened, no
figures: each command's figures have tests of their own, and drawing them is most of a
short run's time)."""

from __future__ import annotations

import re
import shlex

import pytest
from cli_helpers import ROOT, SHORT, run_cli

DOC = ROOT / "docs" / "offline.md"


def examples() -> list[str]:
    """Command lines of the ```sh blocks of the document."""
    blocks = re.findall(r"```sh\n(.*?)```", DOC.read_text(encoding="utf-8"), flags=re.S)
    return [line.strip() for block in blocks for line in block.splitlines()
            if line.strip().startswith("drillriser ")]


def test_document_has_examples():
    cmds = {shlex.split(line)[1] for line in examples()}
    assert cmds == {"static", "simulate", "modes"}


@pytest.mark.parametrize("line", examples())
def test_example_runs(line, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)  # the examples use paths relative to the repository
    argv = shlex.split(line)[1:]
    i = argv.index("--out")
    argv[i + 1] = str(tmp_path / argv[i + 1])
    if argv[0] == "simulate":
        argv += SHORT  # 2 wave periods instead of the paper's 100 (last option wins)
    argv.append("--no-figures")
    code, _, stderr = run_cli(capsys, *argv)
    assert code == 0, stderr
    assert (tmp_path / shlex.split(line)[shlex.split(line).index("--out") + 1]
            / "summary.json").is_file()
