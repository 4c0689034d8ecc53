"""``drillriser static``: files, columns and numbers equal to the engine's."""

from __future__ import annotations

import json

import numpy as np
import pytest
from cli_helpers import CASE, COARSE, assert_png, run_cli

from drillriser_ros.engine.analysis import solve_static
from drillriser_ros.io.case_file import load_case, parse_overrides
from drillriser_ros.io.tables import read_csv

REQUIRED = ["z_m", "depth_m", "riser_x_m", "riser_y_m", "riser_effective_tension_N",
            "riser_wall_tension_N", "riser_load_x_N_per_m", "riser_load_y_N_per_m",
            "riser_moment_Nm", "riser_shear_N", "riser_rotation_rad", "riser_von_mises_Pa",
            "contact_force_N"]
DS_REQUIRED = ["ds_x_m", "ds_y_m", "ds_effective_tension_N", "ds_moment_Nm",
               "ds_von_mises_Pa"]


def _engine(extra: list[str]):
    sets = [s for s in COARSE + extra if s != "--set"]
    return solve_static(load_case(CASE, parse_overrides(sets)))


def test_static_outputs_match_engine(tmp_path, capsys):
    out = tmp_path / "static"
    code, stdout, _ = run_cli(capsys, "static", CASE, *COARSE, "--out", out)
    assert code == 0
    assert "max riser deflection" in stdout
    table = read_csv(out / "static.csv")
    for name in REQUIRED + DS_REQUIRED:
        assert name in table, name
    twin, snap = _engine([])
    # every node level (the drillstring's extensions included); 20 elements on the riser span
    assert table["z_m"].size == snap.z.size
    assert snap.riser_last - snap.riser_first == 20
    # CSV floats are written in round-trip form: equal, not just close
    np.testing.assert_array_equal(table["z_m"], snap.z)
    np.testing.assert_array_equal(table["depth_m"], 500.0 - snap.z)
    np.testing.assert_array_equal(table["riser_x_m"], snap.riser.position[:, 0])
    np.testing.assert_array_equal(table["ds_von_mises_Pa"], snap.drillstring.von_mises)
    np.testing.assert_array_equal(table["contact_force_N"], snap.contact_force)

    summary = json.loads((out / "summary.json").read_text())
    m = summary["maxima"]["riser_deflection_m"]
    i = int(np.argmax(snap.riser.deflection))
    # same engine, same case: the summary number is the engine's to round-off
    assert m["value"] == pytest.approx(float(snap.riser.deflection.max()), rel=1e-12, abs=1e-12)
    assert m["z_m"] == snap.z[i] and m["depth_m"] == 500.0 - snap.z[i]
    assert summary["flex_joints"]["upper_deg"] == pytest.approx(
        np.degrees(snap.upper_joint_angle), rel=1e-12)
    assert summary["flex_joints"]["lower_deg"] == pytest.approx(
        np.degrees(snap.lower_joint_angle), rel=1e-12)
    t = summary["tensions"]
    assert t["riser_top_effective_tension_N"] == pytest.approx(twin.riser_top_tension, rel=1e-12)
    assert t["drillstring_top_effective_tension_N"] == pytest.approx(
        twin.drillstring_top_tension, rel=1e-12)
    sec = summary["sections"]
    assert sec["riser"]["bending_stiffness_Nm2"] == pytest.approx(2.146e8, rel=1e-3)
    assert sec["drillstring"]["second_moment_m4"] == pytest.approx(9.93e-6, rel=1e-3)
    assert summary["annulus_gap_m"] == pytest.approx(0.173, rel=1e-12)
    assert summary["mesh"]["elements"] == 20
    assert summary["software"]["version"]
    assert summary["case"]["water_depth"] == 500.0
    assert summary["case"]["riser"]["buoyancy_top"] == "inf"
    assert_png(out / "figures" / "static_profiles.png")


def test_static_riser_alone_omits_drillstring_columns(tmp_path, capsys):
    out = tmp_path / "alone"
    code, _, _ = run_cli(capsys, "static", CASE, *COARSE, "--set", "drillstring.enabled=false",
                         "--out", out, "--no-figures")
    assert code == 0
    table = read_csv(out / "static.csv")
    assert all(name in table for name in REQUIRED)
    assert not [name for name in table if name.startswith("ds_")]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["drillstring_modelled"] is False
    assert summary["sections"]["drillstring"] is None
    assert summary["annulus_gap_m"] is None
    assert "ds_deflection_m" not in summary["maxima"]
    _, snap = _engine(["--set", "drillstring.enabled=false"])
    assert summary["maxima"]["riser_deflection_m"]["value"] == pytest.approx(
        float(snap.riser.deflection.max()), rel=1e-12, abs=1e-12)
    assert not (out / "figures").exists()
