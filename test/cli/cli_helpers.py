"""Shared constants and checks for the command-line tests (imported by the test modules)."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
#: The paper's 2000 m case shipped with the package.
CASE = ROOT / "config" / "cases" / "paper_2000m.yaml"
#: A coarse, shallow variant for the static and modal tests (20 elements).
COARSE = ["--set", "water_depth=500", "--set", "mesh.element_length=25"]
#: Short time-domain settings: 2 wave periods (18 s), the last one analysed. The 2000 m case
#: keeps its 10 m mesh here: coarser coupled meshes currently fail to converge in the time
#: domain (reported to the engine owner), and 180 steps of this mesh take about a second.
SHORT = ["--duration-periods", "2", "--window-periods", "1"]

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def assert_png(path: Path) -> None:
    """``path`` is a non-empty PNG file."""
    assert path.is_file(), path
    data = path.read_bytes()
    assert len(data) > 1000, (path, len(data))
    assert data[:8] == PNG_MAGIC, path


def run_cli(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    """``drillriser_ros.cli.main(argv)``: (exit code, stdout, stderr)."""
    from drillriser_ros.cli import main

    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err
