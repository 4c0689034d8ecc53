"""Fatigue: S-N table consistency, rainflow counting (ASTM E1049), Miner's sum, thickness
effect, block-wise counting and hot-spot stresses."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drillriser_ros.assessments.fatigue import (
    DamageCounter,
    hot_spots,
    rainflow,
    rainflow_kernel,
    turning_points,
)
from drillriser_ros.assessments.sn_curves import (
    CURVE_NAMES,
    KNEE_CYCLES,
    REFERENCE_THICKNESS,
    all_curves,
    sn_curve,
)
from drillriser_ros.case import Case
from drillriser_ros.engine import Twin


def test_table_has_the_issue_curves_in_both_environments() -> None:
    for name in ("B1", "C", "D", "E", "F", "F1"):
        assert name in CURVE_NAMES
    assert len(all_curves()) == 2 * len(CURVE_NAMES)


@pytest.mark.parametrize("curve", all_curves(), ids=lambda c: c.label)
def test_knee_stress_agrees_from_both_slopes(curve) -> None:
    # the table's log a values have three decimals: 0.001 / m in log10 stress, < 0.1 %
    assert curve.knee_stress == pytest.approx(curve.knee_stress_second_slope, rel=1e-3)
    # the knee is at 1e7 cycles in air, 1e6 in seawater with cathodic protection
    assert curve.cycles(curve.knee_stress * 1.0000001)[()] == pytest.approx(
        KNEE_CYCLES[curve.environment], rel=1e-5)


def test_published_fatigue_limits_in_air() -> None:
    # DNV-RP-C203 quotes the stress range at 1e7 cycles in air: D 52.63 MPa, F1 36.84 MPa
    assert sn_curve("D", "air").knee_stress / 1e6 == pytest.approx(52.63, abs=0.02)
    assert sn_curve("F1", "air").knee_stress / 1e6 == pytest.approx(36.84, abs=0.01)


def test_astm_e1049_rainflow_example() -> None:
    # ASTM E1049-85 (2017) Fig. 6 / Table 4: rainflow counts of -2 1 -3 5 -1 3 -4 4 -2
    ranges, counts = rainflow(np.array([-2.0, 1, -3, 5, -1, 3, -4, 4, -2]))
    got: dict[float, float] = {}
    for r, c in zip(ranges, counts, strict=True):
        got[float(r)] = got.get(float(r), 0.0) + float(c)
    assert got == {3.0: 0.5, 4.0: 1.5, 6.0: 0.5, 8.0: 1.0, 9.0: 0.5}


def test_turning_points_drop_plateaus_and_monotone_samples() -> None:
    y = np.array([0.0, 1, 2, 2, 3, 1, 1, 0, 4, 4])
    assert turning_points(y).tolist() == [0.0, 3.0, 0.0, 4.0]


def cosine_cycles(amplitude: float, cycles: int, per_cycle: int = 40) -> np.ndarray:
    """-a cos(2 pi t / T) over ``cycles`` periods, valley to valley: exactly ``cycles``
    cycles of range 2a."""
    t = np.arange(cycles * per_cycle + 1) / per_cycle
    return -amplitude * np.cos(2 * math.pi * t)


@pytest.mark.parametrize("env", ["air", "seawater_cp"])
@pytest.mark.parametrize("slope", ["first", "second"])
def test_constant_amplitude_damage_is_n_over_n_allowable(env: str, slope: str) -> None:
    curve = sn_curve("F1", env)
    s_range = curve.knee_stress * (2.0 if slope == "first" else 0.5)
    n = 37
    ranges, counts = rainflow(cosine_cycles(s_range / 2, n))
    assert counts.sum() == n
    np.testing.assert_allclose(ranges, s_range, rtol=1e-14)
    d = curve.damage(ranges, counts)
    m, log_a = (curve.m1, curve.log_a1) if slope == "first" else (curve.m2, curve.log_a2)
    n_allow = 10 ** (log_a - m * math.log10(s_range / 1e6))  # closed form of the curve
    assert d == pytest.approx(n / n_allow, rel=1e-12)  # round-off of the log/pow chain


def test_thickness_effect() -> None:
    c = sn_curve("F1", "seawater_cp")  # k = 0.25
    s = np.array([2.0, 0.3]) * c.knee_stress
    thin = c.cycles(s, 0.020)
    np.testing.assert_array_equal(thin, c.cycles(s, REFERENCE_THICKNESS))  # none below t_ref
    thick = c.cycles(s, 0.050)
    np.testing.assert_allclose(thick, c.cycles(s * 2.0**0.25), rtol=1e-14)
    # damage grows by (t / t_ref)^(k m): m = 3 above the knee, 5 below it
    np.testing.assert_allclose(thin / thick, [2.0 ** (0.25 * 3), 2.0 ** (0.25 * 5)],
                               rtol=1e-12)
    assert sn_curve("B1", "air").thickness_factor(0.1) == 1.0  # k = 0 for B1


@pytest.fixture(scope="module")
def small() -> tuple[Case, Twin]:
    case = Case(water_depth=300.0)
    return case, Twin(case, start_static=True)


def test_block_counting_equals_whole_history(small) -> None:
    case, twin = small
    spots = hot_spots(case, twin.structure)
    rng = np.random.default_rng(7)
    steps = 1200
    cols = [0, 5, spots.count - 1]
    data = np.zeros((steps, spots.count))
    walk = np.cumsum(rng.normal(size=(steps, 3)), axis=0) * 2e6
    data[:, cols] = walk + 3e7 * np.sin(np.arange(steps) / 7.0)[:, None]
    counter = DamageCounter(spots)
    for a in range(0, steps, 97):  # blocks of an odd length, cut anywhere
        counter.add_block(data[a:a + 97], 9.7)
    total = counter.total_damage()
    for i in cols:
        curve = spots.curves[str(spots.pipe[i])]
        r, c = rainflow(data[:, i])
        assert total[i] == pytest.approx(curve.damage(r, c, spots.thickness[str(spots.pipe[i])]),
                                         rel=1e-12)
    assert counter.duration == pytest.approx(9.7 * math.ceil(steps / 97))
    assert max(r.size for r in counter.residue) < 100  # bounded memory


def test_hot_spot_stress_formula(small) -> None:
    case, twin = small
    twin.set_inputs(vessel_offset=(6.0, -4.0))
    twin.step()
    snap = twin.snapshot()
    spots = hot_spots(case, twin.structure)
    s = spots.snapshot_stresses(snap)
    sec = twin.structure.riser
    p = spots.points
    k = 12  # the 13th riser level of the hot-spot table, node level `node` of the structure
    node = int(spots.node[k * p])
    i90 = k * p + p // 4  # the point at 90 degrees (+y)
    expected = case.fatigue.riser_scf * (snap.riser.wall_tension[node] / sec.area
                                         - sec.outer_diameter / 2 / sec.second_moment
                                         * snap.riser.moment[node, 1])
    assert s[i90] == pytest.approx(expected, rel=1e-12)
    # worst point of 8 sees at least cos(22.5 deg) of the full bending stress
    lvl = s[k * p:(k + 1) * p] / case.fatigue.riser_scf - snap.riser.wall_tension[node] \
        / sec.area
    full = snap.riser.moment_magnitude[node] * sec.outer_diameter / 2 / sec.second_moment
    assert math.cos(math.pi / 8) * full - 1e-6 <= np.abs(lvl).max() <= full + 1e-6
    # wellhead and drillstring hot spots exist with their own curves
    assert set(spots.pipe) == {"riser", "wellhead", "drillstring"}
    assert spots.curves["wellhead"].name == case.fatigue.wellhead_curve
    ds_z = spots.z[spots.pipe == "drillstring"]
    # the drillstring through both flex joints, its paths below and above them included
    z_all = twin.structure.z
    assert ds_z.min() == z_all.min() < 0.0 and ds_z.max() == z_all.max() > case.water_depth
    riser_z = spots.z[spots.pipe == "riser"]
    assert riser_z.min() == 0.0 and riser_z.max() == case.water_depth
    assert np.all((ds_z <= case.fatigue.drillstring_region)
                  | (ds_z >= case.water_depth - case.fatigue.drillstring_region))


def test_residue_cap_keeps_memory_bounded_and_the_damage(small) -> None:
    # a growing oscillation closes no cycle: without the cap the residue would hold it all
    from drillriser_ros.assessments.fatigue import MAX_RESIDUE

    case, twin = small
    spots = hot_spots(case, twin.structure)
    k = np.arange(3 * MAX_RESIDUE)
    y = (-1.0) ** k * (1e6 + 1e4 * k)
    data = np.zeros((y.size, spots.count))
    data[:, 0] = y
    counter = DamageCounter(spots)
    for a in range(0, y.size, 100):
        counter.add_block(data[a:a + 100], 10.0)
    assert counter.residue[0].size <= MAX_RESIDUE
    curve = spots.curves["riser"]
    r, c = rainflow(y)
    assert np.all(c == 0.5)  # only half cycles, as expected
    assert counter.total_damage()[0] == pytest.approx(
        curve.damage(r, c, spots.thickness["riser"]), rel=1e-12)


def test_compiled_rainflow_equals_fatpack_series_by_series() -> None:
    """The compiled four-point kernel (what the block counter runs) against
    fatpack.find_rainflow_cycles on the same turning points: identical closed ranges and
    residue, bit for bit, for 400 series in one call, half of them integer-valued so that ties
    of ranges and repeated values occur."""
    import fatpack

    rng = np.random.default_rng(12)
    series = [rng.integers(-5, 6, size=rng.integers(1, 80)).astype(float) if k % 2
              else rng.normal(size=rng.integers(1, 80)) for k in range(400)]
    offsets = np.concatenate([[0], np.cumsum([y.size for y in series])]).astype(np.int64)
    values = np.concatenate(series)
    r, s = np.empty(values.size), np.empty(values.size)
    r_off, s_off = np.empty(len(series) + 1, np.int64), np.empty(len(series) + 1, np.int64)
    rainflow_kernel(values, offsets, r, r_off, s, s_off, np.empty(values.size))
    for i, y in enumerate(series):
        rev = turning_points(y)
        want_r, want_s = np.zeros(0), rev
        if rev.size >= 4:
            cyc, want_s = fatpack.find_rainflow_cycles(rev)
            want_r = np.abs(cyc[:, 1] - cyc[:, 0]) if cyc.size else np.zeros(0)
        np.testing.assert_array_equal(r[r_off[i]:r_off[i + 1]], want_r)
        np.testing.assert_array_equal(s[s_off[i]:s_off[i + 1]], want_s)


def test_vectorised_block_count_equals_counting_series_by_series(small) -> None:
    """count_block places and counts every hot spot's series with index arrays; the damage,
    residues and cycles are those of counting each series on its own with the same kernel
    and summing with :meth:`HotSpots.damage` (bit for bit: same elements, same order)."""
    case, twin = small
    spots = hot_spots(case, twin.structure)
    rng = np.random.default_rng(11)
    counter = DamageCounter(spots)
    for _ in range(3):  # residues carried from block to block
        block = np.cumsum(rng.normal(size=(60, spots.count)), axis=0) * 1e6
        block[:, 1] = 5e6  # a constant series: no turning points
        damage, residue, cycles = counter.count_block(block)
        ranges, counts, res_ref = [], [], []
        for i in range(spots.count):
            series = np.concatenate([counter.residue[i], block[:, i]])
            n = series.size
            r, r_off = np.empty(n), np.zeros(2, np.int64)
            res, res_off = np.empty(n), np.zeros(2, np.int64)
            rainflow_kernel(series, np.array([0, n], np.int64), r, r_off, res, res_off,
                            np.empty(n))
            ranges.append(r[:r_off[1]])
            counts.append(np.ones(r_off[1]))
            res_ref.append(res[:res_off[1]])
        assert np.array_equal(damage, spots.damage(ranges, counts))
        assert all(np.array_equal(a, b) for a, b in zip(residue, res_ref, strict=True))
        assert cycles == sum(c.size for c in counts)
        counter.commit((damage, residue, cycles), 6.0)


def test_hot_spot_stresses_equal_the_numpy_broadcast_to_the_bit() -> None:
    """HotSpots.stresses (compiled, section_stresses) gives the numbers of the numpy
    broadcast it replaced, scf (axial - r/I (M_x cos phi + M_y sin phi)) per level and point,
    exactly: riser levels, the wellhead, the drillstring levels, for one step and a block."""
    from drillriser_ros.assessments.fatigue import hot_spots
    from drillriser_ros.case import with_overrides

    case = with_overrides(Case(), {"water_depth": 500.0, "mesh.element_length": 25.0})
    twin = Twin(case)
    spots = hot_spots(case, twin.structure)
    rng = np.random.default_rng(5)
    comp = spots.components(twin.snapshot())
    block = comp[None, :] * (1.0 + 0.3 * rng.normal(size=(7, comp.size)))
    n = spots.group("riser").size // spots.points
    m = spots.ds_nodes.size
    assert m > 0
    phi = np.arange(spots.points) * 2 * math.pi / spots.points
    cos, sin = np.cos(phi), np.sin(phi)

    def section(ax, mx, my, section_, scf):
        r = section_.outer_diameter / 2 / section_.second_moment
        return scf * (ax[:, :, None] - r * (mx[:, :, None] * cos + my[:, :, None] * sin))

    c = block
    o = 3 * n + 2
    want = np.concatenate([
        section(c[:, :n], c[:, n:2 * n], c[:, 2 * n:3 * n], spots.riser,
                spots.scf["riser"]).reshape(7, -1),
        section(c[:, :1], c[:, 3 * n:3 * n + 1], c[:, 3 * n + 1:3 * n + 2], spots.riser,
                spots.scf["wellhead"]).reshape(7, -1),
        section(c[:, o:o + m], c[:, o + m:o + 2 * m], c[:, o + 2 * m:o + 3 * m],
                spots.drillstring, spots.scf["drillstring"]).reshape(7, -1)], axis=1)
    assert want.shape == (7, spots.count)
    np.testing.assert_array_equal(spots.stresses(block), want)
    np.testing.assert_array_equal(spots.stresses(block[2]), want[2])
