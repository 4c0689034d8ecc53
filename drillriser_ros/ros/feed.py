"""A synthetic rig feed so a newcomer sees the twin work: ``drillriser feed``.

Publishes on the twin's input topics (sensor-data QoS, frame ``well``):

* ``vessel/offset`` at ``rate``: a slow elliptical drift around a mean offset plus
  wave-frequency surge along the wave direction;
* ``sea_state/wave``, ``sea_state/current``, ``sea_state/wind`` at ``sea_state_rate``: a sea
  that builds and eases, a current that turns and a gusting wind.

Everything is a smooth deterministic function of the feed's clock time (phases from
``seed``), so a run is reproducible.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from geometry_msgs.msg import PointStamped, Vector3Stamped
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data

from ..messages import conversions as conv


@dataclass(frozen=True)
class FeedScenario:
    """Shape of the synthetic feed (SI units, directions deg counter-clockwise from +x)."""

    #: Water depth the offsets are scaled to [m].
    water_depth: float = 2000.0
    #: Mean offset (east, north) as fractions of water depth [-].
    mean_offset_fraction: tuple[float, float] = (0.004, 0.0)
    #: Drift amplitude as a fraction of water depth [-] and its period [s].
    drift_fraction: float = 0.006
    drift_period: float = 240.0
    #: Wave-frequency vessel surge amplitude [m].
    surge_amplitude: float = 0.8
    #: Wave height: mean and swing [m], period of the change [s].
    wave_height: tuple[float, float] = (3.0, 1.2)
    #: Wave period: mean and swing [s].
    wave_period: tuple[float, float] = (9.0, 1.0)
    sea_change_period: float = 180.0
    #: Wave direction mean and swing [deg].
    wave_direction: tuple[float, float] = (0.0, 20.0)
    #: Surface current speed mean and swing [m/s].
    current_speed: tuple[float, float] = (1.2, 0.15)
    #: Current direction: it turns from ``start`` by up to ``turn`` over ``turn_period`` [deg, s].
    current_direction_start: float = 0.0
    current_turn: float = 60.0
    current_turn_period: float = 300.0
    #: Wind speed mean and gust swing [m/s], direction [deg].
    wind_speed: tuple[float, float] = (5.0, 2.0)
    wind_direction: float = 10.0
    seed: int = 1

    def _phases(self) -> np.ndarray:
        return np.random.default_rng(self.seed).uniform(0.0, 2 * math.pi, 8)

    def offset(self, t: float) -> tuple[float, float]:
        """Vessel offset (east, north) [m] at feed time t [s]."""
        ph = self._phases()
        d = self.water_depth
        w = 2 * math.pi / self.drift_period
        x = d * (self.mean_offset_fraction[0] + self.drift_fraction * math.cos(w * t + ph[0]))
        y = d * (self.mean_offset_fraction[1]
                 + 0.6 * self.drift_fraction * math.sin(w * t + ph[0]))
        h, period, direction = self.wave(t)
        surge = self.surge_amplitude * (h / max(self.wave_height[0], 1e-9)) * math.sin(
            2 * math.pi * t / period + ph[1])
        r = math.radians(direction)
        return x + surge * math.cos(r), y + surge * math.sin(r)

    def wave(self, t: float) -> tuple[float, float, float]:
        """(height [m], period [s], direction [deg]) at time t [s]."""
        ph = self._phases()
        s = 2 * math.pi * t / self.sea_change_period
        h = self.wave_height[0] + self.wave_height[1] * math.sin(s + ph[2])
        p = self.wave_period[0] + self.wave_period[1] * math.sin(0.7 * s + ph[3])
        d = self.wave_direction[0] + self.wave_direction[1] * math.sin(0.5 * s + ph[4])
        return max(h, 0.0), max(p, 1.0), d

    def current(self, t: float) -> tuple[float, float]:
        """Surface current (east, north) [m/s] at time t [s]."""
        ph = self._phases()
        speed = self.current_speed[0] + self.current_speed[1] * math.sin(
            2 * math.pi * t / self.sea_change_period + ph[5])
        turn = 0.5 * self.current_turn * (1 - math.cos(2 * math.pi * t /
                                                       self.current_turn_period))
        r = math.radians(self.current_direction_start + turn)
        return speed * math.cos(r), speed * math.sin(r)

    def wind(self, t: float) -> tuple[float, float]:
        """Wind at 10 m (east, north) [m/s] at time t [s]."""
        ph = self._phases()
        speed = self.wind_speed[0] + self.wind_speed[1] * math.sin(2 * math.pi * t / 45.0 + ph[6])
        r = math.radians(self.wind_direction)
        return max(speed, 0.0) * math.cos(r), max(speed, 0.0) * math.sin(r)


class FeedNode(Node):
    """Publishes the synthetic rig feed of a :class:`FeedScenario`."""

    def __init__(self, scenario: FeedScenario | None = None, node_name: str = "drillriser_feed",
                 **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        sc = scenario or FeedScenario()

        def rng(lo: float, hi: float, text: str) -> ParameterDescriptor:
            return ParameterDescriptor(description=text, floating_point_range=[
                FloatingPointRange(from_value=lo, to_value=hi, step=0.0)])

        rate = self.declare_parameter("rate", 10.0, rng(0.1, 100.0, "offset rate [Hz]")).value
        sea_rate = self.declare_parameter("sea_state_rate", 1.0,
                                          rng(0.01, 100.0, "sea-state rate [Hz]")).value
        depth = self.declare_parameter("water_depth", sc.water_depth,
                                       rng(1.0, 12000.0, "offsets scale with it [m]")).value
        self.frame_id = self.declare_parameter("frame_id", conv.FRAME_ID).value
        self.scenario = dataclasses.replace(sc, water_depth=float(depth))
        self._pub_offset = self.create_publisher(PointStamped, "vessel/offset",
                                                 qos_profile_sensor_data)
        self._pub_wave = self.create_publisher(Vector3Stamped, "sea_state/wave",
                                               qos_profile_sensor_data)
        self._pub_current = self.create_publisher(Vector3Stamped, "sea_state/current",
                                                  qos_profile_sensor_data)
        self._pub_wind = self.create_publisher(Vector3Stamped, "sea_state/wind",
                                               qos_profile_sensor_data)
        self._t0: float | None = None
        self.published = 0
        self.create_timer(1.0 / float(rate), self._on_offset)
        self.create_timer(1.0 / float(sea_rate), self._on_sea)

    def _time(self) -> tuple[float, Any] | None:
        now = self.get_clock().now()
        sec = now.nanoseconds * 1e-9
        if sec <= 0:
            return None
        if self._t0 is None:
            self._t0 = sec
        return sec - self._t0, now.to_msg()

    def _on_offset(self) -> None:
        tt = self._time()
        if tt is None:
            return
        t, stamp = tt
        msg = PointStamped()
        msg.header = conv.header(stamp, self.frame_id)
        msg.point.x, msg.point.y = self.scenario.offset(t)
        self._pub_offset.publish(msg)
        self.published += 1

    def _vec(self, stamp: Any, x: float, y: float, z: float = 0.0) -> Vector3Stamped:
        msg = Vector3Stamped()
        msg.header = conv.header(stamp, self.frame_id)
        msg.vector.x, msg.vector.y, msg.vector.z = float(x), float(y), float(z)
        return msg

    def _on_sea(self) -> None:
        tt = self._time()
        if tt is None:
            return
        t, stamp = tt
        self._pub_wave.publish(self._vec(stamp, *self.scenario.wave(t)))
        self._pub_current.publish(self._vec(stamp, *self.scenario.current(t)))
        self._pub_wind.publish(self._vec(stamp, *self.scenario.wind(t)))
        self.published += 3
