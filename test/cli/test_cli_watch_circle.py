"""``drillriser watch-circle``: files, columns, numbers equal to the engine's, bad input."""

from __future__ import annotations

import json

import numpy as np
from cli_helpers import ROOT, assert_png, run_cli

from drillriser_ros.assessments import operability as op
from drillriser_ros.assessments.limits import Limits
from drillriser_ros.engine.twin import Twin
from drillriser_ros.io.case_file import load_case
from drillriser_ros.io.tables import read_csv

CASE = ROOT / "config" / "cases" / "deepwater_2000m_operational.yaml"
COARSE = ["--set", "mesh.element_length=40"]
COLUMNS = ["heading_deg", "drilling_limit_offset_m", "drilling_governing",
           "non_drilling_limit_offset_m", "non_drilling_governing", "red_offset_m",
           "red_time_s", "yellow_time_s"]


def test_watch_circle_outputs_match_engine(tmp_path, capsys):
    out = tmp_path / "wc"
    code, stdout, err = run_cli(capsys, "watch-circle", CASE, *COARSE, "--headings", "8",
                                "--set", "operability.disconnect_time=60", "--out", out)
    assert code == 0, err
    assert "watch-circle: yellow" in stdout and "8/8 headings" in err
    table = read_csv(out / "watch_circle.csv")
    assert list(table) == COLUMNS
    np.testing.assert_array_equal(table["heading_deg"], np.arange(8) * 45.0)
    case = load_case(CASE, {"mesh.element_length": 40})
    ref = op.watch_circle(Twin(case), Limits(), op.Operability(headings=8,
                                                                disconnect_time=60.0))
    np.testing.assert_array_equal(table["drilling_limit_offset_m"], ref.drilling)
    np.testing.assert_array_equal(table["red_offset_m"], ref.red)
    assert list(table["drilling_governing"]) == list(ref.drilling_governing)
    summary = json.loads((out / "summary.json").read_text())
    wc = summary["watch_circle"]
    assert wc["disconnect_time_s"] == 60.0 and wc["drift_distance_m"] == 60.0
    assert wc["failing_at_zero_offset"] == {"drilling": [], "connected_non_drilling": []}
    ta = summary["tension_advice"]
    assert ta["api_minimum_top_tension_N"] < ta["present_top_tension_N"]
    assert summary["operability"]["headings"] == 8
    assert_png(out / "figures" / "watch_circle.png")


def test_paper_case_fails_at_zero_offset(tmp_path, capsys):
    """The paper's own case exceeds the drilling flex-joint limits at zero offset: limit
    offset 0 at every heading, and the summary names the failing checks."""
    out = tmp_path / "paper"
    code, stdout, err = run_cli(capsys, "watch-circle", ROOT / "config" / "cases" /
                                "paper_2000m.yaml", *COARSE, "--headings", "4",
                                "--no-figures", "--out", out)
    assert code == 0, err
    # said as such, not as a red circle of 0 m
    assert stdout.startswith("watch-circle: no safe offset: "), stdout
    assert "is exceeded at the well centre; yellow 0.0-0.0 m" in stdout
    table = read_csv(out / "watch_circle.csv")
    np.testing.assert_array_equal(table["drilling_limit_offset_m"], 0.0)
    failing = json.loads((out / "summary.json").read_text())["watch_circle"][
        "failing_at_zero_offset"]["drilling"]
    assert "lower_flex_joint_mean_angle" in failing and "top_tension" in failing


def test_bad_settings_end_with_one_line(tmp_path, capsys):
    for args, text in ((["--set", "operability.headings=2"], "operability.headings = 2"),
                       (["--set", "operability.nope=1"], "unknown key operability.nope"),
                       (["--headings", "1"], "operability.headings = 1")):
        code, _, err = run_cli(capsys, "watch-circle", CASE, *args, "--out", tmp_path / "x")
        assert code == 2, err
        assert text in err and len(err.strip().splitlines()) == 1, err


def test_operability_doc_examples_run(tmp_path, capsys, monkeypatch):
    """Every ``drillriser`` line of docs/operability.md runs (on the 40 m mesh, 8 headings)."""
    import re
    import shlex

    monkeypatch.chdir(ROOT)
    text = (ROOT / "docs" / "operability.md").read_text(encoding="utf-8")
    lines = [ln.strip() for b in re.findall(r"```sh\n(.*?)```", text, flags=re.S)
             for ln in b.splitlines() if ln.strip().startswith("drillriser ")]
    assert lines
    for line in lines:
        argv = shlex.split(line)[1:]
        i = argv.index("--out")
        argv[i + 1] = str(tmp_path / argv[i + 1])
        code, _, err = run_cli(capsys, *argv, *COARSE, "--headings", "8", "--no-figures")
        assert code == 0, err
        table = {"watch-circle": "watch_circle.csv", "drift-off": "drift_off.csv"}[argv[0]]
        assert (tmp_path / shlex.split(line)[shlex.split(line).index("--out") + 1] /
                table).is_file()
