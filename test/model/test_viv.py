"""VIV screening: lock-in of the mode nearest St U / D, no lock-in in a weak current, and
power-in lengths of a sheared current against the hand computation."""

from __future__ import annotations

import numpy as np
import pytest

from drillriser_ros.assessments.viv import (
    band_length,
    hydrodynamic_diameter,
    screen,
    screening_modes,
)
from drillriser_ros.case import case_from_dict
from drillriser_ros.engine import Twin

DEPTH = 300.0


def make_case(rows: list[list[float]]):
    # bare joints (no buoyancy modules): one shedding diameter along the riser
    return case_from_dict({"water_depth": DEPTH, "drillstring": {"enabled": False},
                           "riser": {"buoyancy_factor": 0.0},
                           "environment": {"wind": {"speed": 0.0},
                                           "current": {"profile": rows}},
                           "viv": {"min_power_in_fraction": 0.1}})


def run(rows: list[list[float]]):
    case = make_case(rows)
    twin = Twin(case, start_static=True)
    modes = screening_modes(case, twin)
    return case, modes, screen(case, modes, twin.sea.current)


def test_uniform_current_excites_the_mode_nearest_st_u_over_d() -> None:
    u = 0.8
    case, modes, s = run([[0.0, u, 0.0], [DEPTH, u, 0.0]])
    d = case.riser.outer_diameter
    fs = case.viv.strouhal * u / d
    np.testing.assert_allclose(s.shedding_frequency, fs, rtol=1e-12)
    assert modes.frequency[-1] >= (1 + case.viv.lock_in_band) * fs  # enough modes computed
    best = s.excited_order[0]
    nearest = int(np.argmin(np.abs(s.frequency - fs)))
    assert best == nearest
    # a uniform current puts the whole riser in the band of every mode within +-20 %
    inside = np.abs(fs / s.frequency - 1) <= case.viv.lock_in_band
    np.testing.assert_array_equal(s.excited, inside)
    np.testing.assert_allclose(s.power_in_fraction[inside], 1.0, rtol=1e-12)
    assert s.power_in_speed[best] == pytest.approx(u)
    assert s.reduced_velocity_max[best] == pytest.approx(u / (s.frequency[best] * d))
    assert s.amplitude[best] == pytest.approx(case.viv.amplitude_ratio * d)
    assert s.time_share[s.excited].sum() == pytest.approx(1.0)
    assert s.max_damage_rate > 0


def test_current_too_weak_for_the_first_mode_excites_nothing() -> None:
    case = make_case([[0.0, 1.0, 0.0], [DEPTH, 1.0, 0.0]])
    twin = Twin(case, start_static=True)
    modes = screening_modes(case, twin)
    f1 = float(modes.frequency[0])
    d = case.riser.outer_diameter
    u = 0.5 * (1 - case.viv.lock_in_band) * f1 * d / case.viv.strouhal  # f_s = 0.4 f_1
    rows = [[0.0, u, 0.0], [DEPTH, u, 0.0]]
    weak = make_case(rows)
    twin = Twin(weak, start_static=True)
    s = screen(weak, modes, twin.sea.current)
    assert not s.excited.any()
    assert np.all(s.power_in_length == 0.0)
    assert s.max_damage_rate == 0.0


def test_sheared_current_power_in_lengths_match_hand_computation() -> None:
    # linear shear: U = U0 at the surface to 0 at the mudline, so f_s(z) = St U0 z / (L D)
    u0 = 1.2
    case, modes, s = run([[0.0, u0, 0.0], [DEPTH, 0.0, 0.0]])
    d = case.riser.outer_diameter
    st, b = case.viv.strouhal, case.viv.lock_in_band
    for j, f in enumerate(s.frequency):
        lo = (1 - b) * f * DEPTH * d / (st * u0)   # height where f_s = (1 - b) f_n
        hi = (1 + b) * f * DEPTH * d / (st * u0)
        hand = max(0.0, min(DEPTH, hi) - max(0.0, lo))
        assert s.power_in_length[j] == pytest.approx(hand, rel=1e-9, abs=1e-9)
    assert s.excited.any() and (~s.excited).any()


def test_band_length_of_linear_pieces() -> None:
    h = np.array([10.0, 10.0, 10.0])
    got = band_length(np.array([0.0, 1.0, 2.0]), np.array([1.0, 2.0, 2.0]), h, 0.5, 1.5)
    np.testing.assert_allclose(got, [5.0, 5.0, 0.0])
    assert band_length(np.array([1.0]), np.array([1.0]), np.array([4.0]), 0.5, 1.5)[0] == 4.0


def test_diameter_is_the_hydrodynamic_one() -> None:
    case = case_from_dict({"riser": {"hydrodynamic_diameter": 1.3, "buoyancy_factor": 0.0}})
    np.testing.assert_array_equal(hydrodynamic_diameter(case, np.array([0.0, 5.0])), 1.3)


