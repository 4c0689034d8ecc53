"""Live inputs of the twin: validation, latest-sample slots and staleness (no ROS imports).

Each input keeps only its latest good sample (bounded memory whatever the message rate).
A sample that is NaN, infinite or out of range is rejected and counted and never reaches
the model; an input older than its timeout is *stale*: the model holds the last good value
(the measured current profile instead falls back to the case's current law).

The rig's inputs (:data:`RIG_TOPICS`) have slots too. The vessel offset comes from one
*position source* (``InputBounds.position_source``): ``vessel/offset`` itself, a GNSS fix
(``vessel/fix`` with the heading of ``vessel/imu``, turned into the riser top's offset by
:mod:`.position`) or a DP system's ``vessel/odometry``; :meth:`InputSet.take` hands the model
the selected source's samples as ``vessel_offset``. The drilling values
(:data:`OPERATING_INPUTS`) are taken apart, by :meth:`InputSet.take_operating`
(:mod:`.operating` applies them). A rig input that is not in use and never arrived is left
out of the ``inputs`` status.

The measured flex-joint angles (``riser/measured/joint_states``) and the inclinometers along
the riser (``riser/measured/inclinations``), :data:`MEASURED`, have a
slot like every input (finite, bounded, stale after their timeout, rejections counted) but
never reach the model: :meth:`InputSet.take_measured` hands them to the comparison of model
and measurement (:mod:`.assimilation`). Never receiving them is OK.

The riser top's heave (for the stroke check) is the z of ``vessel/offset``: handed over with
the offset by :meth:`InputSet.take` as :attr:`InputSet.heave`, held like the offset while the
input is stale, and 0 with the other position sources (a fix's altitude and an odometry's z
are not heave).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from ..engine.plausibility import BREAKING_STEEPNESS, MIN_WAVE_PERIOD, wave_problem
from ..interface import INPUT_TOPICS as TOPICS  # input name -> topic, in report order
from ..interface import MEASURED_INPUT_TOPICS as MEASURED_TOPICS
from ..interface import RIG_INPUT_TOPICS as RIG_TOPICS
from . import position

#: Every input with a slot: the twin's own, the rig's, then the measurements of the riser
#: (input name -> topic).
ALL_TOPICS: dict[str, str] = {**TOPICS, **RIG_TOPICS, **MEASURED_TOPICS}
#: Measurements of the riser (compared with the model, never fed to it; never receiving one
#: is OK): taken apart by :meth:`InputSet.take_measured`.
MEASURED: tuple[str, ...] = tuple(MEASURED_TOPICS)
#: The angles a ``riser/measured/joint_states`` sample may carry (the names of
#: ``riser/joint_states``' projected inclinations) [rad].
MEASURED_JOINT_NAMES: tuple[str, ...] = ("upper_flex_joint_x", "upper_flex_joint_y",
                                         "lower_flex_joint_x", "lower_flex_joint_y")

#: Inputs a rig may not have: never receiving one is OK (the case's law is used).
OPTIONAL: tuple[str, ...] = ("current_profile",)

#: The position sources of the vessel offset and the input each reads.
POSITION_SOURCES: dict[str, str] = {"offset": "vessel_offset", "fix": "vessel_fix",
                                    "odometry": "vessel_odometry"}
#: Drilling values that set the operating point live (the parameters stand in until one
#: arrives; never receiving one is OK).
OPERATING_INPUTS: tuple[str, ...] = ("hook_load", "weight_on_bit", "rotary_speed",
                                     "mud_density", "tensioner_load")

#: Default timeouts [s]: the vessel position and heading are fast, the sea state slow, the
#: drilling data (WITS, 1 record a second or slower) in between.
DEFAULT_TIMEOUTS: dict[str, float] = {
    "vessel_offset": 2.0, "wave": 30.0, "current": 30.0, "current_profile": 60.0, "wind": 30.0,
    "vessel_fix": 2.0, "vessel_imu": 2.0, "vessel_odometry": 2.0,
    "hook_load": 10.0, "weight_on_bit": 10.0, "rotary_speed": 10.0, "mud_density": 60.0,
    "tensioner_load": 10.0, "measured_joints": 5.0, "measured_inclinations": 5.0,
}


class Fix(NamedTuple):
    """A ``sensor_msgs/NavSatFix`` as numbers."""

    #: WGS-84 latitude and longitude [deg], ellipsoidal altitude [m].
    latitude: float
    longitude: float
    altitude: float
    #: ``NavSatStatus.status`` (-1 no fix, 0 fix, 1 SBAS, 2 GBAS).
    status: int
    #: ``position_covariance_type`` (0 unknown ... 3 known).
    covariance_type: int
    #: Row-major 3 x 3 ENU position covariance [m^2].
    covariance: tuple[float, ...]


class InputRejected(ValueError):
    """A sample is not acceptable; the message says which value and why."""


# ------------------------------------------------------------------ frames
@dataclass(frozen=True)
class FrameOffset:
    """A frame fixed to ``well``: origin at (x, y) [m] in ``well``, axes turned by ``yaw``
    [rad] counter-clockwise about z (z stays up: every input is horizontal)."""

    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0

    def point(self, px: float, py: float) -> tuple[float, float]:
        """A point given in this frame, in ``well`` [m]."""
        vx, vy = self.vector(px, py)
        return self.x + vx, self.y + vy

    def vector(self, vx: float, vy: float) -> tuple[float, float]:
        """A horizontal vector given in this frame, in ``well`` (rotation only)."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return c * vx - s * vy, s * vx + c * vy

    def direction(self, deg: float) -> float:
        """A direction of travel [deg counter-clockwise from +x] in ``well``."""
        return deg + math.degrees(self.yaw)


