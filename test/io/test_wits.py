"""WITS level 0: frames written here, the mapping file, unit conversions against independent
values, and what becomes of bad frames and items."""

from __future__ import annotations

from pathlib import Path

import pytest

from drillriser_ros.case.schema import ConfigError
from drillriser_ros.io import rig_feed, wits
from drillriser_ros.io.nmea import LineBuffer

CONFIG = Path(__file__).resolve().parents[2] / "config" / "wits.yaml"


def feed(text: str | bytes, reader: wits.WitsReader | None = None, t: float = 100.0):
    r = reader or wits.WitsReader()
    b = LineBuffer(wits.MAX_LINE_BYTES)
    data = text.encode() if isinstance(text, str) else text
    out = [v for line in b.feed(data) if (v := r.parse(line, t)) is not None]
    if b.too_long:
        r.dropped_too_long(b.too_long)
    return out, r


def test_shipped_mapping_is_the_default():
    m = wits.load_mapping(CONFIG)
    assert m == wits.default_mapping("metric")
    assert {i.name: i.code for i in m.items.values()} == {
        "hook_load": "0114", "weight_on_bit": "0116", "rotary_speed": "0120",
        "mud_density": "0132", "tensioner_load": "0141"}


def test_unit_factors_against_independent_values():
    # NIST SP 811 (2008) appendix B.8, to half a unit of the last digit printed there
    assert wits.LBF_N == pytest.approx(4.448222, abs=5e-7)
    assert wits.PPG_KG_M3 == pytest.approx(119.8264, abs=5e-5)
    assert wits.LB_FT3_KG_M3 == pytest.approx(16.01846, abs=5e-6)
    assert wits.US_GALLON_M3 == pytest.approx(3.785412e-3, abs=5e-10)
    assert wits.TF_N == 9806.65


def test_metric_frame():
    text = "&&\r\n0114180.5\r\n0116012.25\r\n0120120\r\n01321250\r\n0141850\r\n!!\r\n"
    (values,), r = feed(text)
    assert values == pytest.approx({"hook_load": 180.5e4, "weight_on_bit": 12.25e4,
                                    "rotary_speed": 120.0, "mud_density": 1250.0,
                                    "tensioner_load": 850e4})
    assert r.counts.frames == 1 and not r.counts.rejected
    assert r.counts.total() == r.counts.lines == 7


def test_imperial_frame():
    text = "&&\n0114400\n011625\n0120 90\n013210.5\n01411900\n!!\n"
    (values,), _ = feed(text, wits.WitsReader(wits.default_mapping("imperial")))
    assert values["hook_load"] == pytest.approx(400 * 4448.2216152605)
    assert values["weight_on_bit"] == pytest.approx(25 * 4448.2216152605)
    assert values["rotary_speed"] == 90.0
    assert values["mud_density"] == pytest.approx(10.5 * 119.826427, rel=1e-8)
    assert values["tensioner_load"] == pytest.approx(1900 * 4448.2216152605)


def test_item_unit_overrides_the_setting():
    m = wits.mapping_from({"units": "imperial", "items": {
        "mud_density": {"code": "0131", "unit": "sg"},
        "tensioner_load": {"code": "0201", "unit": "tf", "range": [0, 5e7]}}}, "test")
    (values,), _ = feed("&&\n01311.2\n0201800\n!!\n", wits.WitsReader(m))
    assert values == pytest.approx({"mud_density": 1200.0, "tensioner_load": 800 * 9806.65})


@pytest.mark.parametrize("data, message", [
    ({"units": "cgs"}, "units = 'cgs'"),
    ({"items": {"hook_load": {"unit": "ppg"}}}, "items.hook_load.unit = 'ppg'"),
    ({"items": {"hook_load": {"code": "114"}}}, "four digits"),
    ({"items": {"hookload": {}}}, "unknown item name"),
    ({"items": {"rotary_speed": {"range": [10, 1]}}}, "min < max"),
    ({"items": {"rotary_speed": {"code": "0114"}}}, "also items.hook_load.code"),
    ({"units": "metric", "extra": 1}, "unknown key"),
])
def test_mapping_errors_name_the_key(data, message):
    with pytest.raises(ConfigError, match=message):
        wits.mapping_from(data, "wits.yaml")


def test_disabled_item_is_not_published():
    m = wits.mapping_from({"items": {"tensioner_load": {"enabled": False}}}, "test")
    (values,), r = feed("&&\n0141850\n0120100\n!!\n", wits.WitsReader(m))
    assert values == {"rotary_speed": 100.0}
    assert r.counts.rejected == {"unknown_item": 1}


def test_bad_items_are_counted():
    text = ("&&\n0199123\n0114abc\n0114\n01x4100\n0120-999.25\n0120900\n0114inf\n"
            "0120 60\n!!\n")
    (values,), r = feed(text)
    assert values == {"rotary_speed": 60.0}
    assert r.counts.rejected == {"unknown_item": 1, "malformed_item": 4, "null_value": 1,
                                 "out_of_range": 1}
    assert r.counts.total() == r.counts.lines


def test_frame_without_end_is_dropped():
    text = "&&\n0114100\n0120100\n&&\n0120110\n!!\n0120 5\n!!\n"
    (values,), r = feed(text)
    assert values == {"rotary_speed": 110.0}  # the first frame's values never publish
    assert r.counts.unterminated_frames == 1
    assert r.counts.rejected == {"outside_frame": 2}
    assert r.counts.total() == r.counts.lines


def test_frame_timeout_and_size_bound():
    r = wits.WitsReader()
    r.parse("&&", 0.0)
    r.parse("0114100", 1.0)
    assert r.parse("!!", 1.0 + wits.FRAME_TIMEOUT_S + 1.0) is None  # the frame timed out
    assert r.counts.unterminated_frames == 1
    lines = "&&\n" + "0199123\n" * (wits.MAX_FRAME_ITEMS + 10) + "!!\n"
    out, r = feed(lines)
    assert out == [] and r.counts.unterminated_frames == 1
    assert r.counts.rejected["frame_too_long"] >= 1
    assert r.counts.total() == r.counts.lines


def test_huge_and_binary_lines():
    out, r = feed(b"&&\n" + b"0114" + b"9" * 2_000_000 + b"\n\xff\xfe\x00\n0120100\n!!\n")
    assert out == [{"rotary_speed": 100.0}]
    assert r.counts.rejected == {"too_long": 1, "not_ascii": 1}
    assert r.counts.total() == r.counts.lines


def test_rig_feed_frames_round_trip():
    si = {"hook_load": 2.1e6, "weight_on_bit": 1.5e5, "rotary_speed": 95.0,
          "mud_density": 1380.0, "tensioner_load": 9.0e6}
    for units in ("metric", "imperial"):
        m = wits.default_mapping(units)
        (values,), _ = feed(rig_feed.wits_frame_si(si, m), wits.WitsReader(m))
        assert values == pytest.approx(si, rel=1e-5)  # 6 significant digits on the wire
    with pytest.raises(ValueError):
        rig_feed.wits_frame({"114": 1.0})
