"""The live twin node over real rclpy pub/sub on loopback, driven by a test-published /clock.

Case: test/ros/cases/coarse_500m.yaml (500 m, 25 m elements, light current, no waves, heavy
damping) so an offset step settles to the static solution within ~100 s of model time.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from rclpy.parameter import Parameter

from drillriser_ros.assessments.limits import ERROR, OK, STALE, WARN
from drillriser_ros.case.checks import with_overrides
from drillriser_ros.engine.analysis import solve_static
from drillriser_ros.engine.integrator import StepFailed
from drillriser_ros.engine.twin import Twin
from drillriser_ros.io.case_file import load_case
from drillriser_ros.messages.conversions import JOINT_NAMES, cloud_to_arrays

pytestmark = pytest.mark.ros

COARSE_CASE = Path(__file__).resolve().parent / "cases" / "coarse_500m.yaml"

#: Settled angles may differ from the static solution by contact chatter and the residual
#: transient: 0.03 deg absolute (about 1-2 % of the angles compared here).
ANGLE_TOL = math.radians(0.03)


def _static(**overrides: float):
    case = with_overrides(load_case(COARSE_CASE), overrides)
    return solve_static(case)[1]


def _kv(status) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


def test_offset_settles_to_static_solution_and_top_tension_change_moves_it(harness_factory):
    h = harness_factory()
    h.advance(20.0, each=lambda: h.publish("vessel_offset", 20.0, 0.0))
    expected = _static(**{"vessel.offset_x": 20.0})
    assert h.joints, "no joint states received"
    msg = h.joints[-1]
    assert list(msg.name) == list(JOINT_NAMES)
    assert h.joint("lower_flex_joint") == pytest.approx(expected.lower_joint_angle, abs=ANGLE_TOL)
    assert h.joint("upper_flex_joint") == pytest.approx(expected.upper_joint_angle, abs=ANGLE_TOL)
    assert h.joint("lower_flex_joint_x") == pytest.approx(math.atan(expected.lower_joint[0]),
                                                          abs=ANGLE_TOL)
    assert abs(h.joint("lower_flex_joint_y")) < ANGLE_TOL  # offset along x only
    # effort = joint stiffness x angle
    k_b = load_case(COARSE_CASE).riser.lower_joint_stiffness
    i = list(msg.name).index("lower_flex_joint")
    assert msg.effort[i] == pytest.approx(k_b * msg.position[i], rel=1e-9)
    cloud = cloud_to_arrays(h.clouds[-1])
    assert cloud["x"][-1] == pytest.approx(20.0, abs=0.05)  # riser top follows the offset

    # a live top tension change takes effect in the model
    before = h.joint("lower_flex_joint")
    results = h.node.set_parameters([Parameter("operating.riser_top_tension_ratio", value=2.0)])
    assert results[0].successful, results[0].reason
    h.advance(50.0, each=lambda: h.publish("vessel_offset", 20.0, 0.0))
    stiffer = _static(**{"vessel.offset_x": 20.0, "riser.top_tension_ratio": 2.0})
    assert h.joint("lower_flex_joint") == pytest.approx(stiffer.lower_joint_angle,
                                                        abs=ANGLE_TOL)
    assert abs(h.joint("lower_flex_joint") - before) > 5 * ANGLE_TOL
    assert float(_kv(h.status("solver"))["riser_top_tension_N"]) == pytest.approx(
        h.node.twin.riser_top_tension)


def test_lower_flex_joint_error_raised_and_cleared(harness_factory):
    h = harness_factory()
    offset = [45.0]  # ~5 deg at the lower flex joint, beyond the 4 deg drilling maximum
    feed = lambda: h.publish("vessel_offset", offset[0], 0.0)  # noqa: E731
    assert h.advance(90.0, each=feed, until=lambda: h.level("lower_flex_joint_angle") == ERROR)
    s = h.status("lower_flex_joint_angle")
    kv = _kv(s)
    assert s.hardware_id == "drillriser_twin"
    assert float(kv["value"]) > float(kv["limit"]) == pytest.approx(math.radians(4.0))
    assert float(kv["margin"]) < 0
    assert float(kv["z_m"]) == 0.0 and float(kv["depth_m"]) == 500.0
    assert float(kv["limit_deg"]) == pytest.approx(4.0)

    offset[0] = 10.0  # ~1.5 deg: below the WARN threshold minus the hysteresis
    levels: list[int] = []

    def cleared() -> bool:
        levels.append(h.level("lower_flex_joint_angle"))
        return levels[-1] == OK

    assert h.advance(90.0, each=feed, until=cleared)
    # levels only ever step down on the way back (no flapping back up to ERROR)
    first_ok = levels.index(OK)
    assert all(b <= a for a, b in zip(levels[:first_ok], levels[1:first_ok + 1], strict=True))


def test_inputs_rejected_counted_then_stale(harness_factory):
    h = harness_factory()
    h.advance(4.0, each=lambda: h.publish("vessel_offset", 5.0, 0.0))
    joints_before = len(h.joints)
    h.publish("vessel_offset", math.nan, 0.0)
    h.wait_input("vessel_offset", rejected=1)
    h.publish("vessel_offset", 400.0, 0.0)  # > 20 % of 500 m water depth
    h.wait_input("vessel_offset", rejected=2)
    h.publish("wave", 2.0, -9.0, 0.0)  # negative period
    h.wait_input("wave", rejected=1)
    h.publish("wave", math.inf, 9.0, 0.0)
    h.wait_input("wave", rejected=2)
    h.advance(1.0, each=lambda: h.publish("vessel_offset", 5.0, 0.0))
    s = h.status("inputs")
    assert s is not None and h.level("inputs") == WARN, s.message
    kv = _kv(s)
    assert kv["vessel_offset.rejected"] == "2"
    assert kv["wave.rejected"] == "2"
    assert kv["rejected_total"] == "4"
    assert len(h.joints) > joints_before  # kept publishing
    # nothing bad reached the model
    assert h.node.twin.offset_target.tolist() == [5.0, 0.0]
    assert h.node.twin.inputs.wave_period == pytest.approx(9.0)
    assert all(math.isfinite(v) for v in h.joints[-1].position)

    # the offset publisher stops: after its 2 s timeout `inputs` turns STALE, model holds 5 m
    assert h.advance(4.0, until=lambda: h.level("inputs") == STALE)
    assert "vessel_offset" in h.status("inputs").message
    assert h.node.twin.offset_target.tolist() == [5.0, 0.0]
    n = len(h.joints)
    h.advance(1.0)
    assert len(h.joints) > n


def test_burst_keeps_only_latest_sample_and_profile_falls_back_to_law(harness_factory):
    h = harness_factory(overrides=[Parameter("inputs.current_profile.timeout", value=2.0)])
    for sub in h.node._subs:
        assert sub.qos_profile.depth <= 5
    for i in range(500):
        h.publish("vessel_offset", 0.01 * i, 0.0)
    slot = h.node.inputs.slots["vessel_offset"]
    h.wait_input("vessel_offset", accepted=1)
    counts = [-1, slot.accepted]
    while counts[-1] != counts[-2]:  # until the burst has drained
        h.spin(20, 0.01)
        counts.append(slot.accepted)
    h.advance(0.4)
    assert slot.accepted <= 500
    assert slot.value == (h.node.twin.offset_target[0], 0.0)  # one slot, the latest value

    rows = [[0.0, 0.5, 0.0], [250.0, 0.2, 0.1], [500.0, 0.0, 0.0]]
    h.publish("current_profile", rows)
    h.wait_input("current_profile", accepted=1)
    h.advance(0.8)
    assert h.node.twin.inputs.current_profile == tuple(tuple(r) for r in rows)
    assert h.advance(6.0, until=lambda: h.node.twin.inputs.current_profile == ())


def test_parameters_refused_and_accepted_over_the_service(harness_factory):
    from rclpy.parameter_client import AsyncParameterClient

    h = harness_factory()
    client = AsyncParameterClient(h.probe, "drillriser")
    assert client.wait_for_services(timeout_sec=20.0)

    def remote(*params: Parameter):
        fut = client.set_parameters(list(params))
        h.executor.spin_until_future_complete(fut, timeout_sec=20.0)
        return fut.result().results

    refused = remote(Parameter("alarms.warn_fraction", value=1.5),
                     Parameter("alarms.mode", value="tripping"),
                     Parameter("alarms.hysteresis_fraction", value=0.55),
                     Parameter("publish_rate", value=math.nan),
                     Parameter("case_file", value="other.yaml"),
                     Parameter("operating.weight_on_bit", value=-1.0))
    assert [r.successful for r in refused] == [False] * 6
    assert all(r.reason for r in refused)
    assert "tripping" in refused[1].reason
    ok = remote(Parameter("alarms.mode", value="connected_non_drilling"),
                Parameter("alarms.connected_non_drilling.available_rotation_deg", value=12.0))
    assert all(r.successful for r in ok)
    assert h.node.limits.mode == "connected_non_drilling"
    assert h.node.limits.max_flex_joint_angle == pytest.approx(math.radians(0.9 * 12.0))
    # cross-field rule: hysteresis must stay below the WARN fraction
    assert remote(Parameter("alarms.hysteresis_fraction", value=0.3))[0].successful
    crossed = remote(Parameter("alarms.warn_fraction", value=0.25))[0]
    assert not crossed.successful and "hysteresis" in crossed.reason
    assert remote(Parameter("alarms.hysteresis_fraction", value=0.05))[0].successful
    assert not remote(Parameter("alarms.top_tension.tensioners_out", value=6))[0].successful
    # the engine thread applies the change before its next step and /diagnostics carries it
    # from the next evaluation: wait for that (bounded) instead of a fixed second of /clock
    def limit_deg() -> float:
        st = h.status("lower_flex_joint_angle")
        return float(_kv(st)["limit_deg"]) if st is not None else math.nan

    h.advance(4.0, until=lambda: limit_deg() == pytest.approx(10.8))
    kv = _kv(h.status("lower_flex_joint_angle"))
    assert float(kv["limit_deg"]) == pytest.approx(10.8)


class _FlakyTwin(Twin):
    """A twin whose steps fail while ``fail`` is set (as a diverging Newton would)."""

    fail = False

    def step(self, dt=None):
        if self.fail:
            raise StepFailed("injected failure")
        return super().step(dt)


def test_failed_steps_reported_and_node_keeps_publishing(harness_factory):
    # a 60 s diagnostics period: the level changes below are published at once regardless
    h = harness_factory(twin_factory=_FlakyTwin,
                        overrides=[Parameter("solver.error_hold", value=2.0),
                                   Parameter("diagnostics_period", value=60.0)])
    h.advance(2.0)
    assert h.level("solver") == OK
    t_model = h.node.twin.time
    h.node.twin.fail = True
    n = len(h.joints)
    assert h.advance(2.0, until=lambda: h.level("solver") == ERROR)
    assert "injected failure" in h.status("solver").message
    h.advance(1.0)
    assert len(h.joints) > n
    assert h.node.twin.time == pytest.approx(t_model, abs=0.5)  # state restored, not advanced
    h.node.twin.fail = False
    assert h.advance(6.0, until=lambda: h.level("solver") == OK)
    assert h.node.twin.time > t_model + 0.5


def test_banner_lists_every_topic_the_node_publishes(harness_factory):
    """The start-up line names each published topic (riser/watch_circle and riser/fatigue
    included), derived from the publishers the node created, the same set the ROS graph
    reports for the node."""
    import time

    from drillriser_ros.interface import OUTPUTS
    from drillriser_ros.ros.node import RCLPY_OWN_TOPICS

    h = harness_factory()
    node = h.node
    topics = node.published_topics()
    expected = {"/" + o.name.lstrip("/") for o in OUTPUTS.values()}
    assert set(topics) == expected
    assert len(topics) == len(expected) == 10
    assert {"/riser/watch_circle", "/riser/fatigue"} <= set(topics)
    graph: set[str] = set()
    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline:  # the graph cache fills asynchronously
        graph = {name for name, _ in node.get_publisher_names_and_types_by_node(
            node.get_name(), node.get_namespace())} - set(RCLPY_OWN_TOPICS)
        if graph == set(topics):
            break
        time.sleep(0.05)
    assert graph == set(topics)
