"""The live watch circle: triggers, statuses, markers, the spawned worker and the node.

The manager tests run the worker function in-process (a synchronous executor) so they
are deterministic; one test runs it in the real spawned process; the last one runs the
node on loopback (domain ``DRILLRISER_TEST_WATCH_CIRCLE_DOMAIN_ID``, default 77).
"""

from __future__ import annotations

import math
import os
import time
from concurrent.futures import Future
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from drillriser_ros.assessments import operability as op
from drillriser_ros.assessments.limits import ERROR, OK, WARN, Limits
from drillriser_ros.engine.environment import SeaInputs
from drillriser_ros.io.case_file import load_case
from drillriser_ros.monitors import watch_circle as wc
from drillriser_ros.monitors.diagnostics import Updater

CASE_FILE = Path(__file__).resolve().parents[2] / "config" / "cases" / \
    "deepwater_2000m_operational.yaml"
DOMAIN_ID = int(os.environ.get("DRILLRISER_TEST_WATCH_CIRCLE_DOMAIN_ID", "77"))
OPERATING = {"riser_top_tension_ratio": 2.0, "drillstring_top_tension_ratio": 1.0,
             "weight_on_bit": 0.0}


class SyncExecutor:
    """Runs each job at once in this process (deterministic stand-in for the worker)."""

    def __init__(self) -> None:
        self.jobs: list[wc.CircleJob] = []

    def submit(self, fn, job):
        self.jobs.append(job)
        f: Future = Future()
        f.set_result(fn(job))
        return f

    def shutdown(self, wait: bool = True, cancel_futures: bool = False) -> None:
        pass


@pytest.fixture(scope="module")
def case():
    return load_case(CASE_FILE, {"mesh.element_length": 40.0})


def _manager(case, **settings):
    ex = SyncExecutor()
    s = op.Operability(headings=4, **settings)
    return wc.WatchCircleManager(case, s, Limits(), executor_factory=lambda: ex), ex


def _sea(case, speed=0.5, direction=0.0, wave=3.0):
    s = SeaInputs.from_case(case)
    r = math.radians(direction)
    return replace(s, current_velocity=(speed * math.cos(r), speed * math.sin(r)),
                   wave_height=wave)


def _current(sea):
    return np.array(sea.current_velocity)


def test_triggers_thresholds_and_update_period(case):
    m, ex = _manager(case)
    sea = _sea(case)
    m.observe(0.0, (0.0, 0.0))
    m.poll(0.0, sea, _current(sea), OPERATING)          # start: submitted (and done)
    assert len(ex.jobs) == 1 and ex.jobs[0].circle
    assert m.poll(1.0, sea, _current(sea), OPERATING)   # collected
    first = m.circle
    assert first is not None and m.advice is not None
    faster = _sea(case, speed=0.65)
    m.poll(30.0, faster, _current(faster), OPERATING)   # within update_period: held
    assert len(ex.jobs) == 1
    m.poll(61.0, faster, _current(faster), OPERATING)   # 0.15 m/s > 0.1 m/s threshold
    assert len(ex.jobs) == 2 and ex.jobs[1].circle
    m.poll(62.0, faster, _current(faster), OPERATING)
    assert m.circle is not first and m.circles == 2
    small = _sea(case, speed=0.65, direction=8.0)       # 8 deg < 10 deg: no new circle
    m.poll(130.0, small, _current(small), OPERATING)
    assert len(ex.jobs) == 2
    turned = _sea(case, speed=0.65, direction=15.0)
    m.poll(131.0, turned, _current(turned), OPERATING)
    assert len(ex.jobs) == 3
    m.poll(132.0, turned, _current(turned), OPERATING)
    higher = _sea(case, speed=0.65, direction=15.0, wave=4.0)
    m.poll(200.0, higher, _current(higher), OPERATING)  # wave height +1 m > 0.5 m
    assert len(ex.jobs) == 4
    m.poll(201.0, higher, _current(higher), OPERATING)
    # an offset moved by more than 5 m re-runs only the advisory
    circle = m.circle
    m.observe(210.0, (12.0, 0.0))
    m.poll(210.0, higher, _current(higher), OPERATING)
    assert len(ex.jobs) == 5 and not ex.jobs[4].circle
    m.poll(211.0, higher, _current(higher), OPERATING)
    assert m.circle is circle and m.advice.offset == (12.0, 0.0)


