"""CSV and JSON writers: round-trip exactness and strict JSON."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from drillriser_ros.io.tables import jsonable, read_csv, write_csv, write_json


def test_csv_round_trip_is_exact(tmp_path):
    rng = np.random.default_rng(1)
    x = rng.normal(size=50) * 10.0 ** rng.integers(-12, 12, size=50)
    p = write_csv(tmp_path / "t.csv", {"a_m": x, "n": np.arange(50), "name": ["a,b"] * 50})
    back = read_csv(p)
    np.testing.assert_array_equal(back["a_m"], x)
    np.testing.assert_array_equal(back["n"], np.arange(50))
    assert list(back["name"]) == ["a,b"] * 50
    assert p.read_text().splitlines()[0] == "a_m,n,name"


def test_csv_rejects_ragged_columns(tmp_path):
    with pytest.raises(ValueError, match="differ in length"):
        write_csv(tmp_path / "t.csv", {"a": [1, 2], "b": [1]})


def test_json_is_strict_and_keeps_infinity(tmp_path):
    p = write_json(tmp_path / "s.json", {"inf": math.inf, "nan": math.nan,
                                         "arr": np.array([1.5, 2.5]), "i": np.int64(3),
                                         "t": (1, 2)})
    data = json.loads(p.read_text(), parse_constant=lambda c: pytest.fail(c))
    assert data == {"inf": "inf", "nan": None, "arr": [1.5, 2.5], "i": 3, "t": [1, 2]}
    assert jsonable(-math.inf) == "-inf"