def test_buoyed_joints_shed_at_the_module_diameter() -> None:
    """Modules from 100 m to 1800 m: the module diameter there (from the uplift,
    sections.buoyancy_module), the bare one below and above."""
    from drillriser_ros.engine.sections import buoyancy_module

    case = case_from_dict({"riser": {"buoyancy_bottom": 100.0, "buoyancy_top": 1800.0}})
    d = hydrodynamic_diameter(case, np.array([50.0, 100.0, 900.0, 1800.0, 1900.0]))
    module = buoyancy_module(case)
    assert d[0] == d[4] == case.riser.outer_diameter
    assert d[1] == d[2] == d[3] > case.riser.outer_diameter
    assert d[2] == pytest.approx(module[1], rel=1e-12)  # the module's outer diameter


def test_screening_damage_rate_of_a_pinned_beam_mode_matches_the_closed_form() -> None:
    """Weightless pinned-pinned riser (no tension, no flex joints): mode n is sin(n pi z / L),
    so the screening amplitude A gives the stress range 2 SCF E (D/2) A (n pi / L)^2 at the
    antinodes, counted f_n times a second. A uniform current tuned to mode 3 excites it
    alone (f_2 / f_3 = 0.44, f_4 / f_3 = 1.78 lie outside the +-20 % band)."""
    import math

    from drillriser_ros.assessments.fatigue import SECONDS_PER_YEAR
    from drillriser_ros.assessments.sn_curves import sn_curve

    span, n = 300.0, 3
    base = {"water_depth": span, "gravity": 0.0, "drillstring": {"enabled": False},
            "riser": {"upper_joint_stiffness": 0.0, "lower_joint_stiffness": 0.0,
                      "buoyancy_factor": 0.0},  # bare joints: one diameter, one mass
            "mesh": {"elements": 60, "joint_element_fraction": 1.0},  # uniform mesh
            "environment": {"wind": {"speed": 0.0}}}
    probe = case_from_dict({**base, "environment": {"wind": {"speed": 0.0}, "current": {
        "profile": [[0.0, 0.1, 0.0], [span, 0.1, 0.0]]}}})
    twin = Twin(probe, start_static=True)
    modes = screening_modes(probe, twin)
    d = probe.riser.outer_diameter
    s0 = screen(probe, modes, twin.sea.current)
    f3 = float(s0.frequency[n - 1])  # the cross-flow modes are 1, 2, 3, ... in order
    u = f3 * d / probe.viv.strouhal
    case = case_from_dict({**base, "environment": {"wind": {"speed": 0.0}, "current": {
        "profile": [[0.0, u, 0.0], [span, u, 0.0]]}}})
    twin = Twin(case, start_static=True)
    s = screen(case, modes, twin.sea.current)
    assert s.excited.sum() == 1 and s.excited[n - 1]
    # the closed-form frequency of a pinned-pinned beam: (n pi / L)^2 sqrt(EI / m) / 2 pi
    sec = twin.structure.riser
    f_closed = (n * math.pi / span) ** 2 * math.sqrt(sec.bending_stiffness
                                                     / sec.mass_per_length) / (2 * math.pi)
    assert f3 == pytest.approx(f_closed, rel=2e-3)  # 20 cubic elements per half wave
    amp = case.viv.amplitude_ratio * d
    dsigma = 2 * case.fatigue.riser_scf * case.riser.youngs_modulus * d / 2 * amp \
        * (n * math.pi / span) ** 2
    curve = sn_curve(case.fatigue.riser_curve, case.fatigue.riser_environment)
    closed = f3 * SECONDS_PER_YEAR / float(curve.cycles(dsigma, case.riser.wall_thickness))
    # second differences on 5 m elements: |phi''| low by (k h)^2 / 12 = 0.2 %, damage by
    # m times that (m = 3 or 5): 1 %
    assert s.max_damage_rate == pytest.approx(closed, rel=0.015)


