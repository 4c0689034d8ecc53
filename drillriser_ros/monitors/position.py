"""The riser top's offset in ``well`` from a GNSS fix and a heading (no ROS imports).

Functions of numbers; :mod:`drillriser_ros.messages.conversions` takes the numbers out of the
messages and :class:`~.inputs.InputSet` checks them.

Conventions
-----------
* ``well``: origin at the well centre, x east, y north, z up (REP-103 ENU).
* Vessel frame (REP-103 body frame): x forward, y to port, z up.
* Heading: the ENU yaw of the vessel frame, counter-clockwise from east [rad] (REP-103 /
  REP-145, as in ``sensor_msgs/Imu``); a gyro compass's true heading (clockwise from north)
  is ``yaw = pi/2 - heading``.

    east, north = riser_offset(lat, lon, alt, yaw, well_lat, well_lon, (x, y, z))
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import pymap3d

#: ``sensor_msgs/NavSatStatus`` status values (the message's constants).
STATUS_NO_FIX = -1
STATUS_FIX = 0
#: ``sensor_msgs/NavSatFix`` position covariance types.
COVARIANCE_TYPE_UNKNOWN = 0
COVARIANCE_TYPE_APPROXIMATED = 1
COVARIANCE_TYPE_DIAGONAL_KNOWN = 2
COVARIANCE_TYPE_KNOWN = 3
#: A quaternion whose norm is further than this from 1 is not an orientation [-] (a driver
#: that fills zeros sends norm 0; rounding in a float32 pipeline stays far below).
QUATERNION_NORM_TOLERANCE = 0.1


def yaw_from_quaternion(x: float, y: float, z: float, w: float) -> float:
    """ENU yaw [rad] (counter-clockwise from east, in (-pi, pi]) of a unit quaternion.

    The rotation's z-y-x (yaw, pitch, roll) decomposition; roll and pitch of a vessel do not
    change its heading.

    Raises
    ------
    ValueError
        For a non-finite quaternion or one whose norm is not 1 within
        :data:`QUATERNION_NORM_TOLERANCE`.
    """
    if not all(math.isfinite(v) for v in (x, y, z, w)):
        raise ValueError("orientation quaternion is not finite")
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if abs(n - 1.0) > QUATERNION_NORM_TOLERANCE:
        raise ValueError(f"orientation quaternion has norm {n:.3g}, not 1")
    x, y, z, w = x / n, y / n, z / n, w / n
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def yaw_from_heading(heading_deg: float) -> float:
    """ENU yaw [rad] of a true heading [deg clockwise from north]."""
    return math.remainder(math.radians(90.0 - heading_deg), 2.0 * math.pi)


def heading_from_yaw(yaw: float) -> float:
    """True heading [deg clockwise from north, in [0, 360)] of an ENU yaw [rad]."""
    return (90.0 - math.degrees(yaw)) % 360.0


def lever_arm(arm: Sequence[float], yaw: float) -> tuple[float, float]:
    """The horizontal part (east, north) [m] of a vessel-frame vector ``arm`` (x forward,
    y to port, z up) [m] for a vessel at ENU yaw ``yaw`` [rad]; roll and pitch are ignored
    (a few degrees move the point by arm x angle, centimetres for a lever arm of metres)."""
    c, s = math.cos(yaw), math.sin(yaw)
    ax, ay = float(arm[0]), float(arm[1])
    return c * ax - s * ay, s * ax + c * ay


def geodetic_offset(latitude: float, longitude: float, altitude: float,
                    well_latitude: float, well_longitude: float) -> tuple[float, float]:
    """East and north [m] of a WGS-84 point from the well (local east-north-up,
    :func:`pymap3d.geodetic2enu`).

    The ENU origin is put at the point's own ellipsoidal height above the well, so the
    height of the antenna (and the geoid) does not leak into the horizontal offset.
    """
    h = float(altitude) if math.isfinite(altitude) else 0.0
    e, n, _ = pymap3d.geodetic2enu(float(latitude), float(longitude), h,
                                   float(well_latitude), float(well_longitude), h)
    return float(e), float(n)


def riser_offset(latitude: float, longitude: float, altitude: float, yaw: float,
                 well_latitude: float, well_longitude: float,
                 antenna_to_riser: Sequence[float]) -> tuple[float, float]:
    """The riser top's offset (east, north) [m] from the well centre: the antenna's ENU
    position (:func:`geodetic_offset`) plus the lever arm turned by the heading
    (:func:`lever_arm`)."""
    e, n = geodetic_offset(latitude, longitude, altitude, well_latitude, well_longitude)
    de, dn = lever_arm(antenna_to_riser, yaw)
    return e + de, n + dn


def horizontal_sigma(covariance: Sequence[float], covariance_type: int) -> float | None:
    """Horizontal standard deviation [m] of a NavSatFix position covariance (row-major 3 x 3,
    ENU, [m^2]): the square root of the larger of the east and north variances. None when
    the type is ``COVARIANCE_TYPE_UNKNOWN`` (nothing is known)."""
    if int(covariance_type) == COVARIANCE_TYPE_UNKNOWN:
        return None
    ve, vn = float(covariance[0]), float(covariance[4])
    if not (math.isfinite(ve) and math.isfinite(vn)) or ve < 0 or vn < 0:
        return math.inf
    return math.sqrt(max(ve, vn))