#: Longest accepted frame name [characters] (ROS frame ids are short names).
MAX_FRAME_ID_LENGTH = 256


def parse_frames(items: Sequence[str]) -> dict[str, FrameOffset]:
    """The ``inputs.frames`` parameter: entries ``"NAME X_M Y_M YAW_DEG"`` (empty ones skipped).

    Raises
    ------
    ValueError
        An entry that is not a name and three finite numbers, or a repeated name.
    """
    out: dict[str, FrameOffset] = {}
    for item in items:
        parts = str(item).split()
        if not parts:
            continue
        if len(parts) != 4:
            raise ValueError(f"inputs.frames entry {_clip(item)}: expected 'NAME X_M Y_M "
                             f"YAW_DEG'")
        name = parts[0]
        try:
            x, y, yaw = (float(v) for v in parts[1:])
        except ValueError:
            raise ValueError(f"inputs.frames entry {_clip(item)}: X_M Y_M YAW_DEG must be "
                             f"numbers") from None
        if not all(math.isfinite(v) for v in (x, y, yaw)) or max(abs(x), abs(y)) > 1e5:
            raise ValueError(f"inputs.frames entry {_clip(item)}: offsets must be finite and "
                             f"within 100 km, yaw finite")
        if name in out:
            raise ValueError(f"inputs.frames: frame {_clip(name)} listed twice")
        out[name] = FrameOffset(x, y, math.radians(yaw))
    return out


def _clip(text: Any, limit: int = 40) -> str:
    t = repr(str(text))
    return t if len(t) <= limit else t[:limit - 4] + "...'"


@dataclass(frozen=True)
class InputBounds:
    """Plausibility bounds of the live inputs (SI units)."""

    #: Water depth of the case [m].
    water_depth: float
    #: Largest horizontal offset as a fraction of water depth [-] (default 20 %).
    max_offset_fraction: float = 0.2
    #: Largest wave height H [m].
    max_wave_height: float = 30.0
    #: Wave period range [s] (both bounds inclusive; see engine/plausibility.py).
    min_wave_period: float = MIN_WAVE_PERIOD
    max_wave_period: float = 40.0
    #: Largest wave steepness H/L with the finite-depth wavelength [-] (breaking limit).
    max_wave_steepness: float = BREAKING_STEEPNESS
    #: Gravitational acceleration of the case [m/s^2] (the wavelength depends on it).
    gravity: float = 9.81
    #: Largest surface current speed [m/s].
    max_current_speed: float = 5.0
    #: Largest wind speed at 10 m [m/s].
    max_wind_speed: float = 80.0
    #: Largest heave of the riser top, up or down [m] (``vessel/offset`` z).
    max_heave: float = 15.0
    #: The frame inputs are expressed in (the node's ``frame_id``).
    well_frame: str = "well"
    #: Other accepted frames with their fixed offset/rotation to ``well_frame``.
    frames: Mapping[str, FrameOffset] = field(default_factory=dict)
    #: Largest time a stamp may lie ahead of the node clock [s] (clock skew, in flight).
    max_stamp_future: float = 1.0
    #: Where the vessel offset comes from (a key of :data:`POSITION_SOURCES`).
    position_source: str = "offset"
    #: The well's WGS-84 position [deg] (both 0: not set; a fix is then rejected).
    well_latitude: float = 0.0
    well_longitude: float = 0.0
    #: GNSS antenna to riser top in the vessel frame (x forward, y to port, z up) [m].
    antenna_to_riser: tuple[float, float, float] = (0.0, 0.0, 0.0)
    #: Largest accepted horizontal standard deviation of a fix [m].
    max_position_sigma: float = 5.0
    #: Ranges of the drilling values (SI, rotary speed in rev/min).
    max_hook_load: float = 2e7
    max_weight_on_bit: float = 5e6
    max_rotary_speed: float = 400.0
    min_mud_density: float = 800.0
    max_mud_density: float = 2700.0
    max_tensioner_load: float = 5e7
    #: Largest accepted measured flex-joint angle, each axis [rad] (20 deg: twice a flex
    #: joint's usual rotation capacity; beyond it a sensor reads nonsense).
    max_measured_angle: float = math.radians(20.0)

    @property
    def max_offset(self) -> float:
        """Largest accepted horizontal offset [m]."""
        return self.max_offset_fraction * self.water_depth


