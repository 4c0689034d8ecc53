"""The live node when the engine is slow, stuck, failing, fed jumps or a hostile wave.

The engine steps on its own thread; these tests use test doubles of the twin that sleep, fail
or go absurd on demand, and the coarse 500 m case, over real rclpy pub/sub on loopback with
a test-published /clock. Nothing here asserts on wall-clock time: the clock is /clock, and
wall time only bounds the waits.
"""

from __future__ import annotations

import dataclasses
import math
import os
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from rclpy.parameter import Parameter

from drillriser_ros.assessments.limits import ERROR, OK, STALE, WARN
from drillriser_ros.case.checks import with_overrides
from drillriser_ros.engine.analysis import solve_static
from drillriser_ros.engine.integrator import StepFailed
from drillriser_ros.engine.twin import Twin
from drillriser_ros.io.case_file import load_case

COARSE_CASE = Path(__file__).resolve().parent / "cases" / "coarse_500m.yaml"
#: Wall-clock bound of the waits here (a safety net, never asserted on).
WAIT_S = 20.0

pytestmark = pytest.mark.ros

#: Domain of these tests (its own: never meets test_node.py's nodes on 63).
DOMAIN_ID = int(os.environ.get("DRILLRISER_TEST_REALTIME_DOMAIN_ID", "66"))

#: A resynchronised state is the static state at the new offset up to the few steps taken
#: from it before publication (no waves, no bit motion in the coarse case): 0.03 deg, as for
#: the settled states in test_node.py.
ANGLE_TOL = math.radians(0.03)


@pytest.fixture
def twin_context(make_ros_context):
    """The harness (test/ros/conftest.py) on this module's private domain."""
    return make_ros_context(DOMAIN_ID)


def _kv(status) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


def _stamp_s(msg) -> float:
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def _static_lower(**overrides: float) -> float:
    case = with_overrides(load_case(COARSE_CASE), overrides)
    return solve_static(case)[1].lower_joint_angle


class _SlowTwin(Twin):
    """A twin whose every step first sleeps ``delay`` wall seconds (a slow engine); setting
    ``delay`` to 0 ends a sleep in progress."""

    delay = 0.0

    def step(self, dt=None):
        end = time.monotonic() + self.delay
        while self.delay > 0 and time.monotonic() < end:
            time.sleep(0.01)
        return super().step(dt)


class _FlakyTwin(Twin):
    """A twin whose steps fail while ``fail`` is set, and whose state turns NaN on ``poison``."""

    fail = False
    poison = False

    def step(self, dt=None):
        if self.fail:
            raise StepFailed("injected failure")
        info = super().step(dt)
        if self.poison:
            self.poison = False
            self.state = dataclasses.replace(self.state, u=self.state.u * math.nan)
        return info


def test_slow_engine_still_publishes_at_the_rate_and_warns_with_the_lag(harness_factory):
    h = harness_factory(twin_factory=_SlowTwin, sync_engine=False,
                        overrides=[Parameter("solver.lag_warn", value=0.5),
                                   Parameter("solver.lag_error", value=2.5),
                                   Parameter("solver.resync_lag", value=60.0),
                                   Parameter("diagnostics_period", value=0.1)])
    h.advance(1.0, increment=0.1)
    h.wait_engine()
    # the last status may have been published while the engine was still catching up (a
    # busy machine; it once read WARN here): one more with it caught up
    assert h.advance(0.5, increment=0.1, until=lambda: h.level("solver") == OK)
    h.wait_engine()
    h.node.twin.delay = 5.0  # each 0.2 s step now takes 5 s of wall time: 0.04x real time
    n0 = len(h.joints)
    h.advance(1.5, increment=0.1)  # /clock at the publish period: one publish per tick
    got = h.joints[n0:]
    # one joint state per 0.1 s publish period whatever the engine does (the first tick may
    # fall on either side of the timer phase)
    assert len(got) >= 14
    stamps = [_stamp_s(m) for m in got]
    assert stamps == sorted(stamps)
    now = h.clock_ns * 1e-9
    # the stamp is the model time of the state carried: it lags the clock and shows it
    assert now - stamps[-1] > 1.0
    s = h.status("solver")
    assert h.level("solver") == WARN, s.message
    assert "behind real time by" in s.message
    # 1.5 s of clock against at most one 0.2 s step (plus the < 0.2 s owed before)
    lag = float(_kv(s)["lag_s"])
    assert 1.5 - 0.2 - 1e-6 <= lag <= 1.5 + 0.2 + 1e-6
    # past solver.lag_error: ERROR, still publishing
    n1 = len(h.joints)
    assert h.advance(2.0, increment=0.1, until=lambda: h.level("solver") == ERROR)
    assert len(h.joints) > n1
    assert "behind real time by" in h.status("solver").message
    # the engine recovers its speed: it catches up (no skip: resync_lag is 60 s) and says OK
    h.node.twin.delay = 0.0
    h.sync_engine = True
    assert h.advance(2.0, increment=0.1, until=lambda: h.level("solver") == OK)
    assert h.node.engine.counters.resyncs["lag"] == 0
    assert h.node.dropped_time == 0.0


