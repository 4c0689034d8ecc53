"""The vessel offset follower: the riser-top motion S(t) the model applies for offset targets.

Offset targets arrive as samples (a DP position reading, a set-point change, a replayed
recording). The applied offset follows them with the kinematics a drilling vessel can have:
speed at most ``max_speed`` [m/s]; the acceleration the thrusters and the environment can
give the hull's mean position at most ``max_acceleration`` [m/s^2] (a drive-off); the
acceleration of the wave-frequency motion (the hull moved by the waves themselves) at most
``max_wave_acceleration`` [m/s^2].

* **Tracking.** Between samples the target is extrapolated with the cubic through the last
  four samples: its acceleration is fed forward (bounded by ``max_wave_acceleration``), and
  the follower closes the residual error with a critically damped loop of natural frequency
  ``FOLLOWER_BANDWIDTH`` whose own acceleration is bounded by ``max_acceleration``, integrated
  in internal steps of at most ``INTERNAL_STEP``. Wave-frequency surge of a few metres at
  5-20 s periods sampled at 10 Hz so reaches the riser top within 0.1 % in amplitude and 1 deg
  in phase (test/model/test_vessel_follower.py).
* **Jumps.** A sample whose implied speed no vessel can have (above ``max_speed``) restarts
  the history: the target is then taken as still, and the follower drives to it at the bounded
  speed and acceleration, braking on the curve v = sqrt(2 * BRAKING_MARGIN * a_max * distance)
  so it stops on the target.

The feed is taken to be the DP system's filtered position (noise well below 1 cm): raw GNSS
noise differentiated twice would reach the riser top as acceleration noise (up to the bound).
All functions are pure (state in, state out) so the twin can roll a step back.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from numba import njit

from .bundles import FollowerLimits, Target

#: Natural frequency of the follower's tracking loop [rad/s].
FOLLOWER_BANDWIDTH = 8.0
#: Longest internal integration step of the follower [s] (keeps the loop stable and exact).
INTERNAL_STEP = 0.01
#: How long past its last sample a target is extrapolated [s]; after that it holds, so a feed
#: that stopped does not drag the riser on.
EXTRAPOLATION_HORIZON = 0.5
#: Samples further apart in time than this [s] give no velocity (the target is held).
VELOCITY_WINDOW = 2.0
#: Fraction of the acceleration bound the braking curve plans with (the rest absorbs the
#: loop's lag, so a drive to a far target does not overshoot it).
BRAKING_MARGIN = 0.8

Vec = tuple[float, float]


@dataclass(frozen=True)
class TargetSample:
    """The latest offset target and its motion, from the cubic through the last samples."""

    #: Target offset (east, north) [m] at ``time``.
    position: Vec
    #: Target velocity (east, north) [m/s] at ``time`` (zero after a jump).
    velocity: Vec
    #: Target acceleration (east, north) [m/s^2] at ``time``.
    acceleration: Vec
    #: Model time of the sample [s].
    time: float
    #: The samples the estimate rests on, oldest first: (t [s], east [m], north [m]).
    history: tuple[tuple[float, float, float], ...] = ()
    #: Rate of change of the acceleration (east, north) [m/s^3].
    jerk: Vec = (0.0, 0.0)

    def at(self, t: float) -> tuple[Vec, Vec, Vec]:
        """(position, velocity, acceleration) of the extrapolated target at model time t."""
        (px, py), (vx, vy), (ax, ay), (jx, jy) = (self.position, self.velocity,
                                                  self.acceleration, self.jerk)
        rx, ry, rvx, rvy, rax, ray = _extrapolate(t - self.time, px, py, vx, vy, ax, ay, jx, jy)
        return (rx, ry), (rvx, rvy), (rax, ray)

    def kernel(self) -> Target:
        """The sample as the compiled follower takes it (:class:`.bundles.Target`)."""
        (px, py), (vx, vy), (ax, ay), (jx, jy) = (self.position, self.velocity,
                                                  self.acceleration, self.jerk)
        return Target(float(self.time), float(px), float(py), float(vx), float(vy), float(ax),
                      float(ay), float(jx), float(jy))


@njit(cache=True, nogil=True)
def _extrapolate(tau: float, px: float, py: float, vx: float, vy: float, ax: float,
                 ay: float, jx: float, jy: float
                 ) -> tuple[float, float, float, float, float, float]:
    """The target's cubic tau [s] after its sample: (x, y, vx, vy, ax, ay); held (at rest)
    past ``EXTRAPOLATION_HORIZON``, at the sample before it."""
    if tau < 0.0:
        tau = 0.0
    held = tau > EXTRAPOLATION_HORIZON
    if held:
        tau = EXTRAPOLATION_HORIZON
    t2 = 0.5 * tau * tau
    t3 = tau * t2 / 3.0
    rx = px + vx * tau + ax * t2 + jx * t3
    ry = py + vy * tau + ay * t2 + jy * t3
    if held:
        return rx, ry, 0.0, 0.0, 0.0, 0.0
    return rx, ry, vx + ax * tau + jx * t2, vy + ay * tau + jy * t2, ax + jx * tau, ay + jy * tau


def still_target(position: Vec, t: float) -> TargetSample:
    """A target at ``position`` [m] that is not moving, known from model time t [s]."""
    x, y = float(position[0]), float(position[1])
    return TargetSample((x, y), (0.0, 0.0), (0.0, 0.0), t, ((t, x, y),))


def new_sample(previous: TargetSample | None, position: Vec, t: float, max_speed: float,
               max_wave_acceleration: float) -> TargetSample:
    """The target after a new sample ``position`` [m] at model time ``t`` [s].

    The motion at the newest sample comes from the Newton interpolation polynomial through
    the last (up to four) samples: the cubic's velocity, acceleration and jerk there. A speed
    above ``max_speed`` between the last two samples (a jump) or samples more than
    ``VELOCITY_WINDOW`` apart restart the history; an acceleration above
    ``max_wave_acceleration`` (the start of a ramp, a kink) is not extrapolated: the target
    then moves with the velocity of the last two samples.
    """
    x, y = float(position[0]), float(position[1])
    if previous is None:
        return still_target((x, y), t)
    hist = [h for h in previous.history if h[0] < t]
    if hist and t - hist[-1][0] > VELOCITY_WINDOW:
        hist = []
    hist = (hist + [(t, x, y)])[-4:]
    if len(hist) < 2:
        return TargetSample((x, y), (0.0, 0.0), (0.0, 0.0), t, tuple(hist))
    ts = [h[0] for h in reversed(hist)]  # newest first
    coefs = []
    for comp in (1, 2):
        # divided differences about the newest sample: f[t_0], f[t_0, t_1], ...
        col = [h[comp] for h in reversed(hist)]
        dd = [col[0]]
        for order in range(1, len(col)):
            col = [(col[i] - col[i + 1]) / (ts[i] - ts[i + order]) for i in range(len(col) - 1)]
            dd.append(col[0])
        dd += [0.0] * (4 - len(dd))
        coefs.append(dd)
    h2 = ts[0] - ts[1]
    h1 = ts[0] - ts[2] if len(ts) > 2 else 0.0
    c1x, c1y = coefs[0][1], coefs[1][1]
    if math.hypot(c1x, c1y) > max_speed:
        return still_target((x, y), t)

    def taylor(dd: list[float]) -> tuple[float, float, float]:
        _, c1, c2, c3 = dd
        return c1 + c2 * h2 + c3 * h2 * h1, 2.0 * c2 + 2.0 * c3 * (h1 + h2), 6.0 * c3

    (vx, ax, jx), (vy, ay, jy) = taylor(coefs[0]), taylor(coefs[1])
    if math.hypot(ax, ay) > max_wave_acceleration or math.hypot(vx, vy) > max_speed:
        return TargetSample((x, y), (c1x, c1y), (0.0, 0.0), t, tuple(hist))
    return TargetSample((x, y), (vx, vy), (ax, ay), t, tuple(hist), (jx, jy))


@njit(cache=True, nogil=True)
def _follow_kernel(px: float, py: float, vx: float, vy: float, target: Target, t: float,
                   dt: float,
                   limits: FollowerLimits) -> tuple[float, float, float, float, float, float]:
    """The internal steps of :func:`follow` on plain floats (the target as Taylor
    coefficients about its sample time)."""
    t0, tx, ty, tvx, tvy = target.time, target.x, target.y, target.vx, target.vy
    tax, tay, tjx, tjy = target.ax, target.ay, target.jx, target.jy
    vmax, amax = limits.max_speed, limits.max_acceleration
    awave = limits.max_wave_acceleration
    n = max(1, math.ceil(dt / INTERNAL_STEP - 1e-9))
    h = dt / n
    kv = min(2.0 * FOLLOWER_BANDWIDTH, 1.0 / h)
    kp = 0.5 * FOLLOWER_BANDWIDTH
    brake = 2.0 * BRAKING_MARGIN * amax
    ax = 0.0
    ay = 0.0
    for i in range(n):
        tau = t + i * h - t0
        # feedforward: the target's acceleration at the middle of the internal step (its
        # velocity change over the step, exactly, for the cubic)
        _, _, _, _, mx, my = _extrapolate(tau + 0.5 * h, tx, ty, tvx, tvy, tax, tay, tjx,
                                          tjy)
        am = math.sqrt(mx * mx + my * my)
        if am > awave:
            mx *= awave / am
            my *= awave / am
        rx, ry, rvx, rvy, rax, ray = _extrapolate(tau + h, tx, ty, tvx, tvy, tax, tay, tjx, tjy)
        am = math.sqrt(rax * rax + ray * ray)
        if am > awave:
            rax *= awave / am
            ray *= awave / am
        # the loop closes what the feedforward leaves of the error at the step's end
        ex = rx - (px + vx * h + 0.5 * mx * h * h)
        ey = ry - (py + vy * h + 0.5 * my * h * h)
        dist = math.sqrt(ex * ex + ey * ey)
        wx = rvx
        wy = rvy
        if dist > 0.0:
            close = min(kp * dist, math.sqrt(brake * dist)) / dist
            wx += ex * close
            wy += ey * close
        sp = math.sqrt(wx * wx + wy * wy)
        if sp > vmax:
            wx *= vmax / sp
            wy *= vmax / sp
        fx = kv * (wx - (vx + mx * h))
        fy = kv * (wy - (vy + my * h))
        am = math.sqrt(fx * fx + fy * fy)
        if am > amax:
            fx *= amax / am
            fy *= amax / am
        ux = mx + fx
        uy = my + fy
        px += vx * h + 0.5 * ux * h * h
        py += vy * h + 0.5 * uy * h * h
        vx += ux * h
        vy += uy * h
        ax = rax + fx  # at the step's end
        ay = ray + fy
        sp = math.sqrt(vx * vx + vy * vy)
        if sp > vmax:  # round-off at the bound
            vx *= vmax / sp
            vy *= vmax / sp
    return px, py, vx, vy, ax, ay


#: Distance [m] and speed [m/s] below which the follower counts as at rest on a still target.
REST_TOLERANCE = 1e-9


def follow(x: Vec, v: Vec, target: TargetSample, t: float, dt: float, max_speed: float,
           max_acceleration: float, max_wave_acceleration: float) -> tuple[Vec, Vec, Vec]:
    """Advance the applied offset x [m] with velocity v [m/s] from model time t by dt [s].

    Returns
    -------
    (x1, v1, a1)
        Offset [m], velocity [m/s] and acceleration [m/s^2] at t + dt. Within each internal
        step the acceleration is constant: the target's own (at most
        ``max_wave_acceleration``) plus the loop's correction (at most ``max_acceleration``);
        the speed is bounded by ``max_speed``.
    """
    px, py, vx, vy, ax, ay = follow_kernel(
        float(x[0]), float(x[1]), float(v[0]), float(v[1]), target.kernel(), t, dt,
        FollowerLimits(max_speed, max_acceleration, max_wave_acceleration))
    return (px, py), (vx, vy), (ax, ay)


@njit(cache=True, nogil=True)
def follow_kernel(px: float, py: float, vx: float, vy: float, target: Target, t: float,
                  dt: float,
                  limits: FollowerLimits) -> tuple[float, float, float, float, float, float]:
    """:func:`follow` on plain floats (the target as Taylor coefficients about its sample
    time, :class:`.bundles.Target`): at rest on a still target it stays there exactly, else
    :func:`_follow_kernel`."""
    g = target
    if g.vx == 0.0 and g.vy == 0.0 and g.ax == 0.0 and g.ay == 0.0 and g.jx == 0.0 and \
            g.jy == 0.0 and abs(px - g.x) + abs(py - g.y) <= REST_TOLERANCE and \
            abs(vx) + abs(vy) <= REST_TOLERANCE:
        return g.x, g.y, 0.0, 0.0, 0.0, 0.0  # at rest on a still target
    return _follow_kernel(px, py, vx, vy, target, t, dt, limits)
