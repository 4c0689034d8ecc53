"""The synthetic rig feed's real-sea options: a surge on the vessel offset, waves and a current
held at given values, the profile along the current; the default feed unchanged by them. A few
seconds of feed, read back with ``load_recording`` (no ROS)."""

import math

import pytest

from drillriser_ros.replay import load_recording, write_synthetic_recording

pytestmark = pytest.mark.io

T0 = 1_700_000_000_000_000_000
DEPTH = 2000.0  # m
#: The real-sea feed of the benchmark: offset at 10 Hz, sea state every second, a 1.5 m surge
#: at 9 s, 3 m waves at 9 s travelling east, 1.2 m/s of current at 30 deg.
REAL_SEA = {"offset_rate": 10.0, "sea_state_every": 1.0, "surge_amplitude": 1.5,
            "surge_period": 9.0, "wave_height": 3.0, "wave_period": 9.0, "wave_direction": 0.0,
            "current_speed": 1.2, "current_direction": 30.0}


def by_name(rec):
    out = {}
    for e in rec.events:
        out.setdefault(e.name, []).append(e)
    return out


def test_real_sea_feed_rates_topics_and_values(tmp_path):
    path = tmp_path / "sea.mcap"
    n = write_synthetic_recording(path, 3.0, water_depth=DEPTH, start_ns=T0, profile=False,
                                  **REAL_SEA)
    rec = load_recording(path)
    ev = by_name(rec)
    assert sum(len(v) for v in ev.values()) == n == 31 + 3 * 4
    assert {e.raw.topic for e in rec.events} == {
        "/vessel/offset", "/sea_state/wave", "/sea_state/current", "/sea_state/wind"}
    assert rec.t0_ns == T0 and rec.duration == pytest.approx(3.0)
    # the offset at 10 Hz, the sea state at 1 Hz (log times in ns from the start)
    assert [e.raw.log_time - T0 for e in ev["vessel_offset"]] == \
        [round(k * 1e8) for k in range(31)]
    for name in ("wave", "current", "wind"):
        assert [e.raw.log_time - T0 for e in ev[name]] == [k * 1_000_000_000 for k in range(4)]

    def offset(t):
        x = DEPTH * (0.004 + 0.003 * math.sin(2 * math.pi * t / 600.0)) \
            + 1.5 * math.sin(2 * math.pi * t / 9.0)
        return x, DEPTH * 0.002 * math.sin(2 * math.pi * t / 900.0)

    for k in (5, 23):  # t = 0.5 s and 2.3 s
        e = ev["vessel_offset"][k]
        assert e.t == pytest.approx(k / 10)
        x, y = offset(k / 10)
        assert e.value[0] == pytest.approx(x, abs=1e-12)
        assert e.value[1] == pytest.approx(y, abs=1e-12)
        assert e.value[2] == 0.0
    # the surge is all that differs from the same feed without one
    calm = tmp_path / "calm.mcap"
    write_synthetic_recording(calm, 3.0, water_depth=DEPTH, start_ns=T0, profile=False,
                              **{**REAL_SEA, "surge_amplitude": 0.0})
    still = by_name(load_recording(calm))["vessel_offset"]
    for k in (5, 23):
        dx = ev["vessel_offset"][k].value[0] - still[k].value[0]
        assert dx == pytest.approx(1.5 * math.sin(2 * math.pi * k / 90.0), abs=1e-12)
        assert ev["vessel_offset"][k].value[1] == still[k].value[1]
    for k in (1, 3):
        assert ev["wave"][k].value == (3.0, 9.0, 0.0)
        east, north = ev["current"][k].value
        assert math.hypot(east, north) == pytest.approx(1.2)
        assert math.degrees(math.atan2(north, east)) == pytest.approx(30.0)
    # the wind as in the default feed: 5 m/s east at the start, building slowly
    assert ev["wind"][0].value == (5.0, 1.0)


def test_real_sea_profile_follows_the_current(tmp_path):
    path = tmp_path / "sea.mcap"
    write_synthetic_recording(path, 1.0, water_depth=DEPTH, start_ns=T0, **REAL_SEA)
    ev = by_name(load_recording(path))
    assert len(ev["current_profile"]) == 2
    rows = ev["current_profile"][1].value
    assert rows[:, 0].tolist() == [0.0, 0.3 * DEPTH, DEPTH]
    east, north = ev["current"][1].value
    assert rows[0, 1:].tolist() == pytest.approx([east, north])
    assert rows[1, 1:].tolist() == pytest.approx([0.6 * east, 0.6 * north])
    assert rows[2, 1:].tolist() == [0.0, 0.0]


def test_default_feed_unchanged_by_the_options(tmp_path):
    """The options at their defaults give the same bytes as leaving them out; a building sea
    still builds (wave and current vary between sea states)."""
    a, b = tmp_path / "a.mcap", tmp_path / "b.mcap"
    kw = {"offset_rate": 2.0, "sea_state_every": 30.0, "water_depth": 500.0, "start_ns": T0}
    na = write_synthetic_recording(a, 90.0, **kw)
    nb = write_synthetic_recording(b, 90.0, surge_amplitude=0.0, surge_period=9.0,
                                   wave_height=None, wave_period=None, wave_direction=None,
                                   current_speed=None, current_direction=None, **kw)
    assert na == nb and a.read_bytes() == b.read_bytes()
    ev = by_name(load_recording(a))
    assert len(ev["vessel_offset"]) == 181 and len(ev["wave"]) == 4
    assert ev["wave"][0].value[0] == 2.5 and ev["wave"][3].value[0] > 2.5
    assert ev["current"][0].value == (1.0, 0.0)


def test_surge_needs_a_period(tmp_path):
    with pytest.raises(ValueError, match="surge_period"):
        write_synthetic_recording(tmp_path / "x.mcap", 1.0, surge_amplitude=1.0,
                                  surge_period=0.0)
