"""Harness for the live-node tests: a private rclpy Context on a private domain, the twin node
and a probe node in one executor, and a test-published /clock (use_sim_time) so model time
advances deterministically and faster than real time.

Every test here runs on loopback (the top-level conftest pins ROS_AUTOMATIC_DISCOVERY_RANGE).
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

#: Domain of these tests (63-69 are reserved for the live-twin tests).
DOMAIN_ID = int(os.environ.get("DRILLRISER_TEST_DOMAIN_ID", "63"))
#: The coarse, quickly settling test case (500 m, 25 m elements).
COARSE_CASE = Path(__file__).resolve().parent / "cases" / "coarse_500m.yaml"
#: Wall-clock bound on any wait for DDS delivery (never asserted on, only a safety net).
WAIT_S = 20.0


@pytest.fixture
def twin_context(make_ros_context):
    """A private, initialised rclpy Context on :data:`DOMAIN_ID`."""
    return make_ros_context(DOMAIN_ID)


class Harness:
    """The twin node under test, a probe node publishing inputs and /clock, one executor."""

    def __init__(self, context: Any, overrides: list | None = None,
                 twin_factory: Callable | None = None, start_s: float = 1000.0,
                 sync_engine: bool = True) -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import PointStamped, Vector3Stamped
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.parameter import Parameter
        from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState, PointCloud2
        from std_msgs.msg import Float64MultiArray

        from drillriser_ros.ros.node import TwinNode
        from drillriser_ros.ros.qos import STATE_QOS

        params = [Parameter("case_file", value=str(COARSE_CASE)),
                  Parameter("use_sim_time", value=True), *(overrides or [])]
        self.node = TwinNode(context=context, parameter_overrides=params,
                             twin_factory=twin_factory)
        import rclpy

        self.probe = rclpy.create_node("drillriser_probe", context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.executor.add_node(self.probe)
        self.clock_ns = int(start_s * 1e9)
        #: After each /clock tick, wait until the engine thread has caught up with it (False
        #: for tests of an engine that cannot keep up).
        self.sync_engine = sync_engine
        self._clock_pub = self.probe.create_publisher(
            Clock, "/clock", QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE))
        sensor = qos_profile_sensor_data
        self.pub = {"vessel_offset": self.probe.create_publisher(PointStamped, "vessel/offset",
                                                                 sensor),
                    "wave": self.probe.create_publisher(Vector3Stamped, "sea_state/wave",
                                                        sensor),
                    "current": self.probe.create_publisher(Vector3Stamped, "sea_state/current",
                                                           sensor),
                    "wind": self.probe.create_publisher(Vector3Stamped, "sea_state/wind",
                                                        sensor),
                    "current_profile": self.probe.create_publisher(
                        Float64MultiArray, "sea_state/current_profile", sensor)}
        self.joints: list = []
        self.diagnostics: list = []
        self.clouds: list = []
        self.probe.create_subscription(JointState, "riser/joint_states", self.joints.append,
                                       STATE_QOS)
        self.probe.create_subscription(DiagnosticArray, "/diagnostics",
                                       self.diagnostics.append, STATE_QOS)
        self.probe.create_subscription(PointCloud2, "riser/profile", self.clouds.append,
                                       STATE_QOS)
        self._types = {"PointStamped": PointStamped, "Vector3Stamped": Vector3Stamped}
        self.wait_for_subscribers()

    # ---------------------------------------------------------------- plumbing
    def spin(self, times: int = 1, timeout: float = 0.0) -> None:
        for _ in range(times):
            self.executor.spin_once(timeout_sec=timeout)

    def wait_for_subscribers(self) -> None:
        """Wait until the node's subscriptions and the probe's are matched (discovery)."""
        deadline = time.monotonic() + WAIT_S
        pubs = list(self.pub.values())
        if self.node.get_parameter("use_sim_time").value:  # a wall-clock node has no /clock
            pubs.append(self._clock_pub)
        while time.monotonic() < deadline:
            if all(p.get_subscription_count() > 0 for p in pubs) and \
                    self.node._pub_diag.get_subscription_count() > 0 and \
                    self.node._pub_joint.get_subscription_count() > 0:
                return
            self.spin(1, 0.02)
        raise AssertionError("discovery did not complete on loopback")

    def publish_clock(self) -> None:
        from rosgraph_msgs.msg import Clock

        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = divmod(self.clock_ns, 1_000_000_000)
        self._clock_pub.publish(msg)
        deadline = time.monotonic() + WAIT_S
        while self.node.get_clock().now().nanoseconds < self.clock_ns:
            if time.monotonic() > deadline:
                raise AssertionError("/clock not received by the node")
            self.spin(1, 0.01)
        if self.sync_engine:
            self.wait_engine()
            # the publish timer may have fired before the engine caught up: publish the
            # caught-up state too, so the outputs reflect this clock
            self.node._on_publish_timer()
        self.spin(12, 0.0)  # let the timers that became ready run and outputs arrive

    def wait_engine(self) -> None:
        """Spin until the engine thread has nothing left to do at the present clock."""
        self.node.engine.wake()
        deadline = time.monotonic() + WAIT_S
        while self.node.engine.idle_until < self.clock_ns * 1e-9 - 1e-9:
            if time.monotonic() > deadline:
                raise AssertionError("the engine did not catch up with /clock")
            self.spin(1, 0.002)

    def publish(self, name: str, *values: float) -> None:
        """Publish one input sample (offset x, y; wave H, T, dir; current/wind x, y)."""
        from geometry_msgs.msg import PointStamped, Vector3Stamped

        from drillriser_ros.messages.conversions import header, profile_to_msg

        if self.node.get_clock().now().nanoseconds == 0:  # no /clock yet: the node checks
            self.publish_clock()  # stamps against its clock, so start the clock first
        stamp = self.node.get_clock().now().to_msg()
        if name == "vessel_offset":
            msg: Any = PointStamped()
            msg.header = header(stamp)
            msg.point.x, msg.point.y = float(values[0]), float(values[1])
        elif name == "current_profile":
            msg = profile_to_msg(values[0])
        else:
            msg = Vector3Stamped()
            msg.header = header(stamp)
            v = [float(x) for x in values] + [0.0] * (3 - len(values))
            msg.vector.x, msg.vector.y, msg.vector.z = v
        self.pub[name].publish(msg)

    def wait_input(self, name: str, accepted: int | None = None, rejected: int | None = None
                   ) -> None:
        """Spin until the node counted that many accepted / rejected samples of ``name``."""
        slot = self.node.inputs.slots[name]
        deadline = time.monotonic() + WAIT_S
        while time.monotonic() < deadline:
            if (accepted is None or slot.accepted >= accepted) and \
                    (rejected is None or slot.rejected >= rejected):
                return
            self.spin(1, 0.01)
        raise AssertionError(f"{name}: accepted {slot.accepted}, rejected {slot.rejected}")

    def advance(self, seconds: float, increment: float = 0.4,
                each: Callable[[], None] | None = None,
                until: Callable[[], bool] | None = None) -> bool:
        """Advance /clock by ``seconds`` in ``increment`` jumps, calling ``each`` before each.

        Returns True as soon as ``until()`` holds (False if it never did).
        """
        steps = int(math.ceil(seconds / increment - 1e-9))
        for _ in range(steps):
            if each is not None:
                each()
            self.clock_ns += int(round(increment * 1e9))
            self.publish_clock()
            if until is not None and until():
                return True
        self.spin(20, 0.005)  # drain what is still in flight
        return until is None or until()

    # ---------------------------------------------------------------- reading outputs
    def status(self, check: str):
        """Latest received DiagnosticStatus named ``drillriser: <check>`` (None if none)."""
        for arr in reversed(self.diagnostics):
            for s in arr.status:
                if s.name == f"drillriser: {check}":
                    return s
        return None

    def level(self, check: str) -> int | None:
        from drillriser_ros.messages.conversions import status_level

        s = self.status(check)
        return None if s is None else status_level(s)

    def joint(self, name: str) -> float:
        msg = self.joints[-1]
        return float(msg.position[list(msg.name).index(name)])

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.probe.destroy_node()


@pytest.fixture
def harness_factory(twin_context):
    """Build :class:`Harness` instances on the private context; closed after the test."""
    made: list[Harness] = []

    def make(**kwargs: Any) -> Harness:
        h = Harness(twin_context, **kwargs)
        made.append(h)
        return h

    try:
        yield make
    finally:
        for h in made:
            h.close()
