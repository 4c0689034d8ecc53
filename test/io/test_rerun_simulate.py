"""``drillriser simulate --rerun FILE.rrd`` records the run for the Rerun viewer."""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import numpy as np
import pytest
from rerun.chunk import RrdReader

from drillriser_ros.cli import main
from drillriser_ros.io.rerun import blueprint as paths

pytestmark = pytest.mark.io

CASE = Path(__file__).resolve().parents[2] / "config" / "cases" / "paper_2000m.yaml"
#: 2 wave periods (18 s) of the paper case; the hook logs every T/8 = 1.125 s of model time.
SHORT = ["--duration-periods", "2", "--window-periods", "1", "--no-figures"]


def test_simulate_writes_rrd(tmp_path):
    rrd = tmp_path / "rec" / "run.rrd"
    so, se = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(so), contextlib.redirect_stderr(se):
        code = main(["simulate", str(CASE), *SHORT, "--out", str(tmp_path / "out"),
                     "--rerun", str(rrd)])
    assert code == 0, se.getvalue()
    reader = RrdReader(rrd)
    assert len(reader.blueprints()) == 1
    times = []
    for chunk in reader.stream():
        if chunk.entity_path == f"/{paths.TRUE_RISER}" and not chunk.is_static:
            rb = chunk.to_record_batch()
            times += rb.column(paths.TIMELINE).cast("int64").to_pylist()
    t = np.sort(np.array(times)) * 1e-9
    assert 14 <= t.size <= 17  # 18 s every 1.125 s (start and rounding give +-1)
    assert np.all(np.diff(t) >= 1.125 - 1e-6)


def test_simulate_rejects_bad_rerun_target(tmp_path, capsys):
    code = main(["simulate", str(CASE), *SHORT, "--out", str(tmp_path / "o"),
                 "--rerun", str(tmp_path / "run.txt")])
    assert code == 2
    assert "--rerun" in capsys.readouterr().err


def test_simulate_recording_carries_the_alarms_and_the_watch_circle(tmp_path):
    """The operational case 60 m off: the lower flex joint's mean (about 3.1 deg) is above its
    2 deg limit from the start, so the recording's alarm log holds that ERROR as the node
    would raise it; the watch circle and the vessel on it are drawn without ROS."""
    from test_rerun_sink import read_rrd

    from drillriser_ros.io.rerun import watch_circle as wc

    case = CASE.with_name("deepwater_2000m_operational.yaml")
    rrd = tmp_path / "run.rrd"
    so, se = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(so), contextlib.redirect_stderr(se):
        code = main(["simulate", str(case), *SHORT, "--set", "vessel.offset_x=60",
                     "--set", "mesh.element_length=40", "--out", str(tmp_path / "out"),
                     "--rerun", str(rrd)])
    assert code == 0, se.getvalue()
    temporal, _, _ = read_rrd(rrd)
    alarms = [(r["TextLog:level"][0], r["TextLog:text"][0])
              for _, r in temporal[f"/{paths.ALARMS}"]]
    mean = [a for a in alarms if a[1].startswith("drillriser: lower_flex_joint_mean_angle: ")]
    assert mean and mean[0][0] == "ERROR", alarms
    assert "OK -> ERROR: lower flex joint mean 3.1" in mean[0][1]
    assert "s so far (60 s window) (limit 2.00 deg, drilling)" in mean[0][1]
    for name in ("yellow", "red", "legend"):
        assert len(temporal[f"/{wc.POLAR}/{name}"]) == 1, name
    assert len(temporal[f"/{wc.POLAR}/vessel"]) == len(temporal[f"/{paths.TRUE_RISER}"])
    vessel = temporal[f"/{wc.POLAR}/vessel"][0][1]["Points2D:positions"][0]
    assert vessel == pytest.approx([60.0, 0.0], abs=1e-3)  # north up: y is -north
