"""The parameter table: defaults valid, the shipped YAML in sync, refusals with reasons."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from drillriser_ros.assessments.limits import Limits
from drillriser_ros.monitors import params as prm

ROOT = Path(__file__).resolve().parents[2]


def _flatten(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flatten(v, f"{prefix}{k}."))
        else:
            out[prefix + k] = v
    return out


def test_defaults_are_valid_and_give_the_default_limits():
    p = prm.defaults()
    assert prm.validate(p) is None
    assert prm.limits_from(p) == Limits()
    for spec in (*prm.SPECS, *prm.OPERATING):
        if spec.lo is not None and not isinstance(spec.default, bool):
            assert spec.lo <= spec.default <= spec.hi, spec.name
        assert spec.description


def test_shipped_params_file_matches_the_table():
    data = yaml.safe_load((ROOT / "config" / "drillriser.yaml").read_text())
    values = _flatten(data["drillriser"]["ros__parameters"])
    table = prm.defaults()
    assert set(values) <= set(table), set(values) - set(table)
    for name, value in values.items():
        assert value == table[name], name
        # rclpy refuses an int for a double parameter: the file must say 2.0, not 2
        assert type(value) is type(table[name]), name
    assert set(table) - set(values) == {"case_overrides"}


@pytest.mark.parametrize("name,value,words", [
    ("alarms.mode", "tripping", "one of"),
    ("alarms.warn_fraction", math.nan, "finite"),
    ("alarms.warn_fraction", 2.0, "out of range"),
    ("alarms.top_tension.tensioners_out", 6, "tensioners_out"),
    ("alarms.hysteresis_fraction", 0.5, "hysteresis"),  # with warn_fraction 0.4
    ("solver.lag_error", 20.0, "solver.resync_lag"),    # above the 10 s skip-ahead lag
    ("solver.lag_warn", 6.0, "solver.lag_error"),       # above the 5 s ERROR lag
])
def test_refusals_name_the_reason(name, value, words):
    p = prm.defaults()
    p["alarms.warn_fraction"] = 0.4 if name != "alarms.warn_fraction" else 0.8
    p[name] = value
    reason = prm.validate(p)
    assert reason is not None and words in reason


def test_bounds_and_timeouts():
    p = prm.defaults()
    p["inputs.max_offset_fraction"] = 0.1
    b = prm.bounds_from(p, 2000.0)
    assert b.max_offset == pytest.approx(200.0)
    assert prm.timeouts_from(p)["vessel_offset"] == 2.0
