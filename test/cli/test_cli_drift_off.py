"""``drillriser drift-off``: files, columns, numbers equal to the engine's, no POD said as
such, bad input as one line with exit 2 and nothing written."""

from __future__ import annotations

import json
import math

import numpy as np
from cli_helpers import ROOT, assert_png, run_cli

from drillriser_ros.assessments import operability as op
from drillriser_ros.assessments import vessel_drift as vd
from drillriser_ros.assessments.limits import Limits
from drillriser_ros.engine.twin import Twin
from drillriser_ros.io.case_file import load_case
from drillriser_ros.io.tables import read_csv

CASE = ROOT / "config" / "cases" / "deepwater_2000m_operational.yaml"
COARSE_CASE = ROOT / "test" / "ros" / "cases" / "coarse_500m.yaml"
COARSE = ["--set", "mesh.element_length=40"]
COLUMNS = ["heading_deg", "mode", "pod_time_s", "pod_offset_m", "governing", "red_time_s",
           "red_offset_m", "yellow_time_s", "yellow_offset_m"]


def test_drift_off_outputs_match_engine(tmp_path, capsys):
    out = tmp_path / "do"
    code, stdout, err = run_cli(capsys, "drift-off", CASE, *COARSE, "--headings", "4",
                                "--mode", "drive", "--out", out)
    assert code == 0, err
    assert stdout.startswith("drift-off (drive): POD "), stdout
    table = read_csv(out / "drift_off.csv")
    assert list(table) == COLUMNS
    np.testing.assert_array_equal(table["heading_deg"], [0.0, 90.0, 180.0, 270.0])
    case = load_case(CASE, {"mesh.element_length": 40})
    ref = vd.drift_circle(Twin(case), Limits(), op.Operability(headings=4), mode="drive")
    np.testing.assert_allclose(table["pod_time_s"], [r.pod_time for r in ref.runs],
                               rtol=1e-12)
    np.testing.assert_allclose(table["red_offset_m"], [r.red_offset for r in ref.runs],
                               rtol=1e-12)
    assert list(table["governing"]) == [r.governing for r in ref.runs]
    assert list(table["mode"]) == ["drive"] * 4
    summary = json.loads((out / "summary.json").read_text())
    d = summary["drift_off"]
    assert d["mode"] == "drive" and d["disconnect_time_s"] == 45.0
    assert d["warning_time_s"] == 90.0 and d["vessel"]["max_thrust"] == 5.0e6
    assert "statics along the path" in d["method"]
    assert_png(out / "figures" / "drift_off_history.png")
    assert_png(out / "figures" / "drift_off_circle.png")
    assert not list(tmp_path.glob(".*drift-off*"))  # the temporary directory is gone


def test_watch_circle_gains_the_drift_off_times(tmp_path, capsys):
    out = tmp_path / "wc"
    code, _, err = run_cli(capsys, "watch-circle", CASE, *COARSE, "--headings", "4",
                           "--no-figures", "--out", out)
    assert code == 0, err
    table = read_csv(out / "watch_circle.csv")
    drift = read_csv(_drift(tmp_path, capsys) / "drift_off.csv")
    np.testing.assert_allclose(table["red_time_s"], drift["red_time_s"], rtol=1e-12)
    np.testing.assert_allclose(table["yellow_time_s"], drift["yellow_time_s"], rtol=1e-12)


def _drift(tmp_path, capsys):
    out = tmp_path / "do_drift"
    code, _, err = run_cli(capsys, "drift-off", CASE, *COARSE, "--headings", "4",
                           "--no-figures", "--out", out)
    assert code == 0, err
    return out


def test_no_pod_within_the_horizon_is_said(tmp_path, capsys):
    """No wind, no waves on the coarse case: the riser holds the drifting vessel."""
    out = tmp_path / "calm"
    code, stdout, err = run_cli(capsys, "drift-off", COARSE_CASE, "--set",
                                "riser.top_tension_ratio=2", "--set",
                                "operability.drift_horizon=300", "--headings", "4",
                                "--no-figures", "--out", out)
    assert code == 0, err
    assert "no point of disconnect within 300 s at any of the 4 headings" in stdout
    table = read_csv(out / "drift_off.csv")
    assert all(math.isnan(x) for x in table["pod_time_s"])
    assert list(table["governing"]) == [vd.NO_POD] * 4
    notes = json.loads((out / "summary.json").read_text())["drift_off"]["notes"]
    assert notes["0"].startswith("no point of disconnect within 300 s")


def test_bad_input_ends_with_one_line_and_writes_nothing(tmp_path, capsys):
    keep = tmp_path / "kept"
    keep.mkdir()
    (keep / "old.txt").write_text("old")
    for args, texts in (
            (["--set", "vessel.mass=0"], ("vessel.mass=0", "(0, 1e+10] kg")),
            (["--set", "vessel.max_thrust=-1"], ("vessel.max_thrust=-1", "[0, 1e+09] N")),
            (["--set", "vessel.added_mass=nan"], ("vessel.added_mass", "[0, 1e+10] kg")),
            (["--set", "operability.disconnect_time=2000"],
             ("operability.disconnect_time", "operability.drift_horizon = 1800 s")),
            (["--set", "operability.warning_time=-5"],
             ("operability.warning_time", "[0, 3600] s")),
            (["--headings", "2"], ("operability.headings = 2",))):
        for out in (tmp_path / "new", keep):
            code, _, err = run_cli(capsys, "drift-off", CASE, *args, "--out", out)
            assert code == 2, err
            assert all(t in err for t in texts), err
            assert len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "new").exists()
    assert [p.name for p in keep.iterdir()] == ["old.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["kept"]


def test_dynamic_check_of_the_worst_heading(tmp_path, capsys):
    """``--dynamic`` steps a twin along the earliest POD's path: in a drive-off on the
    coarse case the upper flex joint reaches its limit before the static POD."""
    out = tmp_path / "dyn"
    code, stdout, err = run_cli(capsys, "drift-off", COARSE_CASE, "--set",
                                "riser.top_tension_ratio=2", "--mode", "drive", "--headings",
                                "4", "--dynamic", "--no-figures", "--out", out)
    assert code == 0, err
    check = json.loads((out / "summary.json").read_text())["drift_off"]["dynamic_check"]
    assert check["governing"].startswith("upper_flex_joint")
    assert check["pod_time_s"] < check["static_pod_time_s"] - 5.0
    assert "dynamic check at 0 deg: POD" in stdout