def _finite(name: str, *values: float) -> None:
    for v in values:
        if not math.isfinite(v):
            raise InputRejected(f"{name}: non-finite value {v!r}")


def validate_offset(xy: tuple[float, float], b: InputBounds) -> tuple[float, float]:
    """Vessel offset (east, north) [m]: finite and within ``b.max_offset`` of the well."""
    x, y = float(xy[0]), float(xy[1])
    _finite("vessel_offset", x, y)
    r = math.hypot(x, y)
    if r > b.max_offset:
        raise InputRejected(f"vessel_offset: {r:.3g} m exceeds {b.max_offset_fraction:g} x water "
                            f"depth = {b.max_offset:.1f} m")
    return x, y


def validate_heave(z: float, b: InputBounds) -> float:
    """Heave of the riser top [m] (positive up, from its still-water position): finite and
    within ``b.max_heave`` either way."""
    h = float(z)
    _finite("vessel_offset", h)
    if abs(h) > b.max_heave:
        raise InputRejected(f"vessel_offset: heave z = {h:.3g} m beyond +/-{b.max_heave:g} m "
                            f"(inputs.max_heave)")
    return h


def validate_wave(hpd: tuple[float, float, float], b: InputBounds) -> tuple[float, float, float]:
    """Wave (height [m], period [s], direction [deg]): H in [0, max], T in [min, max], and a
    wave that has not broken: H/L <= ``b.max_wave_steepness`` with the finite-depth
    wavelength L (the rule of :func:`~drillriser_ros.engine.plausibility.wave_problem`)."""
    h, p, d = (float(v) for v in hpd)
    _finite("wave", h, p, d)
    if not 0.0 <= h <= b.max_wave_height:
        raise InputRejected(f"wave: height {h:.3g} m outside [0, {b.max_wave_height:g}] m")
    if not b.min_wave_period <= p <= b.max_wave_period:
        raise InputRejected(f"wave: period {p:.3g} s outside [{b.min_wave_period:g}, "
                            f"{b.max_wave_period:g}] s")
    problem = wave_problem(h, p, b.water_depth, b.gravity, b.min_wave_period,
                           b.max_wave_steepness)
    if problem is not None:
        raise InputRejected(f"wave: {problem}")
    return h, p, math.remainder(d, 360.0)


def validate_velocity(name: str, v: tuple[float, float], limit: float) -> tuple[float, float]:
    """A horizontal velocity (east, north) [m/s] with speed at most ``limit``."""
    x, y = float(v[0]), float(v[1])
    _finite(name, x, y)
    s = math.hypot(x, y)
    if s > limit:
        raise InputRejected(f"{name}: speed {s:.3g} m/s exceeds {limit:g} m/s")
    return x, y


