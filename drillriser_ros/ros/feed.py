"""A synthetic rig feed so a newcomer sees the twin work: ``drillriser feed``.

Publishes on the twin's input topics (sensor-data QoS, frame ``well``):

* ``vessel/offset`` at ``rate``: a slow elliptical drift around a mean offset, an optional
  steady drift, plus wave-frequency surge along the wave direction;
* ``sea_state/wave``, ``sea_state/current``, ``sea_state/wind`` at ``sea_state_rate``: a sea
  that builds and eases, a current that turns and a gusting wind.

Or, as a rig's systems send it (:class:`RigSetting`; the sea state stays on its topics):

* the vessel position as NMEA 0183 over UDP (:class:`NmeaUdpSender`): ``GGA`` + ``HDT`` +
  ``VTG`` at ``nmea_rate``, the GNSS antenna's WGS-84 position around the well (the riser
  top's offset less the lever arm turned by the heading, :func:`pymap3d.enu2geodetic`),
  read by ``drillriser nmea-bridge`` instead of ``vessel/offset``;
* the drilling values as WITS 0 frames from a TCP server (:class:`WitsTcpServer`) at
  ``wits_rate``, read by ``drillriser wits-bridge --tcp``.

Everything is a smooth deterministic function of the feed's clock time (phases from
``seed``), so a run is reproducible.
"""

from __future__ import annotations

import dataclasses
import math
import socket
from dataclasses import dataclass
from typing import Any

import numpy as np
import pymap3d
from geometry_msgs.msg import PointStamped, Vector3Stamped
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState

from ..assessments.current_estimate import ANGLE_NAMES, StaticAngles
from ..case.schema import Case
from ..engine.tension import drillstring_tension, riser_tension
from ..io import rig_feed
from ..io.wits import WitsMapping, default_mapping
from ..messages import conversions as conv
from ..monitors.position import lever_arm, yaw_from_heading

#: Swings of a sea state taken from a case, as fractions of the case's values [-] (small, so
#: the live watch circle stays close to the case's own).
CASE_WAVE_HEIGHT_SWING = 0.1
CASE_CURRENT_SPEED_SWING = 0.05
CASE_WIND_SPEED_SWING = 0.2
#: ... and in degrees or seconds.
CASE_WAVE_DIRECTION_SWING_DEG = 5.0
CASE_WAVE_PERIOD_SWING_S = 0.3
CASE_CURRENT_TURN_DEG = 10.0
#: Slow elliptical wander around a case-based drift, as a fraction of water depth [-].
CASE_WANDER_FRACTION = 0.0005
#: Step of the central difference that gives the course and speed over ground [s].
VELOCITY_STEP_S = 0.05
#: Fix quality of the sentences: 2, DGNSS (what DP reference systems run on).
FIX_QUALITY = 2
#: GGA altitude above mean sea level and geoid separation of the antenna [m].
ANTENNA_ALTITUDE_M = 20.0
GEOID_SEPARATION_M = 40.0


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
    #: Steady drift velocity (east, north) from the feed's start [m/s] (a drift-off).
    drift_velocity: tuple[float, float] = (0.0, 0.0)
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
    #: Vessel true heading: mean and yaw swing [deg clockwise from north], period [s]
    #: (only the NMEA sentences carry it).
    heading: tuple[float, float] = (270.0, 2.0)
    heading_period: float = 120.0
    seed: int = 1

    @classmethod
    def for_case(cls, case: Case, drift_direction: float = 0.0, drift_speed: float = 0.0,
                 heading: float = 270.0, seed: int = 1) -> FeedScenario:
        """The case's sea state with small swings, its water depth and vessel surge
        (``vessel.wave_motion_amplitude``), and a steady drift of ``drift_speed`` [m/s]
        towards ``drift_direction`` [deg counter-clockwise from +x] from the case's mean
        offset (no wander if the drift speed is 0)."""
        env = case.environment
        d = case.water_depth
        r = math.radians(drift_direction)
        cur, wave, wind = env.current, env.wave, env.wind
        return cls(
            water_depth=d,
            mean_offset_fraction=(case.vessel.offset_x / d, case.vessel.offset_y / d),
            drift_fraction=CASE_WANDER_FRACTION if drift_speed > 0 else 0.0,
            drift_velocity=(drift_speed * math.cos(r), drift_speed * math.sin(r)),
            surge_amplitude=case.vessel.wave_motion_amplitude,
            wave_height=(wave.height, CASE_WAVE_HEIGHT_SWING * wave.height),
            wave_period=(wave.period, min(CASE_WAVE_PERIOD_SWING_S, 0.5 * wave.period)),
            wave_direction=(wave.direction, CASE_WAVE_DIRECTION_SWING_DEG),
            current_speed=(cur.surface_speed, CASE_CURRENT_SPEED_SWING * cur.surface_speed),
            current_direction_start=cur.direction, current_turn=CASE_CURRENT_TURN_DEG,
            wind_speed=(wind.speed, CASE_WIND_SPEED_SWING * wind.speed),
            wind_direction=wind.direction, heading=(heading, cls.heading[1]), seed=seed)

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
        vx, vy = self.drift_velocity
        return x + vx * t + surge * math.cos(r), y + vy * t + surge * math.sin(r)

    def velocity(self, t: float) -> tuple[float, float]:
        """Vessel velocity (east, north) [m/s] at time t [s] (central difference)."""
        h = VELOCITY_STEP_S
        (x0, y0), (x1, y1) = self.offset(t - h), self.offset(t + h)
        return (x1 - x0) / (2 * h), (y1 - y0) / (2 * h)

    def true_heading(self, t: float) -> float:
        """Vessel true heading [deg clockwise from north, 0..360) at time t [s]."""
        ph = self._phases()
        mean, swing = self.heading
        return (mean + swing * math.sin(2 * math.pi * t / self.heading_period + ph[7])) % 360.0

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


