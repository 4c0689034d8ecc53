"""``drillriser node`` / ``drillriser feed`` as a user runs them (subprocesses, loopback)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.ros

ROOT = Path(__file__).resolve().parents[2]
CASE = Path(__file__).resolve().parent / "cases" / "coarse_500m.yaml"
#: A second private domain so a CLI run never meets the in-process tests' nodes.
CLI_DOMAIN = os.environ.get("DRILLRISER_TEST_CLI_DOMAIN_ID", "64")


#: The console script's entry point (``-m drillriser_ros.cli`` would import cli twice).
MAIN = "import sys; from drillriser_ros.cli import main; sys.exit(main(sys.argv[1:]))"


def _run(*args: str, timeout: float = 120.0) -> subprocess.CompletedProcess:
    env = dict(os.environ, ROS_DOMAIN_ID=CLI_DOMAIN)  # loopback profile from test/conftest.py
    return subprocess.run([sys.executable, "-c", MAIN, *args], cwd=ROOT,
                          env=env, capture_output=True, text=True, timeout=timeout)


def test_node_runs_with_the_params_file_and_writes_a_summary(tmp_path):
    summary = tmp_path / "summary.json"
    res = _run("node", "--case", str(CASE), "--set", "time.step=0.5", "--duration", "3",
               "--summary", str(summary), "--ros-args", "--params-file",
               str(ROOT / "config" / "drillriser.yaml"),
               "-p", "alarms.mode:=connected_non_drilling")
    assert res.returncode == 0, res.stderr
    assert "live twin of 'coarse_500m_test' running" in res.stdout
    data = json.loads(summary.read_text())
    diags = data["diagnostics"]
    assert "drillriser: lower_flex_joint_angle" in diags
    assert "connected_non_drilling" in diags["drillriser: lower_flex_joint_angle"]["message"]
    assert diags["drillriser: top_tension"]["level"] == 2  # ratio 1.2 < API minimum
    # each alarm level change is one log line at its severity
    logged = res.stdout + res.stderr
    assert "[ERROR]" in logged and "drillriser: top_tension: OK -> ERROR" in logged
    assert data["steps"] >= 1


@pytest.mark.parametrize("args,words", [
    (("node", "--case", "no_such_case.yaml"), "no such file: no_such_case.yaml"),
    (("node", "--duration", "-1"), "--duration"),
    (("node", "--set", "mesh.element_length"), "key=value"),
    (("node", "--case", str(CASE), "--ros-args", "-p", "publish_rate:=1000.0"), "publish_rate"),
    (("feed", "--duration", "0"), "--duration"),
])
def test_bad_input_is_one_line_and_exit_2(args, words):
    res = _run(*args)
    assert res.returncode == 2, (res.stdout, res.stderr)
    lines = [ln for ln in res.stderr.splitlines() if ln.startswith("drillriser")]
    assert lines and words in lines[-1], res.stderr
    assert "Traceback" not in res.stderr
