"""The small diagnostic_updater equivalent: publication on period and on level change."""

from __future__ import annotations

from drillriser_ros.monitors.diagnostics import Updater


def test_publishes_on_period_and_on_level_change():
    level = [0]
    up = Updater("drillriser", "hw", period=1.0)
    up.add(lambda: [up.status("a", level[0], "m")])
    s = up.collect()
    assert s[0].name == "drillriser: a" and s[0].hardware_id == "hw"
    assert up.due(0.0, s)
    up.mark_published(0.0, s)
    assert not up.due(0.5, up.collect())
    level[0] = 2
    s = up.collect()
    assert up.due(0.5, s)  # at once on a level change
    up.mark_published(0.5, s)
    assert not up.due(1.4, up.collect())
    assert up.due(1.5, up.collect())
    assert up.worst() == 2


def test_a_failing_task_becomes_an_error_status():
    up = Updater("drillriser", "hw")

    def broken():
        raise RuntimeError("boom")

    up.add(broken)
    up.add(lambda: [up.status("fine", 0, "ok")])
    s = up.collect()
    assert [x.level for x in s] == [2, 0]
    assert "boom" in s[0].message