def test_on_the_wall_clock_a_sleeping_engine_does_not_slow_publishing(harness_factory):
    """Wall-clock time (no /clock): steps of 1 s for 0.2 s of model time, 10 Hz publishing.

    No wall-time assertion: publishing is compared with the engine's own progress.
    """
    h = harness_factory(twin_factory=_SlowTwin, sync_engine=False,
                        overrides=[Parameter("use_sim_time", value=False),
                                   Parameter("solver.lag_warn", value=0.5),
                                   Parameter("diagnostics_period", value=0.1)])
    h.node.twin.delay = 1.0
    steps0, n0 = h.node.steps, len(h.joints)
    deadline = time.monotonic() + WAIT_S
    while time.monotonic() < deadline and (len(h.joints) - n0 < 20
                                           or h.level("solver") != WARN):
        h.spin(1, 0.01)
    got = len(h.joints) - n0
    steps = h.node.steps - steps0
    assert got >= 20 and h.level("solver") == WARN, h.status("solver").message
    assert steps <= got / 3  # 10 publications per completed step expected, 3 required
    assert "behind real time by" in h.status("solver").message
    assert float(_kv(h.status("solver"))["lag_s"]) > 0.5
    h.node.twin.delay = 0.0


def test_joint_states_flow_while_a_step_is_stuck(harness_factory):
    """A step that does not return (a blocked engine) does not hold up publishing."""
    entered, release = threading.Event(), threading.Event()

    class _StuckTwin(Twin):
        stuck = False

        def step(self, dt=None):
            if self.stuck:
                entered.set()
                release.wait(WAIT_S)
            return super().step(dt)

    h = harness_factory(twin_factory=_StuckTwin, sync_engine=False)
    h.advance(0.4, increment=0.1)
    h.node.twin.stuck = True
    try:
        h.advance(0.4, increment=0.1)
        assert entered.wait(WAIT_S)
        n0 = len(h.joints)
        stamp0 = h.node.engine.latest.stamp_ns
        h.advance(1.0, increment=0.1)
        assert len(h.joints) - n0 >= 9
        assert all(_stamp_s(m) == pytest.approx(stamp0 * 1e-9) for m in h.joints[n0 + 1:])
        # inputs and parameters are taken meanwhile (they act once the step returns)
        h.publish("vessel_offset", 3.0, 0.0)
        h.wait_input("vessel_offset", accepted=1)
        result = h.node.set_parameters([Parameter("alarms.warn_fraction", value=0.7)])[0]
        assert result.successful
        assert h.node.limits.warn_fraction == pytest.approx(0.7)
    finally:
        h.node.twin.stuck = False
        release.set()
    h.sync_engine = True
    h.advance(0.4)
    assert h.node.twin.offset_target.tolist() == [3.0, 0.0]
    assert h.node.monitor.limits.warn_fraction == pytest.approx(0.7)


