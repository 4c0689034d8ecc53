"""``drillriser replay`` reproduces the watch circle: markers and statuses, the same on
every run (the circle runs in process at model time)."""

from __future__ import annotations

from pathlib import Path

import pytest

from drillriser_ros.cli import main
from drillriser_ros.io.mcap import read as mcap_read
from drillriser_ros.replay import payloads, write_synthetic_recording

pytestmark = pytest.mark.io

CASE = Path(__file__).resolve().parents[2] / "config" / "cases" / \
    "deepwater_2000m_operational.yaml"
SETS = ["--set", "mesh.element_length=100"]


def test_replay_writes_the_watch_circle_deterministically(tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.serialization import deserialize_message

    feed = tmp_path / "feed.mcap"
    write_synthetic_recording(feed, 4.0, offset_rate=2.0, sea_state_every=2.0, profile=False)
    outs = []
    for name in ("a.mcap", "b.mcap"):
        out = tmp_path / name
        assert main(["replay", str(feed), "--out", str(out), "--case", str(CASE), *SETS]) == 0
        outs.append(out)
    topics = mcap_read.scan(outs[0]).topics()
    assert topics["/riser/watch_circle"]["count"] >= 4  # 1 Hz of model time from t = 0
    a = payloads(outs[0], ["/riser/watch_circle", "/diagnostics"])
    b = payloads(outs[1], ["/riser/watch_circle", "/diagnostics"])
    assert a == b and a
    last = [p for p in a if p[0] == "/diagnostics"][-1][2]
    names = {s.name: s for s in deserialize_message(last, DiagnosticArray).status}
    st = names["drillriser: watch_circle"]
    assert any(kv.key == "distance_to_red_m" for kv in st.values)
    keys = {kv.key for kv in st.values}  # the drift-off and the drive-off, separately
    assert {"drift_off_time_to_pod_s", "drive_off_time_to_pod_s", "drive_off_time_to_red_s",
            "drive_off_governing", "drive_off_heading_deg", "drive_off_note"} <= keys
    assert "drillriser: tension_advice" in names
