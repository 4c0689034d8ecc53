"""A restart after ``kill -9`` is seamless: the fatigue damage continues from the state file
(at most the block in progress lost), the killed recording is recovered with at most a second
lost, and the watch circle is computed again.

``drillriser node`` runs as a rig starts it (a subprocess on loopback, its own domain, the
coarse case, ``--mcap`` and ``fatigue.state_file``), is killed with SIGKILL, recovered with
``drillriser mcap-info --recover`` and started again on the same state file.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from drillriser_ros.io.fatigue_state import load_state
from drillriser_ros.io.mcap import read as mcap_read

pytestmark = [pytest.mark.ros, pytest.mark.io]

ROOT = Path(__file__).resolve().parents[2]
CASE = Path(__file__).resolve().parent / "cases" / "coarse_500m.yaml"
#: A domain of its own (63-69 are the live-twin tests'), so no other test's node is met.
DOMAIN = os.environ.get("DRILLRISER_TEST_RESTART_DOMAIN_ID", "62")
MAIN = "import sys; from drillriser_ros.cli import main; sys.exit(main(sys.argv[1:]))"
#: Fatigue block [s]: short, so that a few are counted before the kill.
BLOCK_S = 2.0
#: Blocks saved before the node is killed.
BLOCKS_BEFORE_KILL = 3
#: Wall-clock bound on the node reaching a moment [s].
WAIT_S = 60.0
#: Most log time the recovery may lose [s] (the requirement: the open chunk, <= 1 s), plus
#: one publish period (0.1 s) between the last message and the kill.
MAX_LOST_S = 1.1


def _node(mcap: Path, state: Path, log: Path) -> subprocess.Popen:
    env = dict(os.environ, ROS_DOMAIN_ID=DOMAIN)  # loopback profile from test/conftest.py
    args = ["node", "--case", str(CASE), "--set", f"fatigue.block_length={BLOCK_S}",
            "--mcap", str(mcap), "--mcap-profile", "full",
            "--ros-args", "-p", f"fatigue.state_file:={state}"]
    out = open(log, "w")  # noqa: SIM115 - closed by the caller through the process
    return subprocess.Popen([sys.executable, "-c", MAIN, *args], cwd=ROOT, env=env,
                            stdout=out, stderr=subprocess.STDOUT, text=True)


def _wait(what: str, ok, proc: subprocess.Popen, log: Path) -> None:
    deadline = time.monotonic() + WAIT_S
    while time.monotonic() < deadline:
        if ok():
            return
        assert proc.poll() is None, log.read_text()
        time.sleep(0.1)
    pytest.fail(f"{what} within {WAIT_S} s: {log.read_text()[-2000:]}")


def _blocks(state: Path) -> int:
    try:
        payload = load_state(state)
    except Exception:  # noqa: BLE001 - being written: try again
        return 0
    return int(payload.get("blocks", 0)) if payload else 0


def _circles(path: Path) -> int:
    """riser/watch_circle messages in the (growing) recording ``path``."""
    try:
        topics = mcap_read.scan(path, keep_messages=False).topics()
    except mcap_read.McapReadError:
        return 0
    return topics.get("/riser/watch_circle", {}).get("count", 0)


def _statuses(path: Path) -> list[tuple[int, dict[str, tuple[int, dict[str, str]]]]]:
    """(log time, {status name: (level, key/values)}) of every /diagnostics of ``path``."""
    s = mcap_read.scan(path, topics=["/diagnostics"])
    return [(raw.log_time, {st.name: (st.level, {kv.key: kv.value for kv in st.values})
                            for st in msg.status})
            for raw, msg in mcap_read.decoded(s)]


def test_kill_9_and_restart_continue_the_damage_the_recording_and_the_watch_circle(tmp_path):
    state, first, second = tmp_path / "fatigue.json", tmp_path / "one.mcap", tmp_path / "two.mcap"
    log1, log2 = tmp_path / "one.log", tmp_path / "two.log"
    node = _node(first, state, log1)
    try:
        _wait(f"{BLOCKS_BEFORE_KILL} fatigue blocks saved",
              lambda: _blocks(state) >= BLOCKS_BEFORE_KILL, node, log1)
        time.sleep(0.5 * BLOCK_S)  # into the next block: the one a kill loses
        saved = load_state(state)
        kill_ns = time.time_ns()
        node.send_signal(signal.SIGKILL)
        node.wait(timeout=30)
    finally:
        if node.poll() is None:
            node.kill()
            node.wait(timeout=10)
    assert node.returncode == -signal.SIGKILL

    # the killed recording: everything but the open chunk recovered
    recovered = tmp_path / "one_recovered.mcap"
    info = subprocess.run([sys.executable, "-c", MAIN, "mcap-info", str(first), "--recover",
                           str(recovered)], cwd=ROOT, capture_output=True, text=True,
                          timeout=120)
    assert info.returncode == 0, info.stderr
    assert "INCOMPLETE" in info.stdout, info.stdout
    r = mcap_read.scan(recovered)
    assert r.complete and r.topics()["/riser/joint_states"]["count"] > 0
    lost_s = (kill_ns - r.last_ns) / 1e9
    assert 0 <= lost_s <= MAX_LOST_S, f"{lost_s:.2f} s lost"
    before = _statuses(recovered)
    model_time_before = max(float(d["drillriser: solver"][1]["model_time_s"])
                            for _, d in before if "drillriser: solver" in d)
    counted_before = float(saved["counter"]["duration_s"])

    # the restart on the same state file
    node = _node(second, state, log2)
    try:
        _wait("'continued from' printed", lambda: "continued from" in log2.read_text(),
              node, log2)
        _wait("a fatigue block saved after the restart",
              lambda: _blocks(state) > int(saved["blocks"]), node, log2)
        _wait("a watch circle computed again", lambda: _circles(second) > 0, node, log2)
        time.sleep(1.5)  # a /diagnostics with the new circle's status
        node.send_signal(signal.SIGINT)
        node.wait(timeout=30)
    finally:
        if node.poll() is None:
            node.kill()
            node.wait(timeout=10)
    text = log2.read_text()
    line = next(ln for ln in text.splitlines() if "continued from" in ln)
    print(f"recovery lost {lost_s:.2f} s; model time before the kill {model_time_before:.1f} s, "
          f"counted {counted_before:.1f} s; restart: {line.strip()}")
    assert str(state) in line and f"({counted_before:.0f} s counted before)" in line, line
    # at most the block in progress lost, and the model time of the start-up
    assert model_time_before - counted_before <= BLOCK_S + 1.0 + 1e-9, (
        model_time_before, counted_before)
    after = load_state(state)
    assert float(after["counter"]["duration_s"]) > counted_before
    assert int(after["blocks"]) > int(saved["blocks"])

    s = mcap_read.scan(second)
    assert s.complete
    assert s.topics().get("/riser/watch_circle", {}).get("count", 0) > 0
    last = _statuses(second)[-1][1]
    level, kv = last["drillriser: fatigue"]
    assert kv["state"] == "loaded", kv
    assert float(kv["counted_s"]) > counted_before
    circle_level, circle = last["drillriser: watch_circle"]
    assert int(circle.get("circles_computed", 0)) >= 1 and circle_level in (0, 1, 2), circle
