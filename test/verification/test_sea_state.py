"""Sea-state kinematics against closed forms: Airy dispersion and decay, Eq. 1-2 current."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drillriser_ros.case import Case, with_overrides
from drillriser_ros.engine.current import friction_depth, law_profile, table_profile
from drillriser_ros.engine.environment import SeaField
from drillriser_ros.engine.waves import depth_attenuation, ramp, wave_number

pytestmark = pytest.mark.verification

G = 9.81  # m/s^2


@pytest.mark.parametrize("period, depth", [(9.0, 2000.0), (9.0, 200.0), (9.0, 20.0),
                                           (15.0, 50.0), (4.0, 1.0)])
def test_dispersion_relation_is_solved(period, depth):
    """omega^2 = g k tanh(k d) to 1e-13 relative (Newton to machine precision)."""
    k = wave_number(period, depth, G)
    omega = 2 * math.pi / period
    assert G * k * math.tanh(k * depth) == pytest.approx(omega**2, rel=1e-13)


def test_deep_and_shallow_water_limits():
    """Deep water: wavelength g T^2 / 2 pi = 126.47 m at 9 s (kd = 99, tanh = 1 to 1e-80).
    Shallow water (d = 1 m, T = 40 s, kd = 0.05): k = k0 (1 + (k0 d)^2 / 6 + O((kd)^4)) with
    k0 = omega / sqrt(g d), from tanh x = x - x^3/3; asserted to 1e-5 (the O((kd)^4) term is
    ~1e-6), while the plain k0 is 4.2e-4 off."""
    k = wave_number(9.0, 2000.0, G)
    assert 2 * math.pi / k == pytest.approx(G * 81 / (2 * math.pi), rel=1e-13)
    assert 2 * math.pi / k == pytest.approx(126.47, abs=0.005)
    omega = 2 * math.pi / 40.0
    k0 = omega / math.sqrt(G * 1.0)
    k = wave_number(40.0, 1.0, G)
    assert k == pytest.approx(k0 * (1 + k0**2 / 6), rel=1e-5)
    assert k / k0 - 1 == pytest.approx(4.2e-4, rel=0.01)


def test_depth_attenuation_is_cosh_over_sinh():
    """cosh(kz)/sinh(kd) from the overflow-safe form, vs direct evaluation where it does not
    overflow (kd = 2.5): 1e-13; and e^{k (z - d)} in deep water (kd = 99): 1e-13."""
    k, d = 0.05, 50.0
    z = np.linspace(0, d, 11)
    np.testing.assert_allclose(depth_attenuation(k, z, d), np.cosh(k * z) / np.sinh(k * d),
                               rtol=1e-13)
    k = wave_number(9.0, 2000.0, G)
    z = np.linspace(1800.0, 2000.0, 21)
    np.testing.assert_allclose(depth_attenuation(k, z, 2000.0), np.exp(k * (z - 2000.0)),
                               rtol=1e-13)


def test_surface_orbital_velocity_amplitude():
    """Deep water: the surface velocity amplitude is omega H / 2 = pi H / T (Eq. 3 with H the
    height): 1.0472 m/s for 3 m / 9 s, at phase 0; acceleration amplitude omega^2 H / 2 at
    phase pi/2 with the sign of -sin. No current, so the flow is the wave alone (1e-12)."""
    case = with_overrides(Case(), {"environment.current.surface_speed": 0.0,
                                   "environment.wind.speed": 0.0,
                                   "environment.wave.direction": 30.0})
    z = np.array([0.0, 1000.0, 2000.0])
    sea = SeaField(case, z)
    omega = 2 * math.pi / 9.0
    vel, _ = sea.flow(0.0, 1.0)
    direction = np.array([math.cos(math.radians(30)), math.sin(math.radians(30))])
    np.testing.assert_allclose(vel[-1], math.pi * 3.0 / 9.0 * direction, rtol=1e-12)
    assert np.abs(vel[0]).max() < 1e-12  # 2000 m down: e^{-99}
    _, acc = sea.flow(math.pi / 2, 1.0)
    np.testing.assert_allclose(acc[-1], -(omega**2) * 1.5 * direction, rtol=1e-12)


def test_current_law_eq1_eq2():
    """Eq. 2: H_c = 7.6 U_w / sqrt(sin phi) (65.0 m for 5 m/s at 20 deg). Eq. 1: at the surface
    v_t + K_w U_w = 1.2 + 0.15 = 1.35 m/s (the paper's value), 0 at the mudline, the
    1/7 power law below the friction depth, the wind part decaying linearly to 0 at H_c."""
    h_c = friction_depth(5.0, 20.0)
    assert h_c == pytest.approx(7.6 * 5.0 / math.sqrt(math.sin(math.radians(20.0))),
                                rel=1e-15)
    assert h_c == pytest.approx(64.98, abs=0.01)
    depth = 2000.0
    z = np.array([0.0, 500.0, depth - h_c, depth - h_c / 2, depth])
    u = law_profile(z, depth, (1.2, 0.0), (0.0, 5.0), 0.03, 20.0)
    power = 1.2 * (z / depth) ** (1 / 7)
    np.testing.assert_allclose(u[:, 0], power, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(u[:, 1], [0, 0, 0, 0.075, 0.15], rtol=1e-12, atol=1e-15)
    assert math.hypot(1.2, 0.15) < 1.35  # here the wind is across the current
    u_aligned = law_profile(np.array([depth]), depth, (1.2, 0.0), (5.0, 0.0), 0.03, 20.0)
    assert u_aligned[0, 0] == pytest.approx(1.35, rel=1e-14)


def test_current_table_interpolates_and_holds_ends():
    """Rows (depth below surface, east, north): linear in depth, constant beyond the rows."""
    table = np.array([[0.0, 1.0, 0.0], [100.0, 0.5, 0.2], [300.0, 0.0, 0.0]])
    z = 500.0 - np.array([0.0, 50.0, 200.0, 300.0, 450.0])  # heights above the mudline
    u = table_profile(z, 500.0, table)
    np.testing.assert_allclose(u, [[1.0, 0.0], [0.75, 0.1], [0.25, 0.1], [0.0, 0.0],
                                   [0.0, 0.0]], rtol=1e-15, atol=1e-15)


def test_wave_ramp_is_a_smooth_cosine():
    """0 at t = 0, 1 from the ramp duration on, 1/2 at half-time, zero slope at both ends."""
    assert ramp(0.0, 27.0) == 0.0 and ramp(27.0, 27.0) == 1.0 and ramp(40.0, 27.0) == 1.0
    assert ramp(13.5, 27.0) == pytest.approx(0.5, abs=1e-15)
    eps = 1e-6
    assert ramp(eps, 27.0) < 1e-10 and 1 - ramp(27.0 - eps, 27.0) < 1e-10
    assert ramp(5.0, 0.0) == 1.0