def test_skip_ahead_when_far_behind(harness_factory):
    h = harness_factory()
    h.advance(2.0)
    steps, t_model = h.node.steps, h.node.twin.time
    h.advance(100.0, increment=100.0)  # owes 500 steps of 0.2 s: beyond solver.resync_lag
    c = h.node.engine.counters
    assert c.resyncs["lag"] == 1
    assert h.node.dropped_time > 90.0
    assert h.node.steps - steps <= 5
    assert h.node.twin.time < t_model + 5.0
    s = h.status("solver")
    assert h.level("solver") == WARN and "resynchronised after skipping" in s.message
    kv = _kv(s)
    assert float(kv["dropped_model_time_s"]) > 90.0 and kv["resyncs.lag"] == "1"
    assert float(kv["lag_s"]) < 0.2 + 1e-6  # on time again
    h.advance(4.0)  # and it goes on stepping normally
    assert h.node.twin.time > t_model + 4.0
    assert h.node.engine.lag(h.clock_ns * 1e-9) < 0.2 + 1e-6


def test_first_offset_sample_and_a_jump_resynchronise(harness_factory):
    h = harness_factory()
    h.advance(1.0)
    e = h.node.engine
    assert e.counters.resyncs["first_sample"] == 0
    h.publish("vessel_offset", 20.0, 0.0)
    h.wait_input("vessel_offset", accepted=1)
    h.advance(0.4)
    # the first sample: straight to the static state at 20 m, no 80 s transient
    assert e.counters.resyncs["first_sample"] == 1
    assert h.joint("lower_flex_joint") == pytest.approx(
        _static_lower(**{"vessel.offset_x": 20.0}), abs=ANGLE_TOL)
    # moving at 2 m/s (below case vessel.max_speed = 2.5 m/s): followed, no jump
    x = [20.0]

    def drift() -> None:
        x[0] += 0.8
        h.publish("vessel_offset", x[0], 0.0)

    h.advance(2.0, each=drift)
    assert e.counters.jumps == 0
    assert h.level("inputs") != ERROR
    # a position-reference jump of 40 m in 0.4 s: counted, WARN on inputs, resync at 70 m
    h.publish("vessel_offset", x[0] + 40.0, 0.0)
    h.wait_input("vessel_offset", accepted=7)
    angles = []
    h.advance(1.2, each=lambda: angles.append(h.joint("lower_flex_joint")))
    assert e.counters.jumps == 1 and e.counters.resyncs["jump"] == 1
    s = h.status("inputs")
    assert h.level("inputs") >= WARN and "position-reference jump of 40.0 m" in s.message
    assert _kv(s)["vessel_offset.jumps"] == "1"
    expected = _static_lower(**{"vessel.offset_x": x[0] + 40.0})
    assert h.joint("lower_flex_joint") == pytest.approx(expected, abs=ANGLE_TOL)
    # no slam: nothing on the way overshoots the new static angle
    assert max(angles) <= expected + ANGLE_TOL


def test_inputs_never_received_warn_then_stale(harness_factory):
    h = harness_factory()
    h.advance(0.8)
    s = h.status("inputs")
    assert h.level("inputs") == WARN, s.message
    for topic in ("vessel/offset", "sea_state/wave", "sea_state/current", "sea_state/wind"):
        assert f"no {topic} received yet, using the case value" in s.message
    assert "current_profile" in s.message  # optional: noted, not a fault
    # the offset timeout is 2 s from the start: then STALE
    assert h.advance(3.0, until=lambda: h.level("inputs") == STALE)
    assert "no vessel/offset received in 2 s, using the case value" in \
        h.status("inputs").message

    def feed() -> None:
        h.publish("vessel_offset", 1.0, 0.0)
        h.publish("wave", 0.0, 9.0, 0.0)
        h.publish("current", 0.3, 0.0)
        h.publish("wind", 0.0, 0.0)

    assert h.advance(3.0, each=feed, until=lambda: h.level("inputs") == OK)


