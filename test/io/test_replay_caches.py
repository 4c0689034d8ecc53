"""The replay's caches give what a fresh computation gives: the watch-circle statuses built
in two steps (levels at every publication, text when /diagnostics is due), the cached VIV
and fatigue statuses, and ``riser/fatigue`` written as a draft from cached columns (the
message's bytes)."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from drillriser_ros.assessments.limits import ERROR, OK, WARN
from drillriser_ros.engine.twin import Twin
from drillriser_ros.io.case_file import load_case
from drillriser_ros.io.mcap.cdr import encode
from drillriser_ros.monitors import params as prm
from drillriser_ros.monitors.diagnostics import Updater

pytestmark = pytest.mark.io

CASE = Path(__file__).resolve().parents[2] / "config" / "cases" / \
    "deepwater_2000m_operational.yaml"


@pytest.fixture(scope="module")
def twin() -> Twin:
    # coarse: the yellow circle at about 21 m east, the red at about 240 m
    case = load_case(CASE, {"mesh.element_length": 100.0, "fatigue.block_length": 1.0})
    return Twin(case, start_static=True)


class _Logger:
    def __init__(self) -> None:
        self.logged: list = []

    def add_topic(self, *args) -> None:
        pass

    def log(self, topic, msg, stamp) -> None:
        self.logged.append((topic, msg, stamp))


def test_watch_circle_levels_then_details_equal_the_full_statuses(twin) -> None:
    from drillriser_ros.replay.hooks import ReplayWatchCircle

    params = prm.defaults()
    limits = prm.limits_from(params)
    up = Updater("drillriser", "riser")
    two = ReplayWatchCircle(twin.case, limits, params)
    one = ReplayWatchCircle(twin.case, limits, params)
    log = _Logger()
    first = two.manager.statuses(up.status, 0.0)  # before the first circle
    assert first == one.manager.statuses(up.status, 0.0)
    levels_seen = set()
    for k in range(40):  # out past the yellow circle and back: the hysteresis moves
        t = 1.0 * k
        r = 1.5 * (k if k < 20 else 40 - k)
        snap = SimpleNamespace(vessel_offset=np.array([r, 0.3 * r]))
        for wc in (two, one):
            wc.tick(t, twin, snap, log, int(t * 1e9))
        light = two.levels(up.status, t)
        full = one.statuses(up.status, t)
        assert [(s.name, s.level) for s in light] == [(s.name, s.level) for s in full]
        assert two.details(up.status, t) == full  # message and key/values too
        assert two.details(up.status, t) == full  # asking again changes nothing
        levels_seen.add(full[0].level)
    assert levels_seen == {OK, WARN, ERROR}


def test_viv_and_fatigue_statuses_are_cached_and_fresh(twin) -> None:
    from drillriser_ros.replay.hooks import ReplayHook

    hook = ReplayHook(twin.case, twin, _Logger())
    up = Updater("drillriser", "riser")
    a = hook.statuses(up)
    assert hook.statuses(up) == a
    viv = hook.viv
    current = np.array(twin.sea.current)
    assert viv.status(current) is viv.status(current)  # cached
    assert viv.status(current) == viv._status(current)
    faster = 3.0 * current + 0.5
    assert viv.status(faster) == viv._status(faster)  # a new current: screened again
    assert viv.status(faster) != viv.status(current)


def test_fatigue_cloud_draft_from_cached_columns_has_the_message_bytes(twin) -> None:
    from builtin_interfaces.msg import Time

    from drillriser_ros.messages import conversions as conv
    from drillriser_ros.monitors.fatigue import fatigue_columns
    from drillriser_ros.replay.hooks import ReplayHook

    log = _Logger()
    hook = ReplayHook(twin.case, twin, log)
    snap = twin.snapshot()
    dt = twin.case.time.step
    for k in range(int(round(2.5 / dt))):  # two blocks of 1 s counted, one open
        hook.observe(snap, dt)
        hook.publish(int(k * dt * 1e9), k * dt)
        cols = hook.columns()
        fresh = fatigue_columns(hook.fatigue, hook.viv.damage_rate())
        assert cols.keys() == fresh.keys()
        assert all(np.array_equal(cols[n], fresh[n], equal_nan=True) for n in cols)
    assert hook.fatigue.blocks == 2
    assert len(log.logged) == 3  # at 1 Hz
    topic, draft, stamp = log.logged[-1]
    sec, nsec = divmod(stamp, 1_000_000_000)
    hdr = conv.header(Time(sec=sec, nanosec=nsec), conv.FRAME_ID)
    msg = conv.pack_cloud(fatigue_columns(hook.fatigue, hook.viv.damage_rate()), hdr)
    assert encode(draft) == encode(msg)