@dataclass(frozen=True)
class RigSetting:
    """Where the rig is and what its drilling data acquisition reports (SI units)."""

    #: The well centre's WGS-84 position [deg] (north and east positive).
    well_latitude: float
    well_longitude: float
    #: The riser top seen from the GNSS antenna in the vessel frame (x forward, y to port,
    #: z up) [m]: the node's ``vessel.antenna_to_riser``.
    antenna_to_riser: tuple[float, float, float] = (0.0, 0.0, 0.0)
    #: Drilling values sent over WITS: hook load [N], weight on bit [N], rotary speed
    #: [rev/min], mud density [kg/m^3], tensioners' total load [N] (NaN: not sent).
    hook_load: float = 0.0
    weight_on_bit: float = 0.0
    rotary_speed: float = 0.0
    mud_density: float = 0.0
    tensioner_load: float = 0.0

    @classmethod
    def for_case(cls, case: Case) -> RigSetting:
        """The case's well, lever arm and operating point: the hook load and tensioner load
        are the top tensions the node starts from, so the values it receives change
        nothing but their source."""
        nan = math.nan  # no drillstring: no hook load, weight on bit or rotary speed
        arm = case.vessel.antenna_to_riser
        ds = case.drillstring
        return cls(well_latitude=case.well.latitude, well_longitude=case.well.longitude,
                   antenna_to_riser=(arm.x, arm.y, arm.z),
                   hook_load=drillstring_tension(case).top_tension if ds.enabled else nan,
                   weight_on_bit=ds.weight_on_bit if ds.enabled else nan,
                   rotary_speed=ds.rpm if ds.enabled else nan,
                   mud_density=case.fluids.mud_density,
                   tensioner_load=riser_tension(case).top_tension)

    def drilling_values(self) -> dict[str, float]:
        """{WITS mapping name: SI value} of the values sent (the finite ones)."""
        values = {"hook_load": self.hook_load, "weight_on_bit": self.weight_on_bit,
                  "rotary_speed": self.rotary_speed, "mud_density": self.mud_density,
                  "tensioner_load": self.tensioner_load}
        return {k: v for k, v in values.items() if math.isfinite(v)}


def antenna_position(rig: RigSetting, riser_offset: tuple[float, float], heading_deg: float
                     ) -> tuple[float, float, float]:
    """WGS-84 latitude, longitude [deg] and ellipsoidal height [m] of the GNSS antenna when
    the riser top is at ``riser_offset`` (east, north) [m] from the well and the vessel at
    true heading ``heading_deg``: the offset less the lever arm, local east-north-up to
    geodetic (:func:`pymap3d.enu2geodetic`) at the antenna's height."""
    de, dn = lever_arm(rig.antenna_to_riser, yaw_from_heading(heading_deg))
    h = ANTENNA_ALTITUDE_M + GEOID_SEPARATION_M
    lat, lon, alt = pymap3d.enu2geodetic(riser_offset[0] - de, riser_offset[1] - dn, 0.0,
                                         rig.well_latitude, rig.well_longitude, h)
    return float(lat), float(lon), float(alt)