def _level(m, offset, t):
    m.observe(t, offset)
    up = Updater("drillriser", "hw")
    return {s.name: s for s in m.statuses(up.status, t)}


def test_statuses_yellow_warn_error_and_disconnect(case):
    m, _ = _manager(case)
    sea = _sea(case)
    m.poll(0.0, sea, _current(sea), OPERATING)
    m.poll(0.0, sea, _current(sea), OPERATING)
    th = math.radians(45.0)
    e = np.array([math.cos(th), math.sin(th)])
    yellow, red = m.live_circle().along(th)
    t = 1000.0  # far apart in time: the drift filter sees a slow offset change
    cases = [(0.5 * yellow, OK, ""), (0.85 * yellow, WARN, "approaching the yellow circle"),
             (1.05 * yellow, ERROR, "beyond the yellow circle"),
             (red + 1.0, ERROR, wc.DISCONNECT)]
    for r, level, text in cases:
        t += 1000.0
        st = _level(m, r * e, t)["drillriser: watch_circle"]
        assert st.level == level, (r, st.message)
        assert st.message.startswith(text), st.message
        kv = dict(st.values)
        assert float(kv["offset_heading_deg"]) == pytest.approx(45.0)
        assert float(kv["offset_m"]) == pytest.approx(r, rel=1e-5)  # 6 digits
        assert float(kv["distance_to_yellow_m"]) == pytest.approx(yellow - r, rel=1e-5,
                                                                 abs=1e-4)
    adv = _level(m, (0.0, 0.0), t + 1.0)["drillriser: tension_advice"]
    kv = dict(adv.values)
    assert float(kv["api_minimum_top_tension_N"]) == pytest.approx(m.advice.api_minimum,
                                                                    rel=1e-5)
    assert "API RP 16Q minimum" in adv.message


def test_time_to_red_in_the_status_is_distance_over_speed(case):
    """Constant drift at 0.6 m/s along 90 deg, 1 Hz samples: time_to_red_s = distance to
    red / 0.6 (filter converged: error below 1e-6 after 150 s = 15 tau; the vessel, 90 m out,
    is still inside the red circle)."""
    m, _ = _manager(case)
    sea = _sea(case)
    m.poll(0.0, sea, _current(sea), OPERATING)
    m.poll(0.0, sea, _current(sea), OPERATING)
    e = np.array([0.0, 1.0])
    st = None
    for k in range(151):
        st = _level(m, (0.2 * k) * e * 3.0, float(k))["drillriser: watch_circle"]
    kv = dict(st.values)
    dist = float(kv["distance_to_red_m"])
    assert float(kv["drift_speed_m_s"]) == pytest.approx(0.6, rel=1e-6)
    assert float(kv["time_to_red_s"]) == pytest.approx(dist / 0.6, rel=1e-5)
    # the live red circle uses the measured drift (above the 0.25 m/s floor)
    assert float(kv["red_drift_speed_m_s"]) == pytest.approx(0.6, rel=1e-6)


