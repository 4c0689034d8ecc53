"""The twin experiment through the live node: the engine's own static flex-joint angles at a
known current (1.0 m/s travelling at 30 deg) published on ``riser/measured/joint_states`` to a
node whose case says 0.5 m/s at 0 deg, with ``assimilation.use_estimate``.

The node must say its model disagrees (``model_vs_measured``), publish on
``sea_state/current_estimate`` a surface current within 5 % in speed and 3 deg in direction
of the known one within 120 s of measurements, run on it (no ``sea_state/current`` is
published), after which the residual clears to OK; a stopped measurement freezes the estimate
(STALE, saying so) and the residual status goes STALE.
"""

from __future__ import annotations

import math
import time

import pytest
from rclpy.parameter import Parameter

from drillriser_ros.assessments.current_estimate import ANGLE_NAMES, StaticAngles
from drillriser_ros.assessments.limits import ERROR, OK, STALE, WARN

pytestmark = pytest.mark.ros

TRUE = (math.cos(math.radians(30.0)), math.sin(math.radians(30.0)))  # [m/s]
OFFSET = (5.0, -3.0)  # [m]


def test_the_node_estimates_the_current_and_runs_on_it(harness_factory):
    from geometry_msgs.msg import Vector3Stamped
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import JointState

    from drillriser_ros.messages.conversions import header
    from drillriser_ros.ros.qos import STATE_QOS

    h = harness_factory(overrides=[
        Parameter("case_overrides", value=["environment.current.surface_speed=0.5",
                                           "environment.current.direction=0",
                                           "environment.wave.height=0.5"]),
        Parameter("assimilation.use_estimate", value=True),
        Parameter("assimilation.period", value=5.0),
        Parameter("assimilation.min_span", value=20.0)])
    node = h.node
    pub = h.probe.create_publisher(JointState, "riser/measured/joint_states",
                                   qos_profile_sensor_data)
    estimates: list = []
    h.probe.create_subscription(Vector3Stamped, "sea_state/current_estimate",
                                estimates.append, STATE_QOS)
    deadline = time.monotonic() + 20.0
    while pub.get_subscription_count() == 0 or \
            node.assimilation.pub_estimate.get_subscription_count() == 0:
        assert time.monotonic() < deadline, "discovery"
        h.spin(1, 0.02)
    h.publish("vessel_offset", *OFFSET)
    h.wait_input("vessel_offset", accepted=1)
    h.advance(2.0)
    model = StaticAngles(node.case)  # at the node's operating values and wind
    model.set_operating(**node.assimilation._operating())
    model.set_wind(tuple(node.twin.inputs.wind_velocity))
    truth = model(TRUE, OFFSET)

    def measure() -> None:
        msg = JointState(header=header(node.get_clock().now().to_msg()),
                         name=list(ANGLE_NAMES), position=[float(a) for a in truth])
        pub.publish(msg)

    def each() -> None:
        measure()
        h.publish("vessel_offset", *OFFSET)

    # 30 s of measurements: the model disagrees, the first fit is submitted
    h.advance(30.0, increment=0.5, each=each)
    assert h.level("model_vs_measured") in (WARN, ERROR), h.status("model_vs_measured")
    est = node.assimilation.estimator
    assert est.wait(180.0), "the estimator's worker did not answer"
    got = h.advance(90.0, increment=0.5, each=each, until=lambda: bool(estimates))
    assert got, h.status("current_estimate")
    v = estimates[-1].vector
    speed, direction = math.hypot(v.x, v.y), math.degrees(math.atan2(v.y, v.x))
    assert speed == pytest.approx(1.0, rel=0.05)
    assert abs(direction - 30.0) <= 3.0
    h.advance(2.0, increment=0.5, each=each)  # the next /diagnostics carries the fit
    s = h.status("current_estimate")
    assert h.level("current_estimate") == OK, s.message
    # the twin runs on the estimate: the residual clears once the riser has moved to the new
    # equilibrium (the 500 m riser creeps there with a time constant of about 50 s) and the
    # 60 s window holds only samples taken near it
    assert h.advance(400.0, increment=0.5, each=each,
                     until=lambda: h.level("model_vs_measured") == OK), \
        h.status("model_vs_measured").message
    cur = node.twin.inputs.current_velocity
    assert math.hypot(*cur) == pytest.approx(speed, rel=1e-9)
    # the measurement stops: STALE residuals, a frozen estimate
    h.advance(8.0, increment=0.5, each=lambda: h.publish("vessel_offset", *OFFSET))
    assert h.level("model_vs_measured") == STALE
    s = h.status("current_estimate")
    assert h.level("current_estimate") == STALE and s.message.startswith("frozen"), s.message
