"""``drillriser simulate``: envelope, series, summary and figures of a short run."""

from __future__ import annotations

import contextlib
import io
import json

import numpy as np
import pytest
from cli_helpers import CASE, SHORT, assert_png, run_cli

from drillriser_ros.cli import main
from drillriser_ros.engine.analysis import SERIES, simulate
from drillriser_ros.io.case_file import load_case
from drillriser_ros.io.tables import read_csv

FIGURES = ["riser_deflection", "riser_moment", "riser_von_mises", "ds_deflection", "ds_moment",
           "ds_von_mises", "riser_rotation", "flex_joints", "responses", "compare_riser_alone"]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """One short run with the riser-alone comparison: (out dir, exit code, stdout, stderr)."""
    out = tmp_path_factory.mktemp("simulate") / "paper"
    so, se = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(so), contextlib.redirect_stderr(se):
        code = main(["simulate", str(CASE), *SHORT, "--compare-riser-alone", "--out", str(out)])
    return out, code, so.getvalue(), se.getvalue()


@pytest.fixture(scope="module")
def engine():
    """The engine's own result for the same case and durations."""
    case = load_case(CASE, {"time.duration_periods": 2, "time.window_periods": 1})
    return simulate(case)


def test_exit_code_and_progress_summary(run):
    _, code, stdout, stderr = run
    assert code == 0
    assert "max riser deflection" in stdout
    # stderr is not a terminal here: no bar, one summary line per run (and a plain progress
    # line every LOG_INTERVAL seconds should a loaded machine make a run take that long)
    lines = stderr.splitlines()
    summaries = [s for s in lines if " steps, " in s]
    assert len(summaries) == 2, stderr
    assert summaries[0].startswith("simulate: 180 steps, 18.0 s simulated in")
    assert summaries[1].startswith("simulate (riser alone): 180 steps")
    assert all("/180 steps  t = " in s for s in lines if s not in summaries), stderr
    assert "\r" not in stderr
    assert "Rerun" not in stdout and "x real time; wrote" in stdout


def test_envelope_equals_engine(run, engine):
    out = run[0]
    table = read_csv(out / "envelope.csv")
    assert list(table)[:2] == ["z_m", "depth_m"]
    for q in ("riser_deflection_m", "riser_moment_Nm", "riser_von_mises_Pa",
              "riser_rotation_rad", "ds_deflection_m", "ds_moment_Nm", "contact_force_N"):
        for stat in ("min", "max", "mean", "std"):
            np.testing.assert_array_equal(table[f"{q}_{stat}"], engine.envelopes[q][stat])
    alone = read_csv(out / "envelope_riser_alone.csv")
    assert "riser_deflection_m_max" in alone
    assert not [k for k in alone if k.startswith("ds_")]


def test_timeseries_has_every_channel(run, engine):
    table = read_csv(run[0] / "timeseries.csv")
    assert list(table) == ["time_s", *SERIES, "newton_iterations"]
    np.testing.assert_array_equal(table["time_s"], engine.time)
    np.testing.assert_array_equal(table["upper_flex_joint_deg"],
                                  engine.series["upper_flex_joint_deg"])
    np.testing.assert_array_equal(table["newton_iterations"], engine.iterations)