def nmea_epoch(scenario: FeedScenario, rig: RigSetting, t: float, utc_seconds: float) -> str:
    """GGA + HDT + VTG of feed time ``t`` [s], stamped ``utc_seconds`` (time of day)."""
    heading = scenario.true_heading(t)
    lat, lon, _ = antenna_position(rig, scenario.offset(t), heading)
    ve, vn = scenario.velocity(t)
    course = math.degrees(math.atan2(ve, vn)) % 360.0
    return (rig_feed.gga(lat, lon, utc_seconds, quality=FIX_QUALITY,
                         altitude=ANTENNA_ALTITUDE_M, geoid_separation=GEOID_SEPARATION_M)
            + rig_feed.hdt(heading) + rig_feed.vtg(course, math.hypot(ve, vn)))


class NmeaUdpSender:
    """Sends NMEA sentences as UDP datagrams to ``host:port`` (one datagram per epoch)."""

    def __init__(self, host: str, port: int) -> None:
        self.address = (host, int(port))
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sent = 0
        self.errors = 0

    def describe(self) -> str:
        return f"udp {self.address[0]}:{self.address[1]}"

    def send(self, text: str) -> None:
        try:
            self.sock.sendto(text.encode("ascii"), self.address)
            self.sent += 1
        except OSError:  # nobody listening yet (ICMP refused) or a full buffer: next epoch
            self.errors += 1

    def close(self) -> None:
        self.sock.close()


class WitsTcpServer:
    """A WITS 0 server on ``host:port`` (port 0: any free one) sending each frame to every
    connected client, as rig data acquisition systems serve WITS over TCP. Never blocks:
    clients are accepted and dropped in :meth:`send`."""

    #: Longest a client may hold up one frame [s] (a stuck client is dropped).
    SEND_TIMEOUT_S = 0.5

    def __init__(self, host: str, port: int) -> None:
        self.server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            self.server.bind((host, int(port)))
            self.server.listen(4)
        except OSError:
            self.server.close()
            raise
        self.server.setblocking(False)
        self.address = self.server.getsockname()[:2]
        self.clients: list[socket.socket] = []
        self.frames = 0
        self.connects = 0
        self.drops = 0

    def describe(self) -> str:
        return f"tcp server {self.address[0]}:{self.address[1]}"

    def _accept(self) -> None:
        while True:
            try:
                sock, _ = self.server.accept()
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                return
            sock.settimeout(self.SEND_TIMEOUT_S)
            self.clients.append(sock)
            self.connects += 1

    def send(self, frame: str) -> None:
        """Accept waiting clients, send ``frame`` to each; drop those that fail."""
        self._accept()
        data = frame.encode("ascii")
        for sock in list(self.clients):
            try:
                sock.sendall(data)
            except OSError:
                self.clients.remove(sock)
                sock.close()
                self.drops += 1
        if self.clients:
            self.frames += 1

    def close(self) -> None:
        for sock in self.clients:
            sock.close()
        self.clients = []
        self.server.close()


class MeasuredAngles:
    """The flex-joint angles a rig's inclinometers would report under a hidden "true"
    surface current: the static equilibrium of ``case`` (its operating point) at
    ``true_current`` (east, north) [m/s], the feed's offset and wind, plus Gaussian noise of
    ``noise_deg`` [deg] on each angle. The twin's current estimator should find
    ``true_current`` from them (docs/assimilation.md)."""

    def __init__(self, case: Case, true_current: tuple[float, float], noise_deg: float = 0.0,
                 seed: int = 7) -> None:
        self.model = StaticAngles(case)
        self.true_current = (float(true_current[0]), float(true_current[1]))
        self.noise = math.radians(float(noise_deg))
        self.rng = np.random.default_rng(seed)

    def __call__(self, offset: tuple[float, float], wind: tuple[float, float]) -> list[float]:
        """The four angles [rad] in the order of ``ANGLE_NAMES``."""
        self.model.set_wind(wind)
        angles = self.model(self.true_current, offset)
        if self.noise > 0:
            angles = angles + self.rng.normal(0.0, self.noise, len(angles))
        return [float(a) for a in angles]


