"""Replay accumulates fatigue damage from a recording deterministically and reports the
`fatigue` and `viv` statuses (coarse case, a few seconds of synthetic rig feed)."""

from __future__ import annotations

import numpy as np
import pytest

from drillriser_ros.io.case_file import load_case
from drillriser_ros.io.mcap import read as mcap_read
from drillriser_ros.replay import ReplaySettings, load_recording, replay, write_synthetic_recording

pytestmark = pytest.mark.io

DEPTH = 500.0


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("replay_fatigue")
    feed = d / "feed.mcap"
    write_synthetic_recording(feed, 6.0, offset_rate=5.0, sea_state_every=2.0,
                              water_depth=DEPTH)
    case = load_case(None, {"water_depth": DEPTH, "mesh.element_length": 25.0,
                            "fatigue.block_length": 1.0, "environment.wave.ramp_time": 1.0})
    rec = load_recording(feed)
    outs = []
    for k in range(2):
        out = d / f"out{k}.mcap"
        replay(rec, case, out, ReplaySettings(markers=False))
        outs.append(out)
    return outs


def _messages(path, topic):
    return [m for m in mcap_read.scan(path, topics=[topic]).messages]


def test_replay_writes_the_same_damage_every_time(runs) -> None:
    a, b = (_messages(p, "/riser/fatigue") for p in runs)
    assert len(a) >= 6 and len(a) == len(b)
    assert [m.data for m in a] == [m.data for m in b]  # byte for byte
    assert [m.log_time for m in a] == [m.log_time for m in b]


def test_replay_accumulates_damage_and_reports_statuses(runs) -> None:
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import PointCloud2

    from drillriser_ros.messages.conversions import cloud_to_arrays

    msgs = _messages(runs[0], "/riser/fatigue")
    first = cloud_to_arrays(deserialize_message(msgs[1].data, PointCloud2))
    last = cloud_to_arrays(deserialize_message(msgs[-1].data, PointCloud2))
    assert last["damage"].max() > 0
    assert np.all(last["damage"] >= first["damage"])  # accumulated, never reset
    names = set()
    for m in _messages(runs[0], "/diagnostics"):
        arr = deserialize_message(m.data, DiagnosticArray)
        names |= {s.name for s in arr.status}
    assert {"drillriser: fatigue", "drillriser: viv"} <= names
