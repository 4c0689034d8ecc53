"""``drillriser fatigue`` and ``drillriser viv``: the tables, a recount of the written stress
history, the figures, and one-line errors."""

from __future__ import annotations

import json
import math

import numpy as np
from cli_helpers import CASE, COARSE, assert_png, run_cli

from drillriser_ros.assessments.fatigue import SECONDS_PER_YEAR, rainflow
from drillriser_ros.assessments.sn_curves import sn_curve
from drillriser_ros.io.tables import read_csv

SHORT = ["--duration", "30", "--skip", "5"]


def test_fatigue_outputs_and_recount(tmp_path, capsys):
    out = tmp_path / "fat"
    # a 20 s rate window: the 25 s counted establish the rate, so lives are given
    code, stdout, _ = run_cli(capsys, "fatigue", CASE, *SHORT, "--out", out,
                              "--set", "fatigue.rate_window=20")
    assert code == 0, stdout
    assert "shortest life" in stdout
    table = read_csv(out / "fatigue.csv")
    assert list(table)[:6] == ["z_m", "pipe", "damage", "damage_per_year", "life_years",
                               "curve"]
    pipes = set(table["pipe"])
    assert pipes == {"riser", "wellhead", "drillstring"}
    riser = table["pipe"] == "riser"
    assert riser.sum() == 201  # every node level of the 10 m mesh
    assert set(table["curve"][riser]) == {"F1 seawater_cp"}
    counted = 25.0
    np.testing.assert_allclose(table["damage_per_year"],
                               table["damage"] * SECONDS_PER_YEAR / counted, rtol=1e-9)
    pos = table["damage_per_year"] > 0
    np.testing.assert_allclose(table["life_years"][pos], 1 / table["damage_per_year"][pos],
                               rtol=1e-12)
    # anyone can recount the written history: same damage as the table's worst entry
    hist = read_csv(out / "stress_history.csv")
    names = list(hist)
    assert names[0] == "time_s" and len(names) == 4
    assert hist["time_s"].size == 250
    first = names[1]
    pipe = first.split("_z")[0]
    curve = sn_curve(*{"riser": ("F1", "seawater_cp"), "wellhead": ("E", "seawater_cp"),
                       "drillstring": ("B1", "air")}[pipe])
    thickness = 0.0191 if pipe != "drillstring" else 0.00917
    r, c = rainflow(hist[first])
    recount = curve.damage(r, c, thickness)
    assert math.isclose(recount, max(table["damage"]), rel_tol=1e-12)  # summation order only
    summary = json.loads((out / "summary.json").read_text())
    f = summary["fatigue"]
    assert f["required_life_years"] == 200.0 and f["hot_spots"] > 201 * 8
    assert math.isclose(f["shortest_life_years"], min(table["life_years"]), rel_tol=1e-12)
    assert_png(out / "figures" / "fatigue.png")


def test_fatigue_gives_no_life_from_less_than_the_rate_window(tmp_path, capsys):
    out = tmp_path / "fat"
    code, stdout, _ = run_cli(capsys, "fatigue", CASE, *COARSE, "--duration", "12", "--skip",
                              "2", "--out", out, "--no-figures")
    assert code == 0, stdout
    assert "damage rate not established: 10 s counted, less than the 600 s rate window" \
        in stdout
    assert "shortest life" not in stdout and "years" not in stdout
    table = read_csv(out / "fatigue.csv")
    assert np.all(np.isnan(table["life_years"])) and np.all(table["damage"] >= 0)
    f = json.loads((out / "summary.json").read_text())["fatigue"]
    assert f["rate_established"] is False and f["rate_window_s"] == 600.0
    assert f["shortest_life_years"] is None and f["acceptable"] is None
    assert all(w["life_years"] is None for w in f["worst"].values())


def test_viv_outputs(tmp_path, capsys):
    out = tmp_path / "viv"
    code, stdout, _ = run_cli(capsys, "viv", CASE, *COARSE, "--out", out)
    assert code == 0
    assert stdout.startswith("viv: ")
    table = read_csv(out / "viv.csv")
    assert list(table)[:5] == ["mode", "frequency_hz", "power_in_fraction", "excited",
                               "reduced_velocity_max"]
    assert np.all(np.diff(table["frequency_hz"]) >= 0)
    assert np.all((table["power_in_fraction"] >= 0) & (table["power_in_fraction"] <= 1))
    excited = table["excited"] == "true"
    assert np.all(table["power_in_fraction"][excited] >= 0.1)
    prof = read_csv(out / "viv_profile.csv")
    np.testing.assert_allclose(prof["shedding_frequency_hz"],
                               0.2 * prof["current_speed_m_s"] / prof["diameter_m"],
                               rtol=1e-12)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["viv"]["highest_mode_frequency_hz"] >= \
        1.2 * summary["viv"]["max_shedding_frequency_hz"]
    assert_png(out / "figures" / "viv.png")


def test_bad_input_is_one_line(tmp_path, capsys):
    for argv in (["fatigue", CASE, "--out", tmp_path / "a", "--duration", "-3"],
                 ["fatigue", CASE, "--out", tmp_path / "b", "--duration", "10", "--skip", "20"],
                 ["fatigue", CASE, "--out", tmp_path / "c", "--set", "fatigue.riser_curve=X"],
                 ["viv", CASE, "--out", tmp_path / "d", "--set", "viv.strouhal=2"]):
        code, _, err = run_cli(capsys, *argv)
        assert code == 2, argv
        assert len(err.strip().splitlines()) == 1 and "error" in err, err


def test_doc_examples_run(tmp_path, capsys, monkeypatch):
    import re
    import shlex

    from cli_helpers import ROOT

    text = (ROOT / "docs" / "fatigue_viv.md").read_text(encoding="utf-8")
    lines = [ln.strip() for b in re.findall(r"```sh\n(.*?)```", text, flags=re.S)
             for ln in b.splitlines() if ln.strip().startswith("drillriser ")]
    assert {shlex.split(ln)[1] for ln in lines} == {"fatigue", "viv"}
    monkeypatch.chdir(ROOT)
    for line in lines:
        argv = shlex.split(line)[1:]
        i = argv.index("--out")
        argv[i + 1] = str(tmp_path / argv[i + 1])
        if "--rerun" in argv:
            j = argv.index("--rerun")
            argv[j + 1] = str(tmp_path / "viv.rrd")
        argv += ["--no-figures"]
        if argv[0] == "fatigue":
            argv += SHORT  # 30 s instead of 300 s (the last option wins)
        else:
            argv += COARSE
        code, _, err = run_cli(capsys, *argv)
        assert code == 0, err
        assert (tmp_path / shlex.split(line)[shlex.split(line).index("--out") + 1]
                / "summary.json").is_file()
    assert (tmp_path / "viv.rrd").stat().st_size > 1000
