"""The vessel offset follower: wave-frequency surge passes, jumps become bounded drives.

Criteria (engine issue): wave-frequency surge of a few metres at 5-20 s periods, sampled at
10 Hz as a DP feed would give it, reaches the riser top within 2 % in amplitude and 5 deg in
phase; a jump of the target moves the top at no more than ``vessel.max_speed`` and
``vessel.max_acceleration`` and stops on the new target.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from drillriser_ros.engine import Twin
from drillriser_ros.engine.vessel import EXTRAPOLATION_HORIZON, follow, new_sample, still_target
from drillriser_ros.io.case_file import load_case

V_MAX, A_MAX, A_WAVE = 2.5, 0.1, 2.0  # the config defaults [m/s], [m/s^2], [m/s^2]
#: Amplitude and phase criteria of the issue.
AMP_TOL, PHASE_TOL_DEG = 0.02, 5.0


def _fit(t: np.ndarray, x: np.ndarray, period: float) -> tuple[float, float]:
    """Amplitude [m] and phase [deg] of the fundamental of x(t) (least squares, with a mean)."""
    w = 2 * math.pi / period
    basis = np.column_stack([np.sin(w * t), np.cos(w * t), np.ones_like(t)])
    c = np.linalg.lstsq(basis, x, rcond=None)[0]
    return math.hypot(c[0], c[1]), math.degrees(math.atan2(c[1], c[0]))


def _drive(target_fn, duration: float, dt: float = 0.1, sample_every: int = 1):
    """Run the follower with samples of target_fn every ``sample_every`` steps of dt."""
    x, v = target_fn(0.0), (0.0, 0.0)
    target = still_target(x, 0.0)
    rows = []
    t = 0.0
    for k in range(int(round(duration / dt))):
        if k % sample_every == 0:
            target = new_sample(target, target_fn(t), t, V_MAX, A_WAVE)
        x, v, a = follow(x, v, target, t, dt, V_MAX, A_MAX, A_WAVE)
        t += dt
        rows.append((t, x[0], x[1], v[0], v[1], a[0], a[1]))
    return np.array(rows)


@pytest.mark.parametrize("amplitude, period, heading", [
    (1.5, 9.0, 0.0), (0.5, 5.0, 30.0), (3.0, 12.0, 90.0), (4.0, 20.0, -135.0)])
@pytest.mark.parametrize("dt, every", [(0.1, 1), (0.05, 2), (0.025, 4)],
                         ids=["dt=0.1", "dt=0.05", "dt=0.025"])
def test_wave_frequency_surge_reaches_the_riser_top(amplitude, period, heading, dt, every):
    """10 Hz samples of a(t) = A sin(w t) along a heading; measured after 3 periods."""
    c, s = math.cos(math.radians(heading)), math.sin(math.radians(heading))
    w = 2 * math.pi / period
    rows = _drive(lambda t: (amplitude * math.sin(w * t) * c, amplitude * math.sin(w * t) * s),
                  10 * period, dt, every)
    m = rows[:, 0] > 3 * period
    along = rows[m, 1] * c + rows[m, 2] * s
    amp, phase = _fit(rows[m, 0], along, period)
    assert abs(amp / amplitude - 1) <= AMP_TOL
    assert abs(phase) <= PHASE_TOL_DEG
    # and nothing leaks across the heading
    across = -rows[m, 1] * s + rows[m, 2] * c
    assert np.max(np.abs(across)) < 1e-9 * amplitude + 1e-12


def test_a_jump_becomes_a_bounded_drive_that_stops_on_the_target():
    """A 30 m x -30 m jump at t = 1 s: speed <= max_speed, acceleration <= max_acceleration,
    no overshoot beyond 1 cm, arrival within the time a bang-bang drive needs (+ 20 %)."""
    goal = np.array([30.0, -30.0])
    rows = _drive(lambda t: (0.0, 0.0) if t < 1.0 else tuple(goal), 120.0)
    speed = np.hypot(rows[:, 3], rows[:, 4])
    acc = np.hypot(rows[:, 5], rows[:, 6])
    assert speed.max() <= V_MAX * (1 + 1e-12)
    assert acc.max() <= A_MAX * (1 + 1e-12)
    pos = rows[:, 1:3]
    dist = np.hypot(*(pos - goal).T)
    along = pos @ goal / np.linalg.norm(goal)
    assert along.max() <= np.linalg.norm(goal) + 0.01
    # minimum-time drive of D = 42.4 m at a = 0.1 m/s^2 (never reaching 2.5 m/s): 2 sqrt(D/a)
    t_min = 1.0 + 2 * math.sqrt(np.linalg.norm(goal) / A_MAX)
    arrived = rows[np.argmax(dist < 0.01), 0]
    assert dist[-1] < 1e-3 and arrived <= 1.2 * t_min


def test_a_feasible_ramp_is_followed_after_the_start_transient():
    """A target ramped at 1 m/s (a drift-off) is tracked: after the bounded start the lag
    settles to zero and the speed equals the ramp's."""
    rows = _drive(lambda t: (min(1.0 * t, 150.0), 0.0), 120.0)
    late = (rows[:, 0] > 40) & (rows[:, 0] < 140)
    np.testing.assert_allclose(rows[late, 1], rows[late, 0], atol=0.02)
    assert np.hypot(rows[:, 5], rows[:, 6]).max() <= A_WAVE + A_MAX + 1e-12


def test_a_silent_feed_is_held_after_the_extrapolation_horizon():
    """Samples of a 1 m/s drift stop at t = 10 s: the target is extrapolated for
    EXTRAPOLATION_HORIZON and then held, and the follower stops near it."""
    target = still_target((0.0, 0.0), 0.0)
    for k in range(101):
        target = new_sample(target, (0.1 * k, 0.0), 0.1 * k, V_MAX, A_WAVE)
    pos, vel, _ = target.at(10.0 + 5.0)
    assert pos[0] == pytest.approx(10.0 + EXTRAPOLATION_HORIZON, abs=1e-9)
    assert vel == (0.0, 0.0)


def test_twin_applies_wave_frequency_surge_through_set_inputs():
    """The same criterion through the public API: a coarse riser alone, a 1.5 m, 9 s surge
    sampled every step (0.1 s) with set_inputs; the applied offset's fundamental."""
    case = load_case("config/cases/paper_2000m.yaml", {
        "drillstring.enabled": False, "mesh.element_length": 100.0,
        "environment.wave.height": 0.0})
    twin = Twin(case)
    w = 2 * math.pi / 9.0
    rows = []
    for _ in range(900):
        t = twin.time
        twin.set_inputs(vessel_offset=(1.5 * math.sin(w * t), 0.0))
        twin.step()
        rows.append((twin.time, twin.applied_offset[0]))
    rows = np.array(rows)
    m = rows[:, 0] > 27.0
    amp, phase = _fit(rows[m, 0], rows[m, 1], 9.0)
    assert abs(amp / 1.5 - 1) <= AMP_TOL and abs(phase) <= PHASE_TOL_DEG
