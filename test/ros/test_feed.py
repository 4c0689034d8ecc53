"""The synthetic rig feed drives the twin: every sample it sends is accepted."""

from __future__ import annotations

import math

import pytest
from rclpy.parameter import Parameter

from drillriser_ros.assessments.limits import STALE
from drillriser_ros.ros.feed import FeedNode, FeedScenario

pytestmark = pytest.mark.ros


def test_scenario_is_smooth_and_plausible():
    sc = FeedScenario(water_depth=2000.0)
    offsets = [sc.offset(0.5 * i) for i in range(1200)]
    r = [math.hypot(*o) for o in offsets]
    assert max(r) < 0.2 * 2000.0  # inside the node's default offset bound
    assert max(r) - min(r) > 5.0  # it drifts
    heights = [sc.wave(10.0 * i)[0] for i in range(100)]
    assert 0 < min(heights) < max(heights) < 30
    dirs = [math.degrees(math.atan2(*reversed(sc.current(10.0 * i)))) for i in range(31)]
    assert max(dirs) - min(dirs) > 30.0  # the current turns
    assert sc.offset(12.3) == FeedScenario(water_depth=2000.0).offset(12.3)  # reproducible


def test_feed_inputs_accepted_by_the_node(harness_factory):
    h = harness_factory()
    feed = FeedNode(FeedScenario(water_depth=500.0), context=h.node.context,
                    parameter_overrides=[Parameter("use_sim_time", value=True),
                                         Parameter("water_depth", value=500.0)])
    h.executor.add_node(feed)
    try:
        def fed() -> bool:
            s = h.node.inputs.slots
            return all(s[n].accepted > 0 for n in ("vessel_offset", "wave", "current", "wind"))

        assert h.advance(20.0, until=fed)
        h.advance(4.0)
        assert sum(s.rejected for s in h.node.inputs.slots.values()) == 0
        assert h.level("inputs") != STALE
        target = h.node.twin.offset_target
        assert 0.0 < math.hypot(*target) < 0.2 * 500.0  # the feed's drift reached the model
        assert feed.published > 0
    finally:
        h.executor.remove_node(feed)
        feed.destroy_node()
