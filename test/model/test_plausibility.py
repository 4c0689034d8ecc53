"""Physical plausibility and size bounds (engine/plausibility.py, case/checks.py), checked
against closed forms and independent computations, and refused offline with the dotted key."""

from __future__ import annotations

import math

import pytest
from scipy.optimize import brentq

from drillriser_ros.case import checks as pl
from drillriser_ros.case.checks import case_from_dict, with_overrides
from drillriser_ros.case.schema import Case, ConfigError
from drillriser_ros.engine import plausibility as phys
from drillriser_ros.engine.tension import riser_tension


def test_deep_water_breaking_height_is_one_seventh_of_g_t2_over_2pi():
    # deep water: L = g T^2 / (2 pi) = 126.47 m at 9 s (REFERENCE.md: 126.5 m); tanh(kd) = 1
    # to 1e-15 at d = 2000 m, so the finite-depth L equals it to 1e-9 relative.
    L = 9.81 * 81.0 / (2 * math.pi)
    assert phys.wavelength(9.0, 2000.0, 9.81) == pytest.approx(L, rel=1e-9)
    assert phys.wave_problem(L / 7 * (1 - 1e-9), 9.0, 2000.0, 9.81) is None
    assert "breaking" in phys.wave_problem(L / 7 * (1 + 1e-6), 9.0, 2000.0, 9.81)


def test_finite_depth_wavelength_against_an_independent_root_find():
    # 15 s in 50 m of water: shallow enough for tanh(kd) to matter (kd ~ 0.8). The reference
    # root comes from scipy's brentq on the dispersion relation (not engine/waves.py's Newton);
    # both converge to machine precision, so 1e-10 relative.
    g, T, d = 9.81, 15.0, 50.0
    w = 2 * math.pi / T
    k = brentq(lambda k: g * k * math.tanh(k * d) - w * w, 1e-6, 10.0, xtol=1e-15)
    assert phys.wavelength(T, d, g) == pytest.approx(2 * math.pi / k, rel=1e-10)
    h_max = phys.BREAKING_STEEPNESS * 2 * math.pi / k
    assert h_max < phys.BREAKING_STEEPNESS * g * T**2 / (2 * math.pi)  # shorter than deep water
    assert phys.wave_problem(0.999 * h_max, T, d, g) is None
    assert phys.wave_problem(1.001 * h_max, T, d, g) is not None


def checked(data):
    """A case as the loader and every Twin take it: schema, case checks, physics."""
    case = case_from_dict(data)
    phys.check_physics(case)
    return case


def checked_overrides(case, overrides):
    out = with_overrides(case, overrides)
    phys.check_physics(out)
    return out


def test_physics_is_checked_by_the_loader_and_the_twin(tmp_path):
    """A wave past the breaking limit passes the schema, and is refused where a case enters
    the program: the case-file loader and the engine."""
    from drillriser_ros.engine.twin import Twin
    from drillriser_ros.io.case_file import load_case

    steep = {"environment.wave.height": 30.0, "environment.wave.period": 9.0}
    case = with_overrides(Case(), steep)  # the schema has nothing against it
    with pytest.raises(ConfigError, match="breaking limit"):
        Twin(case)
    with pytest.raises(ConfigError, match="breaking limit"):
        load_case(None, steep)


@pytest.mark.parametrize("h,t,words", [
    (30.0, 1e-6, "minimum wave period"),   # a 30 m wave with a microsecond period
    (3.0, 0.5, "minimum wave period"),
    (30.0, 9.0, "breaking limit"),         # 30 m > 126.5 m / 7 = 18.07 m
    (2.0, 1.0, "breaking limit"),          # L = 1.56 m at 1 s
])
def test_implausible_waves_refused_offline_with_the_key(h, t, words):
    with pytest.raises(ConfigError, match=words) as err:
        checked({"environment": {"wave": {"height": h, "period": t}}})
    assert "environment.wave." in str(err.value)


def test_paper_waves_and_no_gravity_are_plausible():
    for depth in (200.0, 1000.0, 2000.0):  # the paper's 3 m / 9 s wave at every depth
        checked({"water_depth": depth})
    checked({"gravity": 0.0, "environment": {"wave": {"height": 30.0}}})  # no waves


def test_riser_compression_at_the_wellhead_is_refused_offline():
    case = Case()
    # the wellhead tension is linear in the ratio, zero at ratio 1 for the uniformly buoyed
    # riser: T_e(0) = (ratio - 1) W_total (W_total from engine/tension.py)
    w_total = riser_tension(case).submerged_weight_total
    assert phys.riser_wellhead_tension(case, 0.5) == pytest.approx(-0.5 * w_total, rel=1e-12)
    for ratio in (1e-300, 0.5, 0.999):
        with pytest.raises(ConfigError, match="riser.top_tension_ratio") as err:
            checked_overrides(case, {"riser.top_tension_ratio": ratio})
        assert "compression at the wellhead" in str(err.value)
    checked_overrides(case, {"riser.top_tension_ratio": 1.0})  # exactly zero: not compression


def test_a_hook_that_pushes_is_refused():
    with pytest.raises(ConfigError, match="drillstring.top_tension_ratio"):
        checked({"drillstring": {"weight_on_bit": 3e6}})


def test_live_tension_setting_warns_instead():
    case = Case()
    level, msg, kv = phys.wellhead_tension_status(case, 1.2, 1.0, 0.0)
    assert level == 0 and "in tension" in msg
    level, msg, kv = phys.wellhead_tension_status(case, 0.8, 1.0, 0.0)
    assert level == 1 and "operating.riser_top_tension_ratio" in msg
    assert float(dict(kv)["riser_wellhead_tension_N"]) < 0


@pytest.mark.parametrize("overrides,words", [
    ({"mesh": {"element_length": 0.1}}, "mesh.element_length"),   # 20 001 levels
    ({"mesh": {"element_length": 0.011}}, "mesh.element_length"),
    ({"mesh": {"elements": 100000}}, "mesh.elements"),
    ({"time": {"step": 1e-9}}, "time.step"),
])
def test_sizes_beyond_the_machine_refused_before_allocation(overrides, words):
    with pytest.raises(ConfigError, match=words) as err:
        case_from_dict(overrides)
    assert len(str(err.value).splitlines()) == 1


def test_mesh_bound_is_exact():
    # 2000 m over 5000 elements is the largest mesh accepted; one more element is refused
    case_from_dict({"mesh": {"elements": pl.MAX_MESH_NODES - 1}})
    with pytest.raises(ConfigError):
        case_from_dict({"mesh": {"elements": pl.MAX_MESH_NODES}})
    assert pl.mesh_nodes(Case()) == 201  # 2000 m / 10 m + 1


def test_run_budget_refuses_before_allocating():
    from drillriser_ros.engine.analysis import simulate

    case = case_from_dict({"time": {"step": 0.001}})  # 900 000 steps, 180 000 analysed
    with pytest.raises(ConfigError, match="MiB"):
        simulate(case)
    need = pl.run_memory(201, 900_000, 180_000)
    assert need > pl.MAX_RUN_MEMORY
    with pytest.raises(ConfigError, match="steps"):
        pl.check_run_budget(case, pl.MAX_RUN_STEPS + 1, 10)
