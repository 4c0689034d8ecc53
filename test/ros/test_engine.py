"""The engine runner's policy without ROS or threads: its passes driven by a fake clock."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from drillriser_ros.assessments.limits import Limits
from drillriser_ros.engine.integrator import StepFailed
from drillriser_ros.engine.slip import twin_slip_speeds
from drillriser_ros.engine.twin import Twin
from drillriser_ros.io.case_file import load_case
from drillriser_ros.monitors.inputs import InputBounds, InputSet
from drillriser_ros.monitors.runner import EngineRunner, Percentiles, RunnerSettings
from drillriser_ros.monitors.safety import SafetyMonitor

COARSE_CASE = Path(__file__).resolve().parent / "cases" / "coarse_500m.yaml"
DT = 0.2


class _Log:
    def __init__(self) -> None:
        self.lines: list[tuple[str, str]] = []

    def info(self, m: str) -> None:
        self.lines.append(("info", m))

    def warning(self, m: str) -> None:
        self.lines.append(("warning", m))

    def error(self, m: str) -> None:
        self.lines.append(("error", m))


class _FlakyTwin(Twin):
    fail = False

    def step(self, dt=None):
        if self.fail:
            raise StepFailed("injected failure")
        return super().step(dt)


@pytest.fixture(scope="module")
def case():
    return load_case(COARSE_CASE)


def _runner(case, **settings):
    twin = _FlakyTwin(case)
    clock = [1000.0]
    runner = EngineRunner(twin, SafetyMonitor(case, Limits(), twin.structure.tributary),
                          InputSet(InputBounds(water_depth=case.water_depth)),
                          lambda: clock[0], RunnerSettings(dt=DT, **settings), _Log())
    return runner, clock


def _run_until_idle(runner, passes: int = 10_000) -> None:
    for _ in range(passes):
        if runner._tick() > 0:
            return
    raise AssertionError("the runner never went idle")


def test_stamps_are_start_plus_model_time_and_steps_follow_the_clock(case):
    r, clock = _runner(case)
    _run_until_idle(r)  # anchors the timeline at 1000 s
    assert r.latest.stamp_ns == 1000 * 10**9
    clock[0] += 1.0
    _run_until_idle(r)
    assert r.counters.steps == 5  # 1 s of 0.2 s steps
    assert r.latest.stamp_ns == pytest.approx(1001e9, abs=1e3)
    assert r.latest.snapshot.t == pytest.approx(r.twin.time)
    assert r.lag(clock[0]) == pytest.approx(0.0, abs=1e-6)
    clock[0] += 0.1  # less than a step owed: nothing to do, the lag is visible
    _run_until_idle(r)
    assert r.counters.steps == 5 and r.lag(clock[0]) == pytest.approx(0.1)


@pytest.mark.parametrize("extra,jump", [(-0.01, False), (+0.01, True)])
def test_jump_rule_is_max_speed_times_elapsed_plus_margin(case, extra, jump):
    r, clock = _runner(case, jump_margin=5.0)
    _run_until_idle(r)
    r.inputs.offer("vessel_offset", (10.0, 0.0), clock[0])
    _run_until_idle(r)
    assert r.counters.resyncs["first_sample"] == 1 and r.counters.jumps == 0
    assert r.twin.offset_target.tolist() == [10.0, 0.0]
    clock[0] += 2.0
    # the rule at its boundary: max_speed x 2 s + 5 m (2 m/s in the coarse case: 9 m), diagonal
    d = case.vessel.max_speed * 2.0 + 5.0 + extra
    r.inputs.offer("vessel_offset", (10.0 + d / math.sqrt(2), d / math.sqrt(2)), clock[0])
    _run_until_idle(r)
    assert r.counters.jumps == int(jump) and r.counters.resyncs["jump"] == int(jump)
    if jump:
        assert f"position-reference jump of {d:.1f} m in 2.00 s" in r.counters.last_jump[1]


def test_skip_ahead_beyond_resync_lag(case):
    r, clock = _runner(case, resync_lag=10.0)
    _run_until_idle(r)
    clock[0] += 100.0
    _run_until_idle(r)
    c = r.counters
    assert c.resyncs["lag"] == 1
    assert c.dropped_time == pytest.approx(100.0, abs=1e-6)  # whole steps of the 100 s lag
    assert c.steps == 0 and r.lag(clock[0]) == pytest.approx(0.0, abs=1e-6)
    assert c.last_resync.kind == "lag" and "skipping 100.0 s ahead" in c.last_resync.message


def test_failures_in_a_row_resync_and_the_clock_moves_on(case):
    r, clock = _runner(case, failures_to_resync=3)
    _run_until_idle(r)
    r.twin.fail = True
    t_model = r.twin.time
    clock[0] += 1.0  # five steps owed, all fail
    _run_until_idle(r)
    c = r.counters
    assert c.failures == 5 and c.resyncs["failures"] == 1 and c.consecutive_failures == 2
    assert c.dropped_time == pytest.approx(1.0)
    assert r.twin.time == t_model and r.lag(clock[0]) == pytest.approx(0.0, abs=1e-6)
    assert "3 failed steps in a row (last: injected failure)" in c.last_resync.message
    r.twin.fail = False
    clock[0] += 1.0
    _run_until_idle(r)
    assert c.consecutive_failures == 0 and r.twin.time == pytest.approx(t_model + 1.0)


def test_clock_jumping_back_reanchors(case):
    r, clock = _runner(case, resync_lag=10.0)
    _run_until_idle(r)
    clock[0] += 1.0
    _run_until_idle(r)
    clock[0] -= 50.0
    _run_until_idle(r)
    assert r.lag(clock[0] + 1e-3) < DT  # stamps continue from the new clock
    clock[0] += 0.4
    _run_until_idle(r)
    assert r.counters.steps == 7 and r.counters.resyncs["lag"] == 0


def test_alarm_checks_run_for_the_states_read_and_match_an_evaluation_at_every_step(case):
    """The runner hands each state over with its checks pending: a state nobody reads costs
    no evaluation, and the states that are read get exactly the results of a monitor that
    evaluated them as they were made (windows, wear and hysteresis as at that step)."""
    r, clock = _runner(case)
    twin = r.twin
    s = twin.structure
    ref = SafetyMonitor(case, Limits(), s.tributary)
    ds = (s.drillstring_tension.weight, s.drillstring.bending_stiffness)
    expected = {}

    def observe(snap, dt):  # runs on the step, after the runner's monitor observed it
        ref.observe(snap, dt, twin_slip_speeds(twin))
        if r.counters.steps % 2 == 0:  # every other state is read below
            expected[r.counters.steps + 1] = ref.evaluate(snap, twin.riser_top_tension, *ds)

    _run_until_idle(r)
    r.inputs.offer("vessel_offset", (32.0, 4.0), clock[0])  # a 6.5 % offset: alarms raised
    _run_until_idle(r)
    ref.evaluate(r.latest.snapshot, twin.riser_top_tension, *ds)  # the resync state, read
    r.latest.results  # noqa: B018 - read as the node reads it
    r.observers.append(observe)
    states = []
    for _ in range(30):
        clock[0] += DT
        _run_until_idle(r)
        states.append((r.counters.steps, r.latest))
    assert [c.alarms.done for _, c in states] == [False] * 30
    for steps, done in states:
        if steps in expected:
            got = done.results
            want = expected[steps]
            assert [(g.name, g.level, g.value, g.utilisation) for g in got] == \
                [(w.name, w.level, w.value, w.utilisation) for w in want]
            assert [(g.message, g.extra) for g in got] == [(w.message, w.extra) for w in want]
    assert sum(c.alarms.done for _, c in states) == 15
    assert max(g.level for g in states[-2][1].results) > 0  # the checks were not all OK
    # a state older than one already read: its results, the hysteresis left as it is
    levels = dict(r.monitor.levels)
    older = states[1][1]
    assert not older.alarms.done
    assert len(older.results) == len(SafetyMonitor.CHECKS)
    assert r.monitor.levels == levels


def test_latency_percentiles_are_numpys_linear_interpolation():
    """``Percentiles`` reads its percentiles off the sorted ring buffer: numpy's linear
    interpolation of the samples held (the newest ``size`` once the ring has wrapped)."""
    rng = np.random.default_rng(7)
    for count in (1, 2, 5, 2000, 2600):
        p = Percentiles(size=2000)
        samples = rng.exponential(2e-3, count)
        for x in samples:
            p.add(float(x))
        held = samples[-2000:]
        for q in (0.0, 1.0, 37.5, 50.0, 99.0, 99.9, 100.0):
            assert p.percentile(q) == pytest.approx(float(np.percentile(held, q)), rel=1e-12)
    assert math.isnan(Percentiles().percentile(50.0))
    with pytest.raises(ValueError, match="within"):
        p.percentile(101.0)
