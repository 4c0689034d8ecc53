"""A campaign of recordings replayed on Dask (a loopback LocalCluster): one output per
recording, the table of fatigue damage and first alarms, a corrupt file reported while the
others go on, ``--resume``. Coarse case (500 m, 25 m elements) and 3 s recordings."""

import csv
import json

import pytest

from drillriser_ros.cli import main
from drillriser_ros.commands.replay_campaign import output_names, recordings
from drillriser_ros.io.mcap import read as mcap_read
from drillriser_ros.replay import write_synthetic_recording

pytestmark = pytest.mark.io

DEPTH = 500.0
#: Coarse case; fatigue blocks of 1 s so that 3 s count some damage.
CASE = ["--set", f"water_depth={DEPTH}", "--set", "mesh.element_length=25",
        "--set", "fatigue.block_length=1.0", "--set", "environment.wave.ramp_time=1.0"]


@pytest.fixture
def campaign(tmp_path):
    rigs = tmp_path / "rigs"
    rigs.mkdir()
    for k, name in enumerate(("day1", "day2")):
        write_synthetic_recording(rigs / f"{name}.mcap", 3.0, offset_rate=5.0,
                                  sea_state_every=2.0, water_depth=DEPTH,
                                  start_ns=1_700_000_000_000_000_000 + k * 86_400 * 10**9)
    (rigs / "broken.mcap").write_bytes(b"\x89MCAP0\r\n" + b"not a recording" * 20)
    return rigs, tmp_path / "out"


def _table(out):
    with open(out / "campaign.csv", newline="") as f:
        return {r["recording"]: r for r in csv.DictReader(f)}


def test_a_campaign_replays_each_recording_and_reports_the_corrupt_one(campaign, capsys):
    rigs, out = campaign
    code = main(["replay", str(rigs), "--out", str(out), "--workers", "1", *CASE])
    assert code == 1  # a recording failed
    err = capsys.readouterr()
    assert "broken.mcap FAILED" in err.err
    assert "2 replayed, 1 failed, 0 skipped (resume) of 3" in err.out
    assert "tcp://127.0.0.1:" in err.out  # the loopback LocalCluster
    assert sorted(p.name for p in out.glob("*.mcap")) == ["day1.mcap", "day2.mcap"]
    for name in ("day1", "day2"):
        s = mcap_read.scan(out / f"{name}.mcap")
        assert s.complete and s.topics()["/riser/joint_states"]["count"] == 31
    rows = _table(out)
    assert list(rows) == [str(rigs / n) for n in ("broken.mcap", "day1.mcap", "day2.mcap")] + [
        "total"]
    broken = rows[str(rigs / "broken.mcap")]
    assert broken["status"] == "failed" and "broken.mcap" in broken["error"]
    assert broken["output"] == ""
    day1, day2 = rows[str(rigs / "day1.mcap")], rows[str(rigs / "day2.mcap")]
    for r in (day1, day2):
        assert r["status"] == "ok" and float(r["model_time_s"]) == pytest.approx(3.0)
        assert float(r["fatigue_damage_max"]) > 0 and r["fatigue_damage_pipe"]
        # the paper case's alarms: the first WARN/ERROR at the first /diagnostics
        assert float(r["first_warn_s"]) == 0.0 and "drillriser: " in r["first_warn"]
    total = rows["total"]
    assert total["status"] == "2 of 3 replayed" and "broken.mcap" in total["error"]
    assert float(total["model_time_s"]) == pytest.approx(6.0)
    # Miner's sum node by node: at least each recording's peak, at most the sum of peaks
    peaks = [float(r["fatigue_damage_max"]) for r in (day1, day2)]
    assert max(peaks) <= float(total["fatigue_damage_max"]) <= sum(peaks) * (1 + 1e-12)
    data = json.loads((out / "campaign.json").read_text())
    assert [r["recording"] for r in data["recordings"]] == list(rows)[:-1]
    assert data["total"]["fatigue_damage_max"] == pytest.approx(
        float(total["fatigue_damage_max"]))

    # --resume: the two done are skipped (outputs untouched), the broken one is tried again
    stamps = {p.name: p.stat().st_mtime_ns for p in out.glob("*.mcap")}
    code = main(["replay", str(rigs / "day1.mcap"), str(rigs / "day2.mcap"),
                 str(rigs / "broken.mcap"), "--out", str(out), "--workers", "0", "--resume",
                 *CASE])
    assert code == 1
    err = capsys.readouterr()
    assert "0 replayed, 1 failed, 2 skipped (resume) of 3" in err.out
    assert "day1.mcap ok" not in err.err and "broken.mcap FAILED" in err.err
    assert {p.name: p.stat().st_mtime_ns for p in out.glob("*.mcap")} == stamps
    again = _table(out)
    assert again["total"]["fatigue_damage_max"] == total["fatigue_damage_max"]


def test_recordings_and_output_names(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    for p in ("a/x.mcap", "a/y.mcap", "b/x.mcap", "a/notes.txt"):
        (tmp_path / p).write_bytes(b"")
    found = recordings([tmp_path / "a", tmp_path / "b" / "x.mcap", tmp_path / "a" / "x.mcap"])
    assert [str(p.relative_to(tmp_path)) for p in found] == ["a/x.mcap", "a/y.mcap", "b/x.mcap"]
    assert output_names(found) == ["x", "y", "x_2"]


def test_a_campaign_wants_an_output_folder(campaign, capsys):
    rigs, out = campaign
    assert main(["replay", str(rigs), "--out", str(out / "one.mcap")]) == 2
    assert "a campaign writes a folder" in capsys.readouterr().err
    assert main(["replay", str(rigs), str(rigs / "nothere.mcap"), "--out", str(out)]) == 2
    assert "no such file" in capsys.readouterr().err