def validate_profile(rows: np.ndarray, b: InputBounds) -> np.ndarray:
    """Current profile rows (depth below surface [m], east, north [m/s]) [k, 3].

    Depths must be finite, within [0, water depth] and strictly increasing; speeds within
    ``b.max_current_speed``. An empty table is accepted (it returns the model to the law).
    """
    a = np.asarray(rows, float)
    if a.size == 0:
        return a.reshape(0, 3)
    if a.ndim != 2 or a.shape[1] != 3:
        raise InputRejected(f"current_profile: expected rows of 3 values, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InputRejected("current_profile: non-finite value")
    depth = a[:, 0]
    if depth.min() < 0 or depth.max() > b.water_depth:
        raise InputRejected(f"current_profile: depths must lie in [0, {b.water_depth:g}] m")
    if depth.size > 1 and np.any(np.diff(depth) <= 0):
        raise InputRejected("current_profile: depths must be strictly increasing")
    speed = np.hypot(a[:, 1], a[:, 2]).max()
    if speed > b.max_current_speed:
        raise InputRejected(f"current_profile: speed {speed:.3g} m/s exceeds "
                            f"{b.max_current_speed:g} m/s")
    return a


def validate_fix(fix: Fix, yaw: float, b: InputBounds) -> tuple[tuple[float, float], str]:
    """The riser top's offset (east, north) [m] from a fix and the heading ``yaw`` [rad],
    and a note ("" or what was accepted with doubt: an unknown covariance).

    Rejected: no fix (status below ``STATUS_FIX``), a position outside WGS-84 ranges, a
    horizontal standard deviation above ``b.max_position_sigma``, the well not set, and an
    offset beyond ``b.max_offset``.
    """
    if int(fix.status) < position.STATUS_FIX:
        raise InputRejected(f"vessel_fix: no fix (status {int(fix.status)})")
    lat, lon = float(fix.latitude), float(fix.longitude)
    _finite("vessel_fix", lat, lon)
    if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
        raise InputRejected(f"vessel_fix: latitude {lat:.6g} / longitude {lon:.6g} deg out of "
                            f"range")
    sigma = position.horizontal_sigma(fix.covariance, fix.covariance_type)
    note = ""
    if sigma is None:
        note = "position covariance unknown: accepted without a check"
    elif not sigma <= b.max_position_sigma:
        raise InputRejected(f"vessel_fix: horizontal sigma {sigma:.3g} m above "
                            f"inputs.max_position_sigma = {b.max_position_sigma:g} m")
    if b.well_latitude == 0.0 and b.well_longitude == 0.0:
        raise InputRejected("vessel_fix: the well's position is not set (well.latitude, "
                            "well.longitude)")
    xy = position.riser_offset(lat, lon, float(fix.altitude), yaw, b.well_latitude,
                               b.well_longitude, b.antenna_to_riser)
    return validate_offset(xy, b), note


def validate_measured_joints(pairs: Sequence[tuple[str, float]], b: InputBounds
                             ) -> dict[str, float]:
    """{angle name: value [rad]} of a measured joint-state sample: the names of
    :data:`MEASURED_JOINT_NAMES` it carries (others ignored), each once, finite and within
    ``b.max_measured_angle``; at least one of them.

    Raises
    ------
    InputRejected
        No flex-joint angle, a repeated name, a non-finite or out-of-range angle.
    """
    out: dict[str, float] = {}
    limit = b.max_measured_angle
    for name, value in pairs:
        if name not in MEASURED_JOINT_NAMES:
            continue
        if name in out:
            raise InputRejected(f"measured_joints: {name} given twice")
        v = float(value)
        if not math.isfinite(v):
            raise InputRejected(f"measured_joints: {name} non-finite value {v!r}")
        if abs(v) > limit:
            raise InputRejected(f"measured_joints: {name} = {math.degrees(v):.3g} deg beyond "
                                f"+/-{math.degrees(limit):g} deg "
                                f"(inputs.max_measured_angle_deg)")
        out[name] = v
    if not out:
        raise InputRejected("measured_joints: no flex-joint angle (expected names: "
                            + ", ".join(MEASURED_JOINT_NAMES) + ")")
    return out


def validate_measured_inclinations(rows: np.ndarray, b: InputBounds) -> np.ndarray:
    """Inclinometer rows (height z [m], inclination x, y [rad]) [k, 3] of a
    ``riser/measured/inclinations`` sample: at least one row, heights finite, within
    [0, water depth] and strictly increasing, angles finite and within
    ``b.max_measured_angle``.

    Raises
    ------
    InputRejected
        No row, a height out of range or repeated, a non-finite or out-of-range angle.
    """
    a = np.asarray(rows, float).reshape(-1, 3)
    if not len(a):
        raise InputRejected("measured_inclinations: no inclinometer row")
    if not np.all(np.isfinite(a)):
        raise InputRejected("measured_inclinations: non-finite value")
    z = a[:, 0]
    if z.min() < 0 or z.max() > b.water_depth:
        raise InputRejected(f"measured_inclinations: heights must lie in [0, "
                            f"{b.water_depth:g}] m")
    if np.any(np.diff(z) <= 0):
        raise InputRejected("measured_inclinations: heights must be strictly increasing")
    worst = float(np.abs(a[:, 1:]).max())
    if worst > b.max_measured_angle:
        raise InputRejected(f"measured_inclinations: {math.degrees(worst):.3g} deg beyond "
                            f"+/-{math.degrees(b.max_measured_angle):g} deg "
                            f"(inputs.max_measured_angle_deg)")
    return a.copy()


def operating_range(name: str, b: InputBounds) -> tuple[float, float, str]:
    """(low, high, unit) of drilling value ``name``."""
    return {"hook_load": (0.0, b.max_hook_load, "N"),
            "weight_on_bit": (0.0, b.max_weight_on_bit, "N"),
            "rotary_speed": (0.0, b.max_rotary_speed, "rev/min"),
            "mud_density": (b.min_mud_density, b.max_mud_density, "kg/m^3"),
            "tensioner_load": (0.0, b.max_tensioner_load, "N")}[name]


def validate_operating(name: str, value: float, b: InputBounds) -> float:
    """A drilling value within its range (:func:`operating_range`)."""
    v = float(value)
    _finite(name, v)
    lo, hi, unit = operating_range(name, b)
    if not lo <= v <= hi:
        raise InputRejected(f"{name}: {v:.6g} {unit} outside [{lo:g}, {hi:g}] {unit}")
    return v


# ------------------------------------------------------------------ frames and stamps
#: Inputs whose message has a header (Float64MultiArray, the profile, and the drilling
#: values' Float64 have none).
STAMPED = ("vessel_offset", "wave", "current", "wind", "vessel_fix", "vessel_imu",
           "vessel_odometry", "measured_joints")
#: Stamped inputs whose header frame is a sensor's own (the GNSS antenna, the IMU, the
#: flex-joint inclinometers), not one of the accepted ``well`` frames.
SENSOR_FRAMED = ("vessel_fix", "vessel_imu", "measured_joints")


def check_frame(name: str, frame_id: str, b: InputBounds) -> FrameOffset | None:
    """The transform of ``frame_id`` to ``well`` (None: it is ``well`` itself).

    Raises
    ------
    InputRejected
        An empty, over-long or unlisted frame.
    """
    if frame_id == b.well_frame:
        return None
    if not frame_id:
        raise InputRejected(f"{name}: empty frame_id (expected {b.well_frame!r} or a frame in "
                            f"inputs.frames)")
    if len(frame_id) > MAX_FRAME_ID_LENGTH:
        raise InputRejected(f"{name}: frame_id of {len(frame_id)} characters")
    frame = b.frames.get(frame_id)
    if frame is None:
        listed = ", ".join([b.well_frame, *b.frames])
        raise InputRejected(f"{name}: frame_id {_clip(frame_id)} is not accepted (accepted: "
                            f"{_clip(listed, 80)}; add it to inputs.frames with its offset)")
    return frame


def check_stamp(name: str, stamp: float, now: float, timeout: float, b: InputBounds) -> float:
    """The sample time [s] of a stamp: at most ``b.max_stamp_future`` ahead of the node clock
    and not older than the input's ``timeout`` (it would be stale on arrival).

    Returns ``min(stamp, now)``: the time from which the sample's age counts.
    """
    if not math.isfinite(stamp):
        raise InputRejected(f"{name}: stamp is not a finite time")
    ahead = stamp - now
    if ahead > b.max_stamp_future:
        raise InputRejected(f"{name}: stamp {ahead:.3g} s ahead of the node clock (limit "
                            f"inputs.max_stamp_future = {b.max_stamp_future:g} s)")
    if -ahead > timeout:
        raise InputRejected(f"{name}: stamp {-ahead:.3g} s old, older than its timeout "
                            f"{timeout:g} s (stale on arrival)")
    return min(stamp, now)


def to_well(name: str, value: Any, frame: FrameOffset | None) -> Any:
    """A validated value of input ``name`` given in ``frame``, expressed in ``well``."""
    if frame is None:
        return value
    if name in ("vessel_offset", "vessel_odometry"):
        return frame.point(*value)
    if name == "wave":
        h, p, d = value
        return h, p, frame.direction(d)
    return frame.vector(*value)


def stamp_seconds(header: Any) -> float:
    """A ``std_msgs/Header`` stamp as seconds (int32 sec may be negative: before 1970)."""
    return int(header.stamp.sec) + int(header.stamp.nanosec) * 1e-9


def profile_layout_problem(msg: Any) -> str | None:
    """What exactly is wrong with the layout of a ``sea_state/current_profile``
    Float64MultiArray (None: nothing). Expected: no dims (consecutive triples) or two dims,
    ``dim[0].size`` rows and ``dim[1].size == 3`` with stride 3 (or 0)."""
    dims = list(msg.layout.dim)
    n = len(msg.data)
    offset = int(msg.layout.data_offset)
    if offset > n:
        return f"layout.data_offset = {offset} beyond the {n} data values"
    left = n - offset
    if not dims:
        if left % 3:
            return (f"no layout and {left} values after data_offset {offset}: not a whole "
                    f"number of (depth, east, north) triples")
        return None
    if len(dims) != 2:
        return f"layout has {len(dims)} dims, expected 2 ([rows, 3]) or none"
    if int(dims[1].size) != 3:
        return f"layout dim[1].size = {int(dims[1].size)}, expected 3 (depth, east, north)"
    if int(dims[1].stride) not in (0, 3):
        return f"layout dim[1].stride = {int(dims[1].stride)}, expected 3"
    rows = int(dims[0].size)
    if rows * 3 > left:
        return (f"layout says {rows} rows ({rows * 3} values) but only {left} values follow "
                f"data_offset {offset}")
    return None


def decode_reason(name: str, exc: BaseException) -> str:
    """The rejection reason of a message the decoder could not read (what exactly is wrong)."""
    text = str(exc).strip() or type(exc).__name__
    text = text if len(text) <= 160 else text[:157] + "..."
    return text if text.startswith(name) else f"{name}: malformed message ({text})"


@dataclass
class Slot:
    """The latest good sample of one input and its counters."""

    name: str
    timeout: float
    value: Any = None
    #: Node-clock time [s] of the latest good sample (None: never received).
    received: float | None = None
    #: Whether ``value`` is newer than what the model last took.
    pending: bool = False
    accepted: int = 0
    rejected: int = 0
    last_reject_reason: str = ""
    #: Node-clock time [s] of the latest rejection.
    last_reject: float | None = None
    #: What the latest good sample was accepted with ("" or, e.g., an unknown covariance).
    note: str = ""

    def age(self, now: float) -> float:
        """Seconds since the latest good sample (inf when never received)."""
        return math.inf if self.received is None else max(0.0, now - self.received)

    def stale(self, now: float) -> bool:
        """Received at least once, but not within the timeout."""
        return self.received is not None and self.age(now) > self.timeout


@dataclass
class InputSet:
    """All live inputs: validated latest-sample slots (see :data:`TOPICS`)."""

    bounds: InputBounds
    timeouts: Mapping[str, float] = field(default_factory=lambda: dict(DEFAULT_TIMEOUTS))
    #: Rejections within this many seconds keep the ``inputs`` diagnostic at WARN.
    reject_hold: float = 10.0
    #: Node-clock time [s] the node started (set by the node): an input never received is
    #: WARN until its timeout from this time, then STALE.
    started: float | None = None

    def __post_init__(self) -> None:
        self.slots = {n: Slot(n, float(self.timeouts.get(n, DEFAULT_TIMEOUTS[n])))
                      for n in ALL_TOPICS}
        #: Heave of the riser top in use [m] (positive up): the z of the ``vessel/offset``
        #: sample :meth:`take` last handed over (held while that input is stale); 0 before
        #: one and while the position source is not ``vessel/offset``.
        self.heave = 0.0
        self._offset_heave = 0.0  # the z of the latest accepted vessel/offset sample

    def set_timeout(self, name: str, timeout: float) -> None:
        """Change the timeout [s] of one input."""
        self.slots[name].timeout = float(timeout)

    # -------------------------------------------------------------- messages
    def offer_message(self, name: str, msg: Any, decode: Callable[[Any], Any],
                      now: float) -> bool:
        """Check the frame and stamp of a received ROS message, decode it, express it in
        ``well`` and :meth:`offer` it; the sample's age counts from its stamp.

        The profile (no header) is only decoded. A rejected message is counted with the
        exact reason (frame, stamp, layout or value).
        """
        frame = None
        sample_time = now
        try:
            if name in STAMPED:
                header = msg.header
                if name not in SENSOR_FRAMED:
                    frame = check_frame(name, str(header.frame_id), self.bounds)
                sample_time = check_stamp(name, stamp_seconds(header), now,
                                          self.slots[name].timeout, self.bounds)
            elif name == "current_profile":
                problem = profile_layout_problem(msg)
                if problem:
                    raise InputRejected(f"current_profile: {problem}")
            raw = decode(msg)
        except InputRejected as exc:
            return self._reject(name, str(exc), now)
        except (ValueError, TypeError, AttributeError, IndexError, OverflowError) as exc:
            return self._reject(name, decode_reason(name, exc), now)
        return self.offer(name, raw, now, frame=frame, sample_time=sample_time)

    def _reject(self, name: str, reason: str, now: float) -> bool:
        slot = self.slots[name]
        slot.rejected += 1
        slot.last_reject_reason = reason
        slot.last_reject = now
        return False

    def offer(self, name: str, raw: Any, now: float, frame: FrameOffset | None = None,
              sample_time: float | None = None) -> bool:
        """Validate ``raw`` for input ``name`` received at node time ``now`` [s].

        ``frame``: the frame ``raw`` is given in (None: ``well``); ``sample_time``: node time
        the sample stands for (its stamp; default ``now``). Returns True when accepted (it
        replaces the slot's value), False when rejected (the reason is kept in the slot and
        counted).
        """
        slot = self.slots[name]
        b = self.bounds
        try:
            if raw is None:
                raise InputRejected(f"{name}: malformed message")
            note = ""
            heave = 0.0
            if name in ("vessel_offset", "vessel_odometry"):  # the bound holds in well
                xy = (float(raw[0]), float(raw[1]))
                _finite(name, *xy)
                value: Any = validate_offset(to_well(name, xy, frame), b)
                if name == "vessel_offset" and len(raw) > 2:  # z: the same in every frame
                    heave = validate_heave(raw[2], b)
            elif name == "vessel_fix":
                value, note = validate_fix(raw, self._heading(now), b)
            elif name == "vessel_imu":
                value = float(raw)
                _finite(name, value)
            elif name in OPERATING_INPUTS:
                value = validate_operating(name, raw, b)
            elif name == "wave":
                value = validate_wave(raw, b)
            elif name == "current":
                value = validate_velocity(name, raw, b.max_current_speed)
            elif name == "wind":
                value = validate_velocity(name, raw, b.max_wind_speed)
            elif name == "current_profile":
                value = validate_profile(raw, b)
            elif name == "measured_joints":
                value = validate_measured_joints(raw, b)
            elif name == "measured_inclinations":
                value = validate_measured_inclinations(raw, b)
            else:  # pragma: no cover - names are fixed
                raise KeyError(name)
            if name in ("wave", "current", "wind"):
                value = to_well(name, value, frame)
        except (InputRejected, TypeError, ValueError, IndexError, OverflowError) as exc:
            slot.rejected += 1
            slot.last_reject_reason = str(exc)
            slot.last_reject = now
            return False
        if name == "vessel_offset":
            self._offset_heave = heave
        slot.value = value
        slot.note = note
        slot.received = now if sample_time is None else sample_time
        slot.pending = True
        slot.accepted += 1
        return True

    def _heading(self, now: float) -> float:
        """The latest ENU yaw [rad] of ``vessel/imu`` (a fix needs it to place the riser top).

        Raises
        ------
        InputRejected
            "no heading": no ``vessel/imu`` yet, or the latest one is stale.
        """
        imu = self.slots["vessel_imu"]
        if imu.value is None:
            raise InputRejected(f"vessel_fix: no heading (no {ALL_TOPICS['vessel_imu']} "
                                f"received)")
        if imu.stale(now):
            raise InputRejected(f"vessel_fix: no heading ({ALL_TOPICS['vessel_imu']} "
                                f"{imu.age(now):.3g} s old, timeout {imu.timeout:g} s)")
        return float(imu.value)

    # -------------------------------------------------------------- which inputs count
    @property
    def position_input(self) -> str:
        """The input the vessel offset comes from (``vessel_offset`` by default)."""
        return POSITION_SOURCES[self.bounds.position_source]

    def in_use(self, name: str) -> bool:
        """Whether the model uses input ``name`` (its staleness and rejections count): every
        input but the position sources not selected (and the heading without a fix)."""
        if name in POSITION_SOURCES.values():
            return name == self.position_input
        if name == "vessel_imu":
            return self.position_input == "vessel_fix"
        return True

    def required(self, name: str) -> bool:
        """Whether never receiving ``name`` is reported (WARN, then STALE)."""
        return (name not in OPTIONAL and name not in OPERATING_INPUTS and name not in MEASURED
                and self.in_use(name))

    def listed(self, name: str) -> bool:
        """Whether ``name`` appears in the ``inputs`` status: the twin's own inputs always,
        a rig input when it is required or has arrived at all."""
        s = self.slots[name]
        return name in TOPICS or self.required(name) or bool(s.accepted or s.rejected)

    def take(self, now: float) -> dict[str, Any]:
        """Inputs for the model: fresh new values only (a stale profile gives an empty table).

        A stale input other than the profile yields nothing, so the model holds its value.
        The selected position source's sample comes as ``vessel_offset`` (and, from
        ``vessel/offset``, its z as :attr:`heave`); the drilling values are left for
        :meth:`take_operating`.
        """
        out: dict[str, Any] = {}
        source = self.position_input
        if source != "vessel_offset":
            self.heave = 0.0
        for name, slot in self.slots.items():
            if name in OPERATING_INPUTS or name in MEASURED or name == "vessel_imu":
                continue
            if name in POSITION_SOURCES.values():
                if slot.pending:
                    slot.pending = False
                    if name == source:
                        out["vessel_offset"] = slot.value
                        if name == "vessel_offset":
                            self.heave = self._offset_heave
                continue
            if name == "current_profile" and slot.stale(now) and slot.value is not None \
                    and len(slot.value):
                slot.value = np.zeros((0, 3))
                out[name] = slot.value
                slot.pending = False
                continue
            if slot.pending:
                out[name] = slot.value
                slot.pending = False
        return out

    def take_operating(self, now: float) -> dict[str, float]:
        """The drilling values that arrived since the last call (validated, newest only)."""
        out: dict[str, float] = {}
        for name in OPERATING_INPUTS:
            slot = self.slots[name]
            if slot.pending:
                out[name] = float(slot.value)
                slot.pending = False
        return out

    def take_measured(self, name: str = "measured_joints") -> tuple[float, Any] | None:
        """(sample time [s], value) of the measured input ``name`` when a sample arrived
        since the last call, else None (the value of ``measured_joints``: {angle name: rad};
        of ``measured_inclinations``: rows (z [m], x, y [rad]))."""
        slot = self.slots[name]
        if not slot.pending:
            return None
        slot.pending = False
        return float(slot.received), slot.value

    def source(self, name: str, now: float) -> str:
        """Where drilling value ``name`` in use comes from: ``parameter`` (never received),
        ``topic`` or ``stale`` (the last good sample, held)."""
        s = self.slots[name]
        if s.received is None:
            return "parameter"
        return "stale" if s.stale(now) else "topic"

    def level(self, now: float) -> int:
        """The level of :meth:`status` alone (0 OK / 1 WARN / 3 STALE), without its text."""
        recent = never = False
        for n, s in self.slots.items():
            if not self.in_use(n):
                continue
            if s.stale(now):
                return 3
            if s.received is None and self.required(n):
                if self.started is not None and now - self.started > s.timeout:
                    return 3
                never = True
            if s.last_reject is not None and now - s.last_reject <= self.reject_hold:
                recent = True
        return 1 if recent or never else 0

    def status(self, now: float) -> tuple[int, str, list[tuple[str, str]]]:
        """(level 0 OK / 1 WARN / 3 STALE, message, key-values) of the ``inputs`` check."""
        stale = [n for n, s in self.slots.items() if s.stale(now) and self.in_use(n)]
        recent = [n for n, s in self.slots.items() if self.in_use(n)
                  and s.last_reject is not None and now - s.last_reject <= self.reject_hold]
        kv: list[tuple[str, str]] = []
        shown = [n for n in self.slots if self.listed(n)]
        if self.bounds.position_source != "offset" or any(n not in TOPICS for n in shown):
            kv.append(("position_source", f"{self.bounds.position_source} "
                                          f"({ALL_TOPICS[self.position_input]})"))
        for n in shown:
            s = self.slots[n]
            age = s.age(now)
            kv += [(f"{n}.age_s", "never" if math.isinf(age) else f"{age:.2f}"),
                   (f"{n}.timeout_s", f"{s.timeout:g}"),
                   (f"{n}.accepted", str(s.accepted)),
                   (f"{n}.rejected", str(s.rejected))]
            if s.last_reject_reason:
                kv.append((f"{n}.last_reject", s.last_reject_reason))
            if s.note and s.received is not None:
                kv.append((f"{n}.note", s.note))
        kv.append(("rejected_total", str(sum(s.rejected for s in self.slots.values()))))
        parts = []
        if stale:
            parts.append("stale (holding last value): " + ", ".join(stale))
        if recent:
            parts.append("rejected recently: " + ", ".join(
                f"{n} ({self.slots[n].last_reject_reason})" for n in recent))
        never = [n for n, s in self.slots.items() if s.received is None and self.required(n)]
        never_stale = [n for n in never if self.started is not None
                       and now - self.started > self.slots[n].timeout]
        for n in never:
            if n in never_stale:
                parts.append(f"no {ALL_TOPICS[n]} received in {self.slots[n].timeout:g} s, "
                             f"using the case value")
            else:
                parts.append(f"no {ALL_TOPICS[n]} received yet, using the case value")
        if not parts:
            parts.append("all inputs fresh")
        unused = [n for n in OPTIONAL if self.slots[n].received is None]
        if unused:
            parts.append("case law for: " + ", ".join(unused))
        return self.level(now), "; ".join(parts), kv