def test_summary_numbers(run, engine):
    s = json.loads((run[0] / "summary.json").read_text())
    env = engine.envelopes["riser_deflection_m"]["max"]
    i = int(np.argmax(env))
    m = s["maxima"]["riser_deflection_m"]
    assert m["value"] == pytest.approx(float(env.max()), rel=1e-12, abs=1e-12)
    assert m["z_m"] == engine.z[i] and m["depth_m"] == 2000.0 - engine.z[i]
    assert s["minima"]["riser_x_m"]["value"] == pytest.approx(
        float(engine.envelopes["riser_x_m"]["min"].min()), rel=1e-12, abs=1e-12)
    i0 = int(np.searchsorted(engine.time, engine.window_start))
    upper = engine.series["upper_flex_joint_deg"][i0:]
    assert upper.size == 90
    j = s["flex_joints"]["upper"]
    assert j["mean_deg"] == pytest.approx(float(upper.mean()), rel=1e-12)
    assert j["max_deg"] == pytest.approx(float(upper.max()), rel=1e-12)
    assert j["std_deg"] == pytest.approx(float(upper.std()), rel=1e-12, abs=1e-15)
    assert s["time"]["steps"] == 180
    assert s["time"]["duration_s"] == pytest.approx(18.0)
    assert s["time"]["window_s"] == pytest.approx(9.0)
    p = s["performance"]
    assert p["wall_time_s"] > 0 and p["real_time_factor"] > 0
    assert p["newton_iterations_max"] == int(engine.iterations.max())
    assert p["newton_iterations_mean"] == pytest.approx(float(engine.iterations.mean()))
    assert s["case"]["time"]["duration_periods"] == 2.0
    assert s["sections"]["drillstring"]["bending_stiffness_Nm2"] == pytest.approx(2.086e6,
                                                                                   rel=1e-3)
    assert s["riser_alone"]["maxima"]["riser_deflection_m"]["value"] > 0


def test_figures_are_pngs(run):
    for stem in FIGURES:
        assert_png(run[0] / "figures" / f"{stem}.png")


def test_riser_alone_run(tmp_path, capsys):
    out = tmp_path / "alone"
    code, _, stderr = run_cli(capsys, "simulate", CASE, "--set", "drillstring.enabled=false",
                              "--duration-periods", "1", "--window-periods", "0.5",
                              "--out", out)
    assert code == 0, stderr
    table = read_csv(out / "envelope.csv")
    assert "riser_deflection_m_max" in table
    assert not [k for k in table if k.startswith("ds_")]
    s = json.loads((out / "summary.json").read_text())
    assert s["time"]["steps"] == 90 and s["time"]["window_s"] == pytest.approx(4.5)
    assert "ds_deflection_m" not in s["maxima"]
    for stem in ("riser_deflection", "riser_rotation", "flex_joints", "responses"):
        assert_png(out / "figures" / f"{stem}.png")
    assert not (out / "figures" / "ds_deflection.png").exists()


def test_rerun_cost_is_reported_apart_from_the_engine_speed(tmp_path, capsys):
    """With ``--rerun`` the line gives the engine's speed (its own CPU time) and the
    recording's cost apart, and summary.json holds both."""
    out = tmp_path / "o"
    code, stdout, _ = run_cli(capsys, "simulate", CASE, *SHORT, "--no-figures", "--out", out,
                              "--rerun", out / "run.rrd")
    assert code == 0
    line = stdout.splitlines()[-1]
    assert "; engine " in line and "x real time; Rerun recording " in line
    assert "s of CPU (" in line and "% of the run's CPU time); " in line
    perf = json.loads((out / "summary.json").read_text())["performance"]
    assert perf["engine_cpu_time_s"] > 0 and perf["recording_cpu_time_s"] > 0
    assert perf["engine_real_time_factor"] == pytest.approx(18.0 / perf["engine_cpu_time_s"])
    # the engine's CPU time cannot exceed the wall clock of a single-threaded engine
    assert perf["engine_cpu_time_s"] <= perf["wall_time_s"] * 1.01
    assert f"engine {perf['engine_real_time_factor']:.1f}x real time" in line


def test_speed_text():
    from drillriser_ros.commands.simulate import RunTiming, speed_text

    plain = RunTiming(wall_s=2.0, engine_s=1.5)
    assert speed_text({"real_time_factor": 50.0}, plain) == "50.0x real time"
    rec = RunTiming(wall_s=4.0, engine_s=1.0, hooks_s=3.0, hooks=True)
    assert speed_text({"real_time_factor": 25.0, "engine_real_time_factor": 100.0}, rec) == (
        "engine 100.0x real time; Rerun recording 3.0 s of CPU (75 % of the run's CPU time); "
        "4.0 s wall clock")
