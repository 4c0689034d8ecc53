"""Every ``drillriser`` command line in README.md parses; the quick ones run for real."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from drillriser_ros.cli import build_parser, main

README = Path(__file__).resolve().parents[1] / "README.md"


def readme_commands() -> list[list[str]]:
    """Argument lists of the README's ``.venv/bin/drillriser`` lines (continuations joined)."""
    text = README.read_text()
    blocks = re.findall(r"```(?:bash|sh)\n(.*?)```", text, flags=re.S)
    cmds = []
    for block in blocks:
        joined = block.replace("\\\n", " ")
        for line in joined.splitlines():
            line = line.split("#", 1)[0].strip()
            if line.startswith(".venv/bin/drillriser "):
                cmds.append(shlex.split(line)[1:])
    return cmds


def test_readme_has_commands() -> None:
    assert len(readme_commands()) >= 6


@pytest.mark.parametrize("argv", readme_commands(), ids=lambda a: " ".join(a[:2]))
def test_readme_command_parses(argv: list[str]) -> None:
    # what follows --ros-args belongs to rclpy, as in drillriser_ros.cli.main
    cli_part = argv[:argv.index("--ros-args")] if "--ros-args" in argv else argv
    args = build_parser().parse_args(cli_part)
    assert args.command == argv[0]


@pytest.mark.parametrize("name", ["static", "modes"])
def test_readme_quick_commands_run(name: str, tmp_path: Path) -> None:
    argv = next(a for a in readme_commands() if a[0] == name)
    out = argv.index("--out")
    argv = argv[:out + 1] + [str(tmp_path / name)] + argv[out + 2:]
    assert main(argv) == 0
    assert any((tmp_path / name).iterdir())


def test_readme_is_a_five_minute_read() -> None:
    """The README stays short: what the twin is, the two commands, an example per use, the
    topics, today's figures and the layout; the rest lives in docs/ (at most 10 000
    characters)."""
    assert len(README.read_text(encoding="utf-8")) <= 10_000
