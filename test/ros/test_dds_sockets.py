"""Listen only where asked: with the shipped loopback profile (selected by test/conftest.py and
the Makefile) and ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, every socket the node and the feed
receive RTPS traffic on (the domain's well-known discovery and user-data ports) is bound to
127.0.0.1. rmw_fastrtps's LOCALHOST mode adds two ephemeral *sending* sockets (0.0.0.0 and the
host address) that no profile setting removes; the test allows exactly those (ephemeral port,
at most two per process) and nothing else (docs/deployment.md).

The node and the feed run as a user runs them (subprocesses); their sockets are read from
``/proc/<pid>/fd`` and ``/proc/<pid>/net/udp`` / ``udp6`` while they talk to each other. The
feed's samples being accepted by the node shows discovery works under the profile.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from drillriser_ros.ros.dds_profile import (
    LOOPBACK_PROFILE,
    profile_problem,
    rtps_ports,
    udp_sockets,
)

pytestmark = pytest.mark.ros

ROOT = Path(__file__).resolve().parents[2]
CASE = Path(__file__).resolve().parent / "cases" / "coarse_500m.yaml"
#: A private domain for this test (distinct from the other tests' defaults).
DOMAIN = os.environ.get("DRILLRISER_TEST_SOCKETS_DOMAIN_ID", "67")
MAIN = "import sys; from drillriser_ros.cli import main; sys.exit(main(sys.argv[1:]))"


def _start(*args: str) -> subprocess.Popen:
    env = dict(os.environ, ROS_DOMAIN_ID=DOMAIN)  # conftest's profile selection inherited
    return subprocess.Popen([sys.executable, "-c", MAIN, *args], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _tree(pid: int) -> list[int]:
    """``pid`` and its descendants (the ROS wheels may re-execute the interpreter)."""
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        out.append(p)
        for task in Path(f"/proc/{p}/task").glob("*/children"):
            try:
                todo += [int(c) for c in task.read_text().split()]
            except OSError:
                pass
    return out


def _sockets(proc: subprocess.Popen) -> list:
    socks = []
    for p in _tree(proc.pid):
        try:
            socks += udp_sockets(p)
        except OSError:  # exited meanwhile
            pass
    return socks


def _wait_for_participant(proc: subprocess.Popen, who: str) -> None:
    """Until ``proc`` holds its DDS sockets (discovery + user unicast: at least 3)."""
    deadline = time.monotonic() + 90.0
    while len(_sockets(proc)) < 3:
        assert proc.poll() is None, (who, proc.communicate()[1])
        assert time.monotonic() < deadline, f"the {who} opened no DDS sockets"
        time.sleep(0.2)


def test_the_shipped_profile_is_loopback_only():
    assert profile_problem(LOOPBACK_PROFILE) is None
    assert os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(LOOPBACK_PROFILE)


def test_profile_check_refuses_a_profile_that_listens_elsewhere(tmp_path):
    bad = tmp_path / "bad.xml"
    bad.write_text(LOOPBACK_PROFILE.read_text().replace(
        "<address>127.0.0.1</address>\n        </interfaceWhiteList>",
        "<address>127.0.0.1</address>\n          <address>192.0.2.2</address>\n"
        "        </interfaceWhiteList>"))
    assert "allows" in profile_problem(bad)
    env: dict[str, str] = {"FASTRTPS_DEFAULT_PROFILES_FILE": "/somewhere/user.xml",
                           "ROS_STATIC_PEERS": "10.0.0.7"}
    from drillriser_ros.ros.dds_profile import loopback_environment

    assert loopback_environment(env, bad) == "LOCALHOST"  # no profile, user's profile gone
    assert "FASTRTPS_DEFAULT_PROFILES_FILE" not in env and "ROS_STATIC_PEERS" not in env
    assert loopback_environment(env) == "LOCALHOST"
    assert env["FASTDDS_DEFAULT_PROFILES_FILE"] == str(LOOPBACK_PROFILE)


def test_node_and_feed_bind_no_socket_off_loopback(tmp_path):
    summary = tmp_path / "summary.json"
    node = _start("node", "--case", str(CASE), "--set", "time.step=0.5", "--duration", "120",
                  "--summary", str(summary))
    feed = None
    try:
        _wait_for_participant(node, "node")
        feed = _start("feed", "--duration", "8")
        _wait_for_participant(feed, "feed")
        time.sleep(1.0)  # both talking
        seen = {"node": _sockets(node), "feed": _sockets(feed)}
        feed_out = feed.communicate(timeout=60)
        node.terminate()  # SIGTERM: the node ends with its summary
        node_out = node.communicate(timeout=60)
    finally:
        for p in (feed, node):
            if p is not None and p.poll() is None:
                p.kill()
                p.wait()
    assert node.returncode == 0, node_out[1]
    assert feed.returncode == 0, feed_out[1]
    well_known = rtps_ports(int(DOMAIN))
    for who, socks in seen.items():
        assert len(socks) >= 3, (who, socks)  # we looked at the right process
        receiving = [s for s in socks if s.port in well_known]
        assert receiving and all(s.loopback for s in receiving), (who, receiving)
        off = [s for s in socks if not s.loopback]
        # only rmw's LOCALHOST-mode sending sockets: ephemeral ports, at most two
        assert len(off) <= 2 and all(s.port >= 32768 for s in off), f"{who}: {off}"
    accepted = json.loads(summary.read_text())["inputs_accepted"]
    assert accepted["vessel_offset"] > 0 and accepted["wave"] > 0, accepted
