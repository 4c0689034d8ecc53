"""``drillriser status --once`` against a publisher of ``/diagnostics`` and
``riser/joint_states`` on loopback (the CLI as a subprocess, in its own domain)."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
from pathlib import Path

import pytest

pytestmark = pytest.mark.ros

ROOT = Path(__file__).resolve().parents[2]
#: A private domain of this test (a CLI run never meets the other tests' nodes).
DOMAIN = int(os.environ.get("DRILLRISER_TEST_STATUS_DOMAIN_ID", "68"))
MAIN = "import sys; from drillriser_ros.cli import main; sys.exit(main(sys.argv[1:]))"


def _status(*args: str, timeout: float = 60.0) -> subprocess.CompletedProcess:
    env = dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN), COLUMNS="200")
    return subprocess.run([sys.executable, "-c", MAIN, "status", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=timeout)


def _messages():
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from sensor_msgs.msg import JointState

    def status(level: int, name: str, message: str, **kv: str) -> DiagnosticStatus:
        return DiagnosticStatus(level=bytes([level]), name=name, message=message,
                                hardware_id="test",
                                values=[KeyValue(key=k, value=v) for k, v in kv.items()])

    diag = DiagnosticArray(status=[
        status(2, "drillriser: lower_flex_joint_mean_angle",
               "lower flex joint mean 3.14 deg over 60 s (limit 2.00 deg, drilling)"),
        status(0, "drillriser: riser_von_mises", "riser von Mises 150 MPa"),
        status(1, "drillriser: watch_circle", "approaching the yellow circle",
               offset_m="60.0", offset_heading_deg="0", yellow_radius_m="70.5",
               red_radius_m="140.0", distance_to_yellow_m="10.5", distance_to_red_m="80.0",
               yellow_governing="lower_flex_joint_mean_angle", red_governing="stroke",
               time_to_red_s="160", drift_off_time_to_pod_s="95.0"),
        status(2, "other_node: something", "not ours")])
    joints = JointState(name=["upper_flex_joint", "upper_flex_joint_x", "lower_flex_joint"],
                        position=[0.005, 0.004, 0.0548])
    return diag, joints


def test_status_once_prints_the_levels_joints_and_circle(make_ros_context):
    import rclpy

    from drillriser_ros.interface import DIAG_TOPIC, JOINT_TOPIC
    from drillriser_ros.ros.qos import STATE_QOS

    context = make_ros_context(DOMAIN)
    from diagnostic_msgs.msg import DiagnosticArray
    from sensor_msgs.msg import JointState

    node = rclpy.create_node("status_test_publisher", context=context)
    diag_pub = node.create_publisher(DiagnosticArray, DIAG_TOPIC, STATE_QOS)
    joint_pub = node.create_publisher(JointState, JOINT_TOPIC, STATE_QOS)
    diag, joints = _messages()
    stop = threading.Event()

    def publish() -> None:  # the node's rates, roughly: joints 10 Hz, diagnostics 1 Hz
        k = 0
        while not stop.wait(0.1):
            joint_pub.publish(joints)
            if k % 5 == 0:
                diag_pub.publish(diag)
            k += 1

    thread = threading.Thread(target=publish, daemon=True)
    thread.start()
    try:
        res = _status("--once", "--timeout", "30")
    finally:
        stop.set()
        thread.join(timeout=5.0)
        node.destroy_node()
    assert res.returncode == 0, res.stderr
    out = res.stdout
    assert "lower_flex_joint_mean_angle" in out and "ERROR" in out
    assert "lower flex joint mean 3.14 deg over 60 s" in out
    assert "riser_von_mises" in out and "OK" in out
    assert "not ours" not in out  # another node's status
    assert "3.14 deg" in out and "0.29 deg" in out  # lower 0.0548 rad, upper 0.005 rad
    assert "60.0 m at 0 deg" in out
    assert "70.5 m (10.5 m to go; lower_flex_joint_mean_angle)" in out
    assert "140.0 m (80.0 m to go; stroke)" in out
    assert "time to red" in out and "160 s" in out
    assert "drift off time to pod" in out and "95 s" in out
    # ERROR first: the statuses sorted by level
    assert out.index("lower_flex_joint_mean_angle") < out.index("riser_von_mises")


def test_status_once_without_a_node_says_so():
    res = _status("--once", "--timeout", "1")
    assert res.returncode == 1
    assert "no /diagnostics within 1 s" in res.stdout