def test_screening_damage_rate_of_one_mode_by_hand() -> None:
    """The best-ranked mode of a riser with flex joints in a uniform 0.8 m/s current, by hand:
    amplitude A = (A/D) D, curvature kappa = max |phi''| of the unit-maximum cross-flow shape
    on the pipe between the flex joints (central second differences), stress range
    d_sigma = SCF E (D/2) kappa 2A, cycles per year n = f_n 365.25 x 86400 s, and
    D = n / N with N from DNV-RP-C203 F1 in seawater with cathodic protection:
    log N = 11.299 - 3 log d_sigma [MPa] up to N = 1e6, log N = 14.832 - 5 log d_sigma
    beyond (no thickness correction: the wall is thinner than 25 mm)."""
    import math

    u = 0.8
    case, modes, s = run([[0.0, u, 0.0], [DEPTH, u, 0.0]])
    assert (case.fatigue.riser_curve, case.fatigue.riser_environment) == ("F1", "seawater_cp")
    assert case.riser.wall_thickness <= 0.025
    j = int(s.excited_order[0])
    f = float(s.frequency[j])
    d = case.riser.outer_diameter  # bare joints
    a = case.viv.amplitude_ratio * d
    # the current flows east: cross-flow is north (y)
    phi = modes.riser_shape[s.mode_index[j]][:, 1]
    phi = phi / np.abs(phi).max()
    z = modes.z
    kappa = 0.0
    for i in range(1, z.size - 1):
        if not 0.0 < z[i] < DEPTH:  # the flex joints' kinks and the stack are no pipe bending
            continue
        second = 2 * ((phi[i + 1] - phi[i]) / (z[i + 1] - z[i])
                      - (phi[i] - phi[i - 1]) / (z[i] - z[i - 1])) / (z[i + 1] - z[i - 1])
        kappa = max(kappa, abs(second))
    dsigma = case.fatigue.riser_scf * case.riser.youngs_modulus * (d / 2) * kappa * 2 * a
    mpa = dsigma / 1e6
    n_cycles = 10 ** (11.299 - 3 * math.log10(mpa))
    if n_cycles > 1e6:
        n_cycles = 10 ** (14.832 - 5 * math.log10(mpa))
    per_year = f * 365.25 * 86400 / n_cycles
    # the same formulas in another order: round-off only (the table's knee is exact to 0.03 %,
    # so a stress range at the knee could pick the other slope; it is not near it here)
    assert s.mode_damage_rate[j] == pytest.approx(per_year, rel=1e-9)
    assert s.within_method and s.caveat() == ""
    # the flex-joint nodes take the pipe's curvature next to them, no kink
    ends = (z <= 0.0) | (z >= DEPTH)
    assert s.damage_rate[ends].max() <= s.damage_rate[~ends].max() * (1 + 1e-12)


def test_outside_the_screening_method_is_said_not_given_a_rate() -> None:
    from drillriser_ros.assessments.viv import (
        MIN_SCREENING_LIFE_YEARS,
        OUTSIDE_METHOD,
        outside_reason,
    )
    from drillriser_ros.case.checks import with_overrides
    from drillriser_ros.monitors.fatigue import VivMonitor

    day = 1.0 / MIN_SCREENING_LIFE_YEARS  # damage rate of a one-day life [1/year]
    vr = np.array([4.5, 5.0, 6.0])
    assert outside_reason(0.5, vr, 0.9 * day) == ""
    assert outside_reason(0.5, vr, 1.1 * day).startswith("life 22 h at A/D 0.5")
    assert "A/D 1.5 above 1" in outside_reason(1.5, vr, 1.0)
    assert "reduced velocity 3.5-6 outside the lock-in range 4-8" in outside_reason(
        0.5, np.array([3.5, 6.0]), 1.0)
    # A/D 1.5 on the 300 m riser: every excited mode is outside, no rate anywhere
    u = 0.8
    case = with_overrides(make_case([[0.0, u, 0.0], [DEPTH, u, 0.0]]),
                          {"viv.amplitude_ratio": 1.5})
    mon = VivMonitor(case, background=False)
    twin = Twin(case, start_static=True)
    level, message, kv = mon.status(twin.sea.current)
    s = mon.screening
    assert s is not None and s.excited.any() and not s.within_method
    assert s.outside_modes.size == s.excited.sum()
    values = dict(kv)
    assert values["damage_rate_per_year"] == "n/a"
    assert values["screening_caveat"].startswith(OUTSIDE_METHOD)
    assert f"damage rate {OUTSIDE_METHOD}" in message
    assert np.all(np.isnan(mon.damage_rate()))


def test_the_monitor_screens_again_only_for_a_current_change_it_can_tell() -> None:
    """A change below VIV_RESCREEN_CHANGE at every node keeps the screening (same object);
    one above it at any node screens again."""
    from drillriser_ros.monitors.fatigue import VIV_RESCREEN_CHANGE, VivMonitor

    case = make_case([[0.0, 0.8, 0.0], [DEPTH, 0.8, 0.0]])
    mon = VivMonitor(case, background=False)
    cur = np.asarray(Twin(case, start_static=True).sea.current, float)
    first = mon.update(cur)
    assert first is not None
    assert mon.update(cur + 0.5 * VIV_RESCREEN_CHANGE) is first
    moved = cur.copy()
    moved[len(moved) // 2, 0] += 2 * VIV_RESCREEN_CHANGE
    second = mon.update(moved)
    assert second is not None and second is not first
    # the reference is the current last screened, so slow creep is screened too
    assert mon.update(moved + 0.6 * VIV_RESCREEN_CHANGE) is second
    assert mon.update(moved + 1.2 * VIV_RESCREEN_CHANGE) is not second
