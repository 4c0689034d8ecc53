"""Sweep files: validation errors name the key; expansion into cases; stable case ids."""

from __future__ import annotations

import re

import pytest

from drillriser_ros.case.schema import ConfigError
from drillriser_ros.sweep.spec import (
    CASE_FILE_KEY,
    count_cases,
    expand,
    parse_sweep,
    resolve,
)
from drillriser_ros.sweep.spec import case_id as make_id

BASE = {"base": "paper_2000m.yaml", "parameters": {"water_depth": [300, 400]}}


def sweep(**changes):
    data = {**BASE, **changes}
    return {k: v for k, v in data.items() if v is not None}


@pytest.mark.parametrize(("data", "key"), [
    (sweep(colour="red"), "colour"),
    (sweep(parameters={"riser.wal_thickness": [0.02]}), "parameters.riser.wal_thickness"),
    (sweep(parameters={"water_depth": []}), "parameters.water_depth"),
    (sweep(parameters={"water_depth": {"start": 1, "stop": 2}}), "parameters.water_depth.num"),
    (sweep(parameters={"water_depth": {"start": 1, "stop": 2, "num": 0}}),
     "parameters.water_depth.num"),
    (sweep(parameters={"water_depth": {"values": [1, 2], "labels": ["a"]}}),
     "parameters.water_depth.labels"),
    (sweep(mode="latin_hypercube"), "mode"),
    (sweep(mode="zipped", parameters={"water_depth": [300, 400], "riser.wall_thickness": [0.02]}),
     "parameters"),
    (sweep(analysis={"type": "fatigue"}), "analysis.type"),
    (sweep(analysis={"type": "static", "duration_periods": 5}), "analysis.duration_periods"),
    (sweep(analysis={"type": "simulate", "duration_periods": -1}), "analysis.duration_periods"),
    (sweep(analysis={"type": "simulate", "duration_periods": 2, "window_periods": 5}),
     "analysis.window_periods"),
    (sweep(outputs={"quantities": ["riser_deflection_ft"]}), "outputs.quantities"),
    (sweep(outputs={"series": ["lower_joint"]}), "outputs.series"),
    (sweep(set={"vessel.offset": 3}), "set.vessel.offset"),
    (sweep(parameters=None), "parameters"),
    (sweep(cases=[3]), "cases[0]"),
])
def test_validation_error_names_the_key(data, key):
    with pytest.raises(ConfigError, match=re.escape(f"sweep file key {key}:")):
        parse_sweep(data)


def test_factorial_expands_every_combination_in_file_order():
    spec = parse_sweep(sweep(parameters={"water_depth": [300, 400],
                                         "riser.top_tension_ratio": [1.2, 1.3, 1.4]}))
    cases = expand(spec)
    assert count_cases(spec) == len(cases) == 6
    assert [c.index for c in cases] == list(range(6))
    assert [(c.varied["water_depth"], c.varied["riser.top_tension_ratio"]) for c in cases] == [
        (300, 1.2), (300, 1.3), (300, 1.4), (400, 1.2), (400, 1.3), (400, 1.4)]


def test_zipped_and_range():
    spec = parse_sweep(sweep(mode="zipped", parameters={
        "water_depth": {"start": 300, "stop": 500, "num": 3},
        "riser.wall_thickness": [0.02, 0.021, 0.022]}))
    cases = expand(spec)
    assert [c.varied["water_depth"] for c in cases] == [300.0, 400.0, 500.0]
    assert [c.varied["riser.wall_thickness"] for c in cases] == [0.02, 0.021, 0.022]


def test_one_at_a_time_is_standard_then_each_parameter_in_turn():
    spec = parse_sweep(sweep(mode="one_at_a_time", set={"vessel.offset_x": 40.0},
                             parameters={"riser.wall_thickness": [0.0254],
                                         "riser.top_tension_ratio": {"values": [1.3, 1.4],
                                                                     "labels": ["a", "b"]}}))
    cases = expand(spec)
    assert [c.label for c in cases] == ["standard", "riser.wall_thickness=0.0254", "a", "b"]
    assert cases[0].varied == {}
    assert cases[0].overrides == {"vessel.offset_x": 40.0}
    assert cases[3].overrides == {"vessel.offset_x": 40.0, "riser.top_tension_ratio": 1.4}


