"""``drillriser modes``: tables equal to the engine's modal analysis, and the figure."""

from __future__ import annotations

import json

import numpy as np
from cli_helpers import CASE, COARSE, assert_png, run_cli

from drillriser_ros.engine.modal import modal_analysis
from drillriser_ros.io.case_file import load_case
from drillriser_ros.io.tables import read_csv


def test_modes_outputs_match_engine(tmp_path, capsys):
    out = tmp_path / "modes"
    code, stdout, _ = run_cli(capsys, "modes", CASE, *COARSE, "--count", "8", "--out", out)
    assert code == 0
    assert "8 modes" in stdout
    modes = modal_analysis(load_case(CASE, {"water_depth": 500, "mesh.element_length": 25}),
                           count=8)
    table = read_csv(out / "modes.csv")
    assert list(table) == ["mode", "frequency_hz", "period_s", "dominant_pipe",
                           "riser_energy_fraction"]
    np.testing.assert_array_equal(table["mode"], np.arange(1, 9))
    # eigsh with the same matrices and start: same numbers to round-off
    np.testing.assert_allclose(table["frequency_hz"], modes.frequency, rtol=1e-9)
    np.testing.assert_allclose(table["period_s"], 1 / table["frequency_hz"], rtol=1e-12)
    assert set(table["dominant_pipe"]) <= {"riser", "drillstring"}
    shapes = read_csv(out / "mode_shapes.csv")
    assert list(shapes)[:6] == ["z_m", "depth_m", "mode_1_riser_x", "mode_1_riser_y",
                                "mode_1_ds_x", "mode_1_ds_y"]
    assert len(shapes) == 2 + 8 * 4
    # every node level, the drillstring's extensions beyond the flex joints included;
    # the riser span [0, 500 m] keeps its 20 elements
    assert shapes["z_m"].size == modes.z.size
    z = shapes["z_m"]
    assert np.count_nonzero((z >= 0) & (z <= 500)) == 21
    # shapes are normalised to a largest displacement of 1 per mode
    for k in range(1, 9):
        peak = max(np.abs(shapes[f"mode_{k}_{c}"]).max()
                   for c in ("riser_x", "riser_y", "ds_x", "ds_y"))
        assert abs(peak - 1.0) < 1e-12
    summary = json.loads((out / "summary.json").read_text())
    assert [m["mode"] for m in summary["modes"]] == list(range(1, 9))
    np.testing.assert_allclose([m["frequency_hz"] for m in summary["modes"]],
                               table["frequency_hz"], rtol=1e-15)
    assert_png(out / "figures" / "mode_shapes.png")
