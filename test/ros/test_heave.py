"""The riser top's heave (``vessel/offset`` z) from the message to the stroke check, without
ROS or threads: validation, hand-over with the offset, staleness, the other position
sources, and the engine runner passing it to the alarms."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from drillriser_ros.assessments.limits import ERROR, OK, WARN, Limits
from drillriser_ros.engine.twin import Twin
from drillriser_ros.io.case_file import load_case
from drillriser_ros.monitors import params as prm
from drillriser_ros.monitors.inputs import InputBounds, InputSet, parse_frames
from drillriser_ros.monitors.runner import EngineRunner, RunnerSettings
from drillriser_ros.monitors.safety import SafetyMonitor

COARSE_CASE = Path(__file__).resolve().parent / "cases" / "coarse_500m.yaml"


def _inputs(**bounds) -> InputSet:
    return InputSet(InputBounds(water_depth=500.0, **bounds))


@pytest.mark.parametrize("z,words", [
    (math.nan, "non-finite"), (math.inf, "non-finite"),
    (15.01, "beyond +/-15 m (inputs.max_heave)"), (-20.0, "beyond +/-15 m"),
])
def test_a_bad_heave_rejects_the_whole_sample(z, words):
    s = _inputs()
    assert not s.offer("vessel_offset", (3.0, 0.0, z), 1.0)
    slot = s.slots["vessel_offset"]
    assert (slot.accepted, slot.rejected, slot.value) == (0, 1, None)
    assert slot.last_reject_reason.startswith("vessel_offset: ") and words in \
        slot.last_reject_reason
    assert s.take(1.0) == {} and s.heave == 0.0


def test_the_heave_comes_with_the_offset_it_was_sent_with():
    s = _inputs(frames=parse_frames(["vessel_ref 10 0 90"]))
    assert s.heave == 0.0  # nothing taken yet
    assert s.offer("vessel_offset", (3.0, 0.0, 15.0), 1.0)  # the bound is inclusive
    assert s.heave == 0.0  # offered, not yet taken: the model has not got it
    assert s.take(1.0)["vessel_offset"] == (3.0, 0.0) and s.heave == 15.0
    # latest only, and a frame turns about z: the heave is the same in every frame
    from drillriser_ros.monitors.inputs import FrameOffset

    s.offer("vessel_offset", (1.0, 1.0, 2.0), 1.1, frame=FrameOffset(10.0, 0.0, math.pi / 2))
    s.offer("vessel_offset", (1.0, 0.0, -4.5), 1.2, frame=FrameOffset(10.0, 0.0, math.pi / 2))
    assert s.take(1.2)["vessel_offset"] == pytest.approx((10.0, 1.0)) and s.heave == -4.5
    # a two-value sample (an older producer, the tests' feeds) has no heave
    s.offer("vessel_offset", (2.0, 0.0), 1.3)
    s.take(1.3)
    assert s.heave == 0.0


def test_a_stale_offset_holds_its_heave_like_its_offset():
    """The decision: while ``vessel/offset`` is stale the model holds the last offset and the
    alarms the last heave; ``inputs`` is STALE and says so. A fresh sample replaces both."""
    s = _inputs()
    s.offer("vessel_offset", (3.0, 0.0, 8.0), 10.0)
    s.take(10.0)
    assert s.take(13.0) == {}  # 3 s > the 2 s timeout
    level, message, _ = s.status(13.0)
    assert level == 3 and "stale (holding last value): vessel_offset" in message
    assert s.heave == 8.0
    s.offer("vessel_offset", (3.0, 0.0, 0.0), 14.0)
    s.take(14.0)
    assert s.heave == 0.0 and s.status(14.0)[0] != 3


@pytest.mark.parametrize("source", ["fix", "odometry"])
def test_other_position_sources_give_no_heave(source):
    """A fix's altitude is an ellipsoidal height (geoid, tide, antenna), an odometry's z has
    no still-water datum: neither is heave. A change of source drops a heave held from
    ``vessel/offset``; the offset's z is still validated while it is not in use."""
    s = _inputs()
    s.offer("vessel_offset", (3.0, 0.0, 6.0), 1.0)
    s.take(1.0)
    assert s.heave == 6.0
    s.bounds = InputBounds(water_depth=500.0, position_source=source,
                           well_latitude=27.0, well_longitude=-90.0)
    s.take(1.1)
    assert s.heave == 0.0
    s.offer("vessel_offset", (3.0, 0.0, 7.0), 1.2)
    s.offer("vessel_odometry", (3.0, 0.0), 1.2)
    s.take(1.2)
    assert s.heave == 0.0
    assert not s.offer("vessel_offset", (3.0, 0.0, 99.0), 1.3)


def test_max_heave_is_a_parameter():
    p = prm.defaults()
    assert p["inputs.max_heave"] == 15.0
    assert prm.bounds_from(p, 500.0).max_heave == 15.0
    p["inputs.max_heave"] = 5.0
    s = InputSet(prm.bounds_from(p, 500.0))
    assert s.offer("vessel_offset", (0.0, 0.0, 5.0), 1.0)
    assert not s.offer("vessel_offset", (0.0, 0.0, 5.5), 1.1)
    p["inputs.max_heave"] = 0.0
    assert "inputs.max_heave" in (prm.validate(p) or "")


class _Log:
    def info(self, m: str) -> None: ...
    def warning(self, m: str) -> None: ...
    def error(self, m: str) -> None: ...


def _stroke(runner: EngineRunner):
    return next(r for r in runner.latest.results if r.name == "stroke")


def test_the_engine_runner_passes_the_taken_heave_to_the_stroke_check():
    case = load_case(COARSE_CASE)
    twin = Twin(case)
    clock = [1000.0]
    r = EngineRunner(twin, SafetyMonitor(case, Limits(), twin.structure.tributary),
                     InputSet(InputBounds(water_depth=case.water_depth)), lambda: clock[0],
                     RunnerSettings(dt=case.time.step), _Log())

    def run(z: float) -> None:
        r.inputs.offer("vessel_offset", (5.0, 0.0, z), clock[0])
        for _ in range(100):
            if r._tick() > 0:
                break
        clock[0] += case.time.step

    run(0.0)
    assert _stroke(r).level == OK and dict(_stroke(r).extra)["heave_m"] == 0.0
    for z in (8.0, -8.0):
        run(z)
        run(z)  # one step owed: the state stepped with this sample is evaluated with it
        st = _stroke(r)
        assert st.level in (WARN, ERROR), st.message
        assert dict(st.extra)["heave_m"] == z and f"heave {z:+.2f} m" in st.message
    for _ in range(3):  # hysteresis: back to OK once the heave is gone
        run(0.0)
    assert _stroke(r).level == OK and r.heave == 0.0
