"""The paper's findings that the engine reproduces, run through the shipped sweep files on
coarse meshes (docs/sweeps.md has the full-resolution numbers and the findings it does not
reproduce, which are deliberately not asserted here).

Static runs use 25 m elements (8 to 80 elements per riser); the sea-depth conclusions hold
from 10 m to 50 m elements (docs/sweeps.md), so the margins below are several times the
mesh effect.
"""

from __future__ import annotations

import io
from pathlib import Path

import pandas as pd
import pytest

from drillriser_ros.sweep.plan import plan_sweep
from drillriser_ros.sweep.runner import run_plan

SWEEPS = Path(__file__).resolve().parents[2] / "config" / "sweeps"
COARSE = {"mesh.element_length": 25.0}


def _run(tmp: Path, sweep: str, overrides: dict, analysis: dict) -> pd.DataFrame:
    plan = plan_sweep(SWEEPS / sweep, overrides, analysis)
    run = run_plan(plan, tmp, workers=0, stream=io.StringIO())
    assert run.failed == 0
    return pd.read_parquet(tmp / "summary.parquet").set_index("label")


@pytest.fixture(scope="module")
def sea_depth(tmp_path_factory) -> pd.DataFrame:
    """Static sea-depth sweep (200 / 1000 / 2000 m) on 25 m elements."""
    return _run(tmp_path_factory.mktemp("sea_depth"), "sea_depth.yaml", COARSE,
                {"type": "static"})


def test_max_deflection_grows_with_sea_depth(sea_depth):
    d = sea_depth["riser_deflection_max_m"]
    assert d["200 m"] < d["1000 m"] < d["2000 m"]
    assert d["2000 m"] > 10 * d["200 m"]


def test_deep_water_moment_and_stress_concentrate_at_the_top_away_from_the_lower_joint(
        sea_depth):
    # largest value over the middle 80 % of the water column / largest over the top 10 %
    for q in ("riser_moment", "riser_von_mises"):
        r = sea_depth[f"{q}_middle_over_top"]
        assert r["200 m"] > 0.9  # shallow: as large along the riser as at the top
        assert r["2000 m"] < 0.5  # deep: the top 10 % dominates the span
        assert r["200 m"] > r["1000 m"] > r["2000 m"]


def test_drillstring_stress_is_tension_dominated_and_linear_in_deep_water(sea_depth):
    deep = sea_depth.loc["2000 m"]
    assert deep["ds_tension_stress_share"] > 0.7
    assert deep["ds_von_mises_linear_r2"] > 0.98
    # the drillstring bends much less than the riser
    assert deep["ds_moment_max_Nm"] < 0.2 * deep["riser_moment_max_Nm"]


def test_each_design_lever_moves_the_response_in_the_safe_direction(tmp_path):
    s = _run(tmp_path, "design_parameters.yaml", {"mesh.element_length": 50.0},
             {"type": "static"})
    standard = s.loc["standard"]
    assert len(s) == 6
    for label, row in s.drop(index="standard").iterrows():
        for q in ("riser_deflection_max_m", "riser_moment_max_Nm", "riser_von_mises_max_Pa",
                  "ds_von_mises_max_Pa", "lower_joint_max_deg"):
            assert row[q] < standard[q], (label, q)


#: The three paper cases as shipped (60 rpm, each file's own time step: 0.0125 / 0.025 / 0.1 s)
#: on coarse meshes (5, 40 and 40 elements), 4 wave periods with the last one analysed.
#: With the rig drillstring ends the 1000 m case needs 25 m elements: on 20 elements (50 m)
#: the graded mesh leaves ~70 m core elements and the 60 rpm contact chatters (lower joint
#: range 0.12 deg, at dt = 0.0125 s too; 25 m: 0.0033 deg, 10 m: 0.0005 deg).
JOINT_SWEEP = """\
name: joints
cases: [paper_200m.yaml, paper_1000m.yaml, paper_2000m.yaml]
mode: zipped
parameters:
  mesh.element_length: [40, 25, 50]
analysis: {type: simulate, duration_periods: 4, window_periods: 1}
"""


def test_lower_flex_joint_fluctuates_in_shallow_water_and_is_steady_in_deep_water(tmp_path):
    sweep = tmp_path / "joints.yaml"
    sweep.write_text(JOINT_SWEEP)
    plan = plan_sweep(sweep)
    assert run_plan(plan, tmp_path / "out", workers=0, stream=io.StringIO()).failed == 0
    s = pd.read_parquet(tmp_path / "out" / "summary.parquet").set_index("case_file")
    lower = s["lower_joint_range_deg"]
    # range (max - min) over the window of the lower joint angle over that of the upper one;
    # in deep water what is left is the 1 Hz bit excitation of the rotating drillstring
    ratio = lower / s["upper_joint_range_deg"]
    assert ratio["paper_200m.yaml"] > 0.3
    for deep in ("paper_1000m.yaml", "paper_2000m.yaml"):
        assert ratio[deep] < 0.1
        assert lower["paper_200m.yaml"] > 20 * lower[deep]