def test_markers_are_the_circles_on_the_sea_surface(case):
    from std_msgs.msg import Header
    from visualization_msgs.msg import Marker

    from drillriser_ros.messages.watch_circle import polar_radius, watch_circle_markers

    m, _ = _manager(case)
    sea = _sea(case)
    m.poll(0.0, sea, _current(sea), OPERATING)
    m.poll(0.0, sea, _current(sea), OPERATING)
    circle = m.live_circle()
    msg = watch_circle_markers(circle, (3.0, 4.0), [(0.0, 0.0), (1.0, 1.0), (3.0, 4.0)],
                               Header(frame_id="well"), 2000.0)
    by_ns = {mk.ns: mk for mk in msg.markers}
    yellow, red = by_ns["watch_circle/yellow"], by_ns["watch_circle/red"]
    assert yellow.type == red.type == Marker.LINE_STRIP
    np.testing.assert_allclose(polar_radius(yellow.points)[:-1], circle.drilling, rtol=1e-12)
    np.testing.assert_allclose(polar_radius(red.points)[:-1], circle.red, rtol=1e-12)
    assert yellow.points[0] == yellow.points[-1]  # closed
    assert all(p.z == 2000.0 for p in yellow.points + red.points)
    v = by_ns["watch_circle/vessel"]
    assert (v.pose.position.x, v.pose.position.y, v.pose.position.z) == (3.0, 4.0, 2000.0)
    assert len(by_ns["watch_circle/trail"].points) == 3
    empty = watch_circle_markers(circle, (0.0, 0.0), [], Header(), 2000.0)
    assert {mk.ns: mk for mk in empty.markers}["watch_circle/trail"].action == Marker.DELETE


def test_spawned_worker_returns_the_in_process_result(case):
    """The real worker (spawn context) gives the same circle as the in-process function."""
    job = wc.CircleJob(1, case, _sea(case), 2.0, 1.0, 0.0, (10.0, 0.0), Limits(),
                       op.Operability(headings=4))
    m = wc.WatchCircleManager(case, job.settings, Limits())
    try:
        m._submit(0.0, job, _current(job.inputs))
        assert m.wait(120.0)
        assert m._collect(1.0), m.error
        ref = wc.Worker()(job)  # a fresh worker, as the spawned one is
        np.testing.assert_array_equal(m.circle.drilling, ref.circle.drilling)
        assert m.advice.required == ref.advice.required
    finally:
        m.close()


def test_worker_errors_are_reported_not_raised(case):
    bad = wc.CircleJob(1, case, _sea(case), -1.0, 1.0, 0.0, (0.0, 0.0), Limits(),
                       op.Operability(headings=4))
    res = wc.compute_job(bad)
    assert res.circle is None and res.error.startswith("ValueError")


@pytest.mark.ros
def test_node_publishes_watch_circle_and_diagnostics(make_ros_context):
    """The node computes a circle in its worker and publishes markers and both statuses."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from visualization_msgs.msg import MarkerArray

    from drillriser_ros.ros.node import TwinNode
    from drillriser_ros.ros.qos import STATE_QOS

    ctx = make_ros_context(DOMAIN_ID)
    node = TwinNode(context=ctx, parameter_overrides=[
        Parameter("case_file", value=str(CASE_FILE)),
        Parameter("case_overrides", value=["mesh.element_length=40"]),
        Parameter("operability.headings", value=8)])
    probe = rclpy.create_node("watch_circle_probe", context=ctx)
    markers, diags = [], []
    probe.create_subscription(MarkerArray, wc.TOPIC, markers.append, STATE_QOS)
    probe.create_subscription(DiagnosticArray, "/diagnostics", diags.append, STATE_QOS)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    ex.add_node(probe)

    def circle_status():
        for d in reversed(diags):
            for s in d.status:
                if s.name == "drillriser: watch_circle" and any(
                        kv.key == "offset_heading_deg" for kv in s.values):
                    return s
        return None
    try:
        deadline = time.monotonic() + 90.0  # a safety net only: a spawn + one circle
        while time.monotonic() < deadline and not (markers and circle_status()):
            ex.spin_once(timeout_sec=0.05)
        assert markers and circle_status() is not None
        names = {s.name for d in diags for s in d.status}
        assert "drillriser: tension_advice" in names
        ns = {m.ns for m in markers[-1].markers}
        assert {"watch_circle/yellow", "watch_circle/red", "watch_circle/vessel"} <= ns
    finally:
        ex.shutdown()
        node.destroy_node()
        probe.destroy_node()


def test_mcap_logger_declares_the_topic():
    from drillriser_ros.io.mcap.log import twin_topics

    type_name, _ = twin_topics()[wc.TOPIC]
    assert type_name == "visualization_msgs/msg/MarkerArray"
