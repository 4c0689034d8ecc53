"""Case validation: every bad input raises ConfigError naming the dotted key (or the quantity)."""

from __future__ import annotations

import math

import pytest

from drillriser_ros.case import Case, ConfigError, case_from_dict, case_to_dict, with_overrides
from drillriser_ros.case.schema import field_info


@pytest.mark.parametrize("overrides, key", [
    ({"riser.colour": "red"}, "riser.colour"),
    ({"enviroment.current.direction": 10.0}, "enviroment"),
    ({"environment.current.speed": 1.0}, "environment.current.speed"),
    ({"time.dt": 0.1}, "time.dt"),
], ids=["nested", "misspelt-section", "deep", "time"])
def test_unknown_keys_are_rejected(overrides, key):
    with pytest.raises(ConfigError, match="unknown key") as err:
        with_overrides(Case(), overrides)
    assert key in str(err.value)


@pytest.mark.parametrize("key, value", [
    ("water_depth", 0.5),
    ("water_depth", 1e5),
    ("water_depth", math.inf),
    ("gravity", -9.81),
    ("riser.wall_thickness", -0.01),       # negative thickness
    ("drillstring.wall_thickness", 0.0),   # open lower bound: zero is not a pipe
    ("riser.outer_diameter", 0.0),
    ("riser.youngs_modulus", -210e9),
    ("riser.top_tension_ratio", -1.0),
    ("contact.stiffness", 0.0),
    ("contact.friction", 3.0),
    ("fluids.inertia_coefficient", 0.5),
    ("time.step", 0.0),
    ("time.hht_alpha", -0.5),
    ("time.hht_alpha", 0.1),
    ("mesh.elements", -1),
    ("environment.wave.period", 0.0),
    ("environment.current.latitude", 0.0),
])
def test_out_of_range_values_name_key_and_range(key, value):
    """The message names the dotted key and says 'out of range' with the allowed interval."""
    with pytest.raises(ConfigError, match="out of range") as err:
        with_overrides(Case(), {key: value})
    assert key in str(err.value)


@pytest.mark.parametrize("key", ["water_depth", "riser.outer_diameter", "contact.friction",
                                 "environment.wave.height", "time.tolerance"])
@pytest.mark.parametrize("value", [math.nan, "nan", "NaN"])
def test_nan_is_rejected(key, value):
    with pytest.raises(ConfigError, match="NaN") as err:
        with_overrides(Case(), {key: value})
    assert key in str(err.value)


@pytest.mark.parametrize("key, value, what", [
    ("mesh.elements", math.nan, "integer"),
    ("mesh.elements", 2.5, "integer"),
    ("time.max_iterations", "many", "integer"),
    ("water_depth", "deep", "number"),
    ("water_depth", True, "number"),
    ("drillstring.enabled", "yes", "true or false"),
    ("drillstring.enabled", 1, "true or false"),
    ("environment.current.profile", [[0.0, 1.0]], "3 finite numbers"),
    ("environment.current.profile", [[0.0, 1.0, math.nan]], "3 finite numbers"),
    ("environment.current.profile", 5, "rows of numbers"),
])
def test_wrong_types_name_the_key(key, value, what):
    with pytest.raises(ConfigError, match=what) as err:
        with_overrides(Case(), {key: value})
    assert key in str(err.value)


def test_wall_thickness_must_be_less_than_half_the_diameter():
    with pytest.raises(ConfigError) as err:
        with_overrides(Case(), {"riser.wall_thickness": 0.2667})  # = OD / 2
    assert "riser.wall_thickness" in str(err.value)
    assert "riser.outer_diameter" in str(err.value)


@pytest.mark.parametrize("ds_od", [0.4952, 0.50], ids=["gap-zero", "gap-negative"])
def test_annulus_gap_must_be_positive(ds_od):
    """Riser ID 0.4952 m: a drillstring of that OD (gap 0) or larger is rejected. The message
    names the gap and both diameters (not the dotted keys; see docs/validation.md)."""
    with pytest.raises(ConfigError, match="annulus gap") as err:
        with_overrides(Case(), {"drillstring.outer_diameter": ds_od,
                                "drillstring.wall_thickness": 0.01})
    assert "drillstring OD" in str(err.value) and "riser ID" in str(err.value)
    # the riser alone has no annulus: the same geometry is accepted without the drillstring
    with_overrides(Case(), {"drillstring.outer_diameter": ds_od,
                            "drillstring.wall_thickness": 0.01, "drillstring.enabled": False})


@pytest.mark.parametrize("overrides, key", [
    ({"time.window_periods": 200.0}, "time.window_periods"),
    ({"damping.frequency_low": 2.0}, "damping.frequency_low"),
    ({"riser.buoyancy_bottom": 100.0, "riser.buoyancy_top": 50.0}, "riser.buoyancy_bottom"),
])
def test_cross_field_checks_name_their_keys(overrides, key):
    with pytest.raises(ConfigError) as err:
        with_overrides(Case(), overrides)
    assert key in str(err.value)


def test_stack_heights_must_agree_when_the_drillstring_is_in():
    """One BOP stack: its LMRP and lower-BOP heights sum to the drillstring's stack height."""
    with pytest.raises(ConfigError) as err:
        with_overrides(Case(), {"stack.bop_height": 12.0})
    assert "stack.bop_height" in str(err.value)
    assert "drillstring.stack_height" in str(err.value)
    with_overrides(Case(), {"stack.bop_height": 12.0, "drillstring.stack_height": 17.0})
    with_overrides(Case(), {"stack.bop_height": 12.0, "drillstring.enabled": False})


def test_sections_must_be_mappings():
    data = case_to_dict(Case())
    data["riser"] = 5
    with pytest.raises(ConfigError, match="riser: expected a mapping"):
        case_from_dict(data)
    with pytest.raises(ConfigError, match="riser.outer_diameter"):
        with_overrides(Case(), {"riser.outer_diameter.inner": 1.0})


def test_round_trip_and_every_field_documented():
    """case_to_dict / case_from_dict round-trip; every numeric field has unit and range."""
    case = with_overrides(Case(), {"environment.current.profile": [[0, 1, 0], [500, 0.2, 0.1]]})
    assert case_from_dict(case_to_dict(case)) == case
    rows = field_info()
    assert len(rows) > 50
    for key, unit, rng, doc in rows:
        assert unit and rng and doc, key
