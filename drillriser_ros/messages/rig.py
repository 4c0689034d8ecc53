"""The rig bridges' records as standard ROS messages (pure conversions, no node).

* :class:`~drillriser_ros.io.nmea.Fix` -> ``sensor_msgs/NavSatFix`` (``vessel/fix``): status
  from the fix quality, service from the constellations, a diagonal ENU position covariance
  of HDOP x UERE (type APPROXIMATED);
* :class:`~drillriser_ros.io.nmea.Heading` -> ``sensor_msgs/Imu`` (``vessel/imu``): the ENU yaw
  as a quaternion (REP-103 / REP-145), yaw variance from the heading accuracy, angular
  velocity and linear acceleration marked not provided (covariance[0] = -1, as the
  sensor_msgs/Imu definition says);
* a WITS value -> ``std_msgs/Float64``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from builtin_interfaces.msg import Time as TimeMsg
from sensor_msgs.msg import Imu, NavSatFix, NavSatStatus
from std_msgs.msg import Float64, Header

from ..io.nmea import Fix, Heading

#: Frame of the GNSS antenna (NavSatFix header.frame_id).
GNSS_FRAME = "gnss_antenna"
#: Frame of the gyro compass / vessel body (Imu header.frame_id; x forward, y port, z up).
VESSEL_FRAME = "vessel"

#: Fix quality -> NavSatStatus status (sensor_msgs/NavSatStatus: SBAS_FIX "with satellite-
#: based augmentation", GBAS_FIX "with ground-based augmentation", as RTK is).
QUALITY_STATUS: Mapping[int, int] = {
    0: NavSatStatus.STATUS_NO_FIX, 1: NavSatStatus.STATUS_FIX,
    2: NavSatStatus.STATUS_SBAS_FIX, 3: NavSatStatus.STATUS_FIX,
    4: NavSatStatus.STATUS_GBAS_FIX, 5: NavSatStatus.STATUS_GBAS_FIX,
    6: NavSatStatus.STATUS_NO_FIX, 7: NavSatStatus.STATUS_NO_FIX,
    8: NavSatStatus.STATUS_NO_FIX, 9: NavSatStatus.STATUS_SBAS_FIX,
}
#: Constellation -> NavSatStatus service bit (QZSS augments GPS; NavIC has no bit).
SYSTEM_SERVICE: Mapping[str, int] = {
    "gps": NavSatStatus.SERVICE_GPS, "qzss": NavSatStatus.SERVICE_GPS,
    "glonass": NavSatStatus.SERVICE_GLONASS, "galileo": NavSatStatus.SERVICE_GALILEO,
    "beidou": NavSatStatus.SERVICE_COMPASS,
}

#: User equivalent range error per fix quality, 1 sigma [m]: the defaults of the ROS
#: nmea_navsat_driver (``epe_quality1`` ... ``epe_quality9``: 4.0 m autonomous, 0.1 m DGPS,
#: 0.02 m RTK fixed, 4.0 m RTK float, 3.0 m SBAS). Horizontal sigma = HDOP x UERE; vertical
#: sigma = 2 x HDOP x UERE (the driver's rule: vertical errors are about twice the horizontal).
DEFAULT_UERE: Mapping[int, float] = {1: 4.0, 2: 0.1, 3: 4.0, 4: 0.02, 5: 4.0, 9: 3.0}
#: HDOP assumed when a sentence gives none [-] (a poor geometry: better too large than small).
DEFAULT_HDOP = 5.0
#: Heading accuracy of the gyro compass, 1 sigma [deg]. IMO Resolution A.424(XI) allows a
#: settle-point error of +-0.75 deg x sec(latitude); DP gyro compasses do about 0.1 deg.
DEFAULT_HEADING_SIGMA_DEG = 0.75
#: Variance given to roll and pitch, which a heading sentence does not measure [rad^2]:
#: so large that a filter ignores them (-1 would mark the whole orientation not provided).
UNMEASURED_ANGLE_VARIANCE = 1.0e6


def stamp_msg(t: float) -> TimeMsg:
    """A builtin_interfaces/Time of ``t`` seconds (ROS time)."""
    sec = math.floor(t)
    nsec = min(int(round((t - sec) * 1e9)), 999_999_999)
    return TimeMsg(sec=int(sec), nanosec=nsec)


def service_bits(systems: tuple[str, ...]) -> int:
    """NavSatStatus service bits of the constellations used."""
    bits = 0
    for s in systems:
        bits |= SYSTEM_SERVICE.get(s, 0)
    return bits


def navsat_fix(fix: Fix, stamp: TimeMsg, frame_id: str = GNSS_FRAME,
               uere: Mapping[int, float] = DEFAULT_UERE) -> NavSatFix:
    """``vessel/fix`` of a GGA/GNS fix. Without a fix the status is STATUS_NO_FIX, the
    position NaN where the sentence left it empty and the covariance type UNKNOWN."""
    msg = NavSatFix()
    msg.header = Header(stamp=stamp, frame_id=frame_id)
    msg.status.status = QUALITY_STATUS.get(fix.quality, NavSatStatus.STATUS_NO_FIX) \
        if fix.has_fix else NavSatStatus.STATUS_NO_FIX
    msg.status.service = service_bits(fix.systems)
    msg.latitude = float(fix.latitude)
    msg.longitude = float(fix.longitude)
    msg.altitude = float(fix.altitude)
    e = uere.get(fix.quality)
    if fix.has_fix and e is not None:
        hdop = fix.hdop if math.isfinite(fix.hdop) and fix.hdop > 0 else DEFAULT_HDOP
        h = (hdop * e) ** 2
        msg.position_covariance = [h, 0.0, 0.0, 0.0, h, 0.0, 0.0, 0.0, 4.0 * h]
        msg.position_covariance_type = NavSatFix.COVARIANCE_TYPE_APPROXIMATED
    else:
        msg.position_covariance_type = NavSatFix.COVARIANCE_TYPE_UNKNOWN
    return msg


def heading_imu(heading: Heading, stamp: TimeMsg, frame_id: str = VESSEL_FRAME,
                sigma_deg: float = DEFAULT_HEADING_SIGMA_DEG) -> Imu:
    """``vessel/imu`` of a true heading: orientation = rotation about z by the ENU yaw."""
    msg = Imu()
    msg.header = Header(stamp=stamp, frame_id=frame_id)
    half = 0.5 * heading.yaw
    msg.orientation.x = 0.0
    msg.orientation.y = 0.0
    msg.orientation.z = math.sin(half)
    msg.orientation.w = math.cos(half)
    u = UNMEASURED_ANGLE_VARIANCE
    msg.orientation_covariance = [u, 0.0, 0.0, 0.0, u, 0.0, 0.0, 0.0,
                                  math.radians(sigma_deg) ** 2]
    msg.angular_velocity_covariance = [-1.0] + [0.0] * 8
    msg.linear_acceleration_covariance = [-1.0] + [0.0] * 8
    return msg


def yaw_of(msg: Imu) -> float:
    """ENU yaw [rad] of an Imu orientation (rotation about z)."""
    q = msg.orientation
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def float64(value: float) -> Float64:
    """std_msgs/Float64 of a value."""
    return Float64(data=float(value))