def test_recovers_by_itself_after_failed_steps_and_an_absurd_state(harness_factory):
    h = harness_factory(twin_factory=_FlakyTwin,
                        overrides=[Parameter("solver.failures_to_resync", value=3),
                                   Parameter("solver.error_hold", value=2.0),
                                   Parameter("diagnostics_period", value=0.2)])
    h.advance(1.0)
    e = h.node.engine
    h.node.twin.fail = True
    assert h.advance(2.0, until=lambda: e.counters.resyncs["failures"] >= 1)
    h.advance(0.4)
    s = h.status("solver")
    assert h.level("solver") == ERROR
    assert "resynchronised after 3 failed steps in a row (last: injected failure)" in s.message
    assert int(_kv(s)["resyncs.failures"]) >= 1
    n = len(h.joints)
    h.node.twin.fail = False
    t_model = h.node.twin.time
    assert h.advance(6.0, until=lambda: h.level("solver") == OK)
    assert h.node.twin.time > t_model + 1.0 and len(h.joints) > n

    h.node.twin.poison = True  # the next step leaves NaN displacements
    assert h.advance(2.0, until=lambda: e.counters.resyncs["absurd"] == 1)
    h.advance(0.4)
    assert h.level("solver") == ERROR
    assert "resynchronised after an absurd state (non-finite displacement)" in \
        h.status("solver").message
    assert np.all(np.isfinite(h.node.twin.state.u))
    assert all(math.isfinite(v) for v in h.joints[-1].position)
    assert h.advance(6.0, until=lambda: h.level("solver") == OK)


def test_recovers_from_the_hostile_wave(harness_factory):
    """A hostile wave, H = 30 m and T = 1e-6 s, held for seconds, then a normal 3 m / 9 s wave.

    The wave is put into the twin on the engine thread, bypassing the input checks (which
    may reject it), as if it had been accepted. A vessel surge of 1 m makes the wave act (the
    coarse case has none): every step then fails.
    """
    h = harness_factory(overrides=[
        Parameter("case_overrides", value=["vessel.wave_motion_amplitude=1.0"]),
        Parameter("solver.failures_to_resync", value=5),
        Parameter("solver.error_hold", value=3.0),
        Parameter("diagnostics_period", value=0.2)])
    h.advance(1.0)
    e = h.node.engine
    e.call(lambda: e.twin.set_inputs(wave=(30.0, 1e-6, 0.0)))
    h.advance(4.0)
    c = e.counters
    assert c.failures >= 5 and c.resyncs["failures"] + c.resyncs["absurd"] >= 1
    assert h.level("solver") == ERROR
    assert "resynchronised after" in h.status("solver").message
    # what is published meanwhile is never the absurd state
    assert all(abs(m.position[i]) < math.radians(45.0) for m in h.joints for i in (0, 3))
    t_model = h.node.twin.time
    n = len(h.joints)

    def sea() -> None:
        h.publish("wave", 3.0, 9.0, 0.0)

    assert h.advance(10.0, each=sea, until=lambda: h.level("solver") == OK)
    h.advance(2.0, each=sea)
    assert h.node.twin.inputs.wave_period == pytest.approx(9.0)
    assert h.node.twin.time > t_model + 2.0
    assert c.consecutive_failures == 0
    assert len(h.joints) > n
    assert all(math.isfinite(v) for v in h.joints[-1].position)
    assert max(abs(h.joints[-1].position[i]) for i in (0, 3)) < math.radians(5.0)


def test_a_stopped_engine_is_an_error(harness_factory):
    h = harness_factory()
    h.advance(0.4)
    assert h.node.engine.running
    h.node.engine.stop()
    assert not h.node.engine.running
    h.sync_engine = False
    assert h.advance(1.0, until=lambda: h.level("solver") == ERROR)
    s = h.status("solver")
    assert "engine thread is not running" in s.message
    assert _kv(s)["engine_thread"] == "stopped"
