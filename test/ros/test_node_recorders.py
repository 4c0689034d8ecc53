"""``drillriser node --mcap FILE --rerun FILE.rrd`` records the live run (as make demo does)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = [pytest.mark.ros, pytest.mark.io]

ROOT = Path(__file__).resolve().parents[2]
CASE = Path(__file__).resolve().parent / "cases" / "coarse_500m.yaml"
#: Its own domain: never meets the other tests' nodes.
DOMAIN = os.environ.get("DRILLRISER_TEST_RECORDER_DOMAIN_ID", "65")
MAIN = "import sys; from drillriser_ros.cli import main; sys.exit(main(sys.argv[1:]))"


def test_node_writes_a_complete_mcap_and_an_rrd(tmp_path: Path) -> None:
    mcap, rrd, summary = tmp_path / "live.mcap", tmp_path / "live.rrd", tmp_path / "s.json"
    env = dict(os.environ, ROS_DOMAIN_ID=DOMAIN)  # loopback profile from test/conftest.py
    res = subprocess.run([sys.executable, "-c", MAIN, "node", "--case", str(CASE),
                          "--duration", "4", "--mcap", str(mcap), "--rerun", str(rrd),
                          "--summary", str(summary)],
                         cwd=ROOT, env=env, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert "recording to" in res.stdout and "streaming to Rerun" in res.stdout
    diags = json.loads(summary.read_text())["diagnostics"]
    assert diags["drillriser: recording"]["level"] == 0
    info = subprocess.run([sys.executable, "-c", MAIN, "mcap-info", str(mcap)], cwd=ROOT,
                          env=env, capture_output=True, text=True, timeout=60)
    assert info.returncode == 0, info.stderr
    assert "complete" in info.stdout and "/riser/joint_states" in info.stdout
    # an independent reader decodes it
    from mcap_ros2.reader import read_ros2_messages

    topics = {m.channel.topic for m in read_ros2_messages(str(mcap))}
    assert {"/riser/joint_states", "/riser/profile", "/diagnostics"} <= topics
    assert rrd.stat().st_size > 10_000
    # Rerun's own MCAP loader reads the recording too
    rerun = Path(sys.prefix) / "bin" / "rerun"
    conv = subprocess.run([str(rerun), "mcap", "convert", str(mcap), "-o",
                           str(tmp_path / "from_mcap.rrd")], capture_output=True, text=True,
                          timeout=120)
    assert conv.returncode == 0, conv.stderr
    assert (tmp_path / "from_mcap.rrd").stat().st_size > 10_000