def test_cases_list_is_a_dimension_and_sets_the_base_file():
    spec = parse_sweep({"cases": ["paper_200m.yaml", {"file": "x/deep.yaml", "label": "deep"}],
                        "analysis": "static"})
    cases = expand(spec)
    assert [c.base for c in cases] == ["paper_200m.yaml", "x/deep.yaml"]
    assert [c.label for c in cases] == ["paper_200m", "deep"]
    assert spec.parameter_keys == (CASE_FILE_KEY,)


def test_case_id_is_stable_and_depends_on_every_value():
    spec = parse_sweep(sweep(analysis={"type": "simulate", "duration_periods": 2,
                                       "window_periods": 1}))
    a, b = expand(spec)
    base = {"name": "x", "water_depth": 2000.0}
    ra, rb = resolve(a, base), resolve(b, base)
    ida = make_id(ra, spec.analysis, spec.outputs)
    assert ida == make_id(resolve(a, base), spec.analysis, spec.outputs)
    assert len(ida) == 12 and ida != make_id(rb, spec.analysis, spec.outputs)
    # an int and a float of the same value, and the name, do not change the id
    assert make_id({**ra, "water_depth": 300, "name": "other"}, spec.analysis,
                   spec.outputs) == ida
    # the analysis is part of it
    other = parse_sweep(sweep(analysis={"type": "simulate", "duration_periods": 3,
                                        "window_periods": 1}))
    assert make_id(resolve(a, base), other.analysis, other.outputs) != ida


def test_command_line_reports_a_bad_sweep_file_in_one_line_naming_the_key(tmp_path, capsys):
    from drillriser_ros.cli import main

    bad = tmp_path / "bad.yaml"
    bad.write_text("base: paper_2000m.yaml\nparameters:\n  riser.wal_thickness: [0.02]\n")
    assert main(["sweep", str(bad), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "sweep file key parameters.riser.wal_thickness" in err
    assert not (tmp_path / "out").exists()  # nothing is written for an invalid sweep
    missing = tmp_path / "missing_base.yaml"
    missing.write_text("base: nowhere.yaml\nparameters: {water_depth: [300]}\n")
    assert main(["sweep", str(missing), "--out", str(tmp_path / "out")]) == 2
    assert "case file 'nowhere.yaml' not found" in capsys.readouterr().err


def test_modes_sweep_in_process_and_tty_progress(tmp_path):
    import io

    import pandas as pd

    from drillriser_ros.sweep.plan import plan_sweep
    from drillriser_ros.sweep.runner import run_plan

    sweep = tmp_path / "modes.yaml"
    sweep.write_text("base: paper_2000m.yaml\nset: {mesh.element_length: 50.0}\n"
                     "parameters: {water_depth: [300, 600]}\n"
                     "analysis: {type: modes, count: 4}\n")

    class Tty(io.StringIO):
        def isatty(self) -> bool:
            return True

    stream = Tty()
    run = run_plan(plan_sweep(sweep), tmp_path / "out", workers=0, stream=stream)
    assert (run.computed, run.failed) == (2, 0)
    s = pd.read_parquet(tmp_path / "out" / "summary.parquet")
    f = s["mode_1_frequency_Hz"].to_numpy()
    assert 0 < f[1] < f[0]  # the longer riser has the lower fundamental frequency
    assert "riser_mode_4_shape" in pd.read_parquet(tmp_path / "out" / "results.parquet")
    text = stream.getvalue()
    assert "\r" in text and "2/2 cases: 2 done, 0 failed" in text


def test_tables_fall_back_to_csv_without_pyarrow(tmp_path, monkeypatch):
    import io

    from drillriser_ros.sweep import tables
    from drillriser_ros.sweep.plan import plan_sweep
    from drillriser_ros.sweep.runner import run_plan

    monkeypatch.setattr(tables, "table_format", lambda: "csv")
    sweep = tmp_path / "csv.yaml"
    sweep.write_text("base: paper_2000m.yaml\nset: {mesh.element_length: 50.0}\n"
                     "parameters: {water_depth: [300, 400]}\n")
    out = tmp_path / "out"
    run_plan(plan_sweep(sweep), out, workers=0, stream=io.StringIO())
    assert sorted(p.name for p in out.glob("*.csv")) == ["results.csv", "summary.csv"]
    assert not list(out.glob("*.parquet"))
    summary = tables.read_frame(out / "summary")
    assert summary["status"].tolist() == ["ok", "ok"]
    assert summary["water_depth"].tolist() == [300.0, 400.0]
    again = run_plan(plan_sweep(sweep), out, workers=0, resume=True, stream=io.StringIO())
    assert again.skipped == 2