class FeedNode(Node):
    """Publishes the synthetic rig feed of a :class:`FeedScenario`; with ``nmea`` the vessel
    position goes out as NMEA sentences instead of ``vessel/offset``, with ``wits`` the
    drilling values of ``rig`` as WITS frames, with ``measured`` the flex-joint angles of a
    hidden current on ``riser/measured/joint_states`` at 1 Hz. ``wait_for_subscriber``: the
    scenario's clock starts when something (the twin) subscribes to ``sea_state/wave``, so a
    node that takes a while to start still sees the scenario from its beginning."""

    def __init__(self, scenario: FeedScenario | None = None, node_name: str = "drillriser_feed",
                 rig: RigSetting | None = None, nmea: NmeaUdpSender | None = None,
                 wits: WitsTcpServer | None = None, wits_mapping: WitsMapping | None = None,
                 wait_for_subscriber: bool = False, measured: MeasuredAngles | None = None,
                 **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        sc = scenario or FeedScenario()
        if (nmea or wits) and rig is None:
            raise ValueError("NMEA and WITS output need a RigSetting (the well and the "
                             "drilling values)")

        def rng(lo: float, hi: float, text: str) -> ParameterDescriptor:
            return ParameterDescriptor(description=text, floating_point_range=[
                FloatingPointRange(from_value=lo, to_value=hi, step=0.0)])

        rate = self.declare_parameter("rate", 10.0, rng(0.1, 100.0, "offset rate [Hz]")).value
        sea_rate = self.declare_parameter("sea_state_rate", 1.0,
                                          rng(0.01, 100.0, "sea-state rate [Hz]")).value
        nmea_rate = self.declare_parameter("nmea_rate", 5.0, rng(
            1.0, 10.0, "NMEA epoch rate (GGA + HDT + VTG) [Hz]")).value
        wits_rate = self.declare_parameter("wits_rate", 1.0, rng(
            0.1, 10.0, "WITS frame rate [Hz]")).value
        depth = self.declare_parameter("water_depth", sc.water_depth,
                                       rng(1.0, 12000.0, "offsets scale with it [m]")).value
        self.frame_id = self.declare_parameter("frame_id", conv.FRAME_ID).value
        self.scenario = dataclasses.replace(sc, water_depth=float(depth))
        self.rig, self.nmea, self.wits = rig, nmea, wits
        self.wits_mapping = wits_mapping or (default_mapping() if wits is not None else None)
        self._pub_wave = self.create_publisher(Vector3Stamped, "sea_state/wave",
                                               qos_profile_sensor_data)
        self._pub_current = self.create_publisher(Vector3Stamped, "sea_state/current",
                                                  qos_profile_sensor_data)
        self._pub_wind = self.create_publisher(Vector3Stamped, "sea_state/wind",
                                               qos_profile_sensor_data)
        self._t0: float | None = None
        self.wait_for_subscriber = bool(wait_for_subscriber)
        self.published = 0
        if nmea is None:
            self._pub_offset = self.create_publisher(PointStamped, "vessel/offset",
                                                     qos_profile_sensor_data)
            self.create_timer(1.0 / float(rate), self._on_offset)
        else:
            self.create_timer(1.0 / float(nmea_rate), self._on_nmea)
        if wits is not None:
            self.create_timer(1.0 / float(wits_rate), self._on_wits)
        self.create_timer(1.0 / float(sea_rate), self._on_sea)
        self.measured = measured
        if measured is not None:
            self._pub_measured = self.create_publisher(JointState, "riser/measured/joint_states",
                                                       qos_profile_sensor_data)
            self.create_timer(1.0, self._on_measured)

    def _time(self) -> tuple[float, Any] | None:
        now = self.get_clock().now()
        sec = now.nanoseconds * 1e-9
        if sec <= 0:
            return None
        if self._t0 is None:
            if self.wait_for_subscriber and self._pub_wave.get_subscription_count() == 0:
                return None
            self._t0 = sec
        return sec - self._t0, now.to_msg()

    def feed_time(self) -> float | None:
        """Seconds since the feed's first sample (None before it)."""
        if self._t0 is None:
            return None
        return self.get_clock().now().nanoseconds * 1e-9 - self._t0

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

    def _on_nmea(self) -> None:
        tt = self._time()
        if tt is None or self.nmea is None or self.rig is None:
            return
        t, _ = tt
        utc = (self.get_clock().now().nanoseconds * 1e-9) % 86400.0
        self.nmea.send(nmea_epoch(self.scenario, self.rig, t, utc))

    def _on_wits(self) -> None:
        if self._time() is None or self.wits is None or self.rig is None \
                or self.wits_mapping is None:
            return
        mapped = self.wits_mapping.by_name()
        values = {k: v for k, v in self.rig.drilling_values().items() if k in mapped}
        self.wits.send(rig_feed.wits_frame_si(values, self.wits_mapping))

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

    def _on_measured(self) -> None:
        tt = self._time()
        if tt is None or self.measured is None:
            return
        t, stamp = tt
        angles = self.measured(self.scenario.offset(t), self.scenario.wind(t))
        self._pub_measured.publish(JointState(header=conv.header(stamp, self.frame_id),
                                              name=list(ANGLE_NAMES), position=angles))
        self.published += 1

    def destroy_node(self) -> None:
        for link in (self.nmea, self.wits):
            if link is not None:
                link.close()
        super().destroy_node()
