"""The interface's plain-data QoS profiles as rclpy ``QoSProfile`` objects.

:mod:`drillriser_ros.interface` keeps QoS as mappings (no rclpy); this is the one place that
turns them into rclpy profiles, for the node's publishers and subscriptions and for playback.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from rclpy.duration import Duration
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    LivelinessPolicy,
    QoSProfile,
    ReliabilityPolicy,
)

from .. import interface
from ..io.mcap.qos import INFINITE_DURATION


def rclpy_qos(profile: Mapping[str, Any]) -> QoSProfile:
    """An rclpy QoSProfile from one profile mapping (infinite durations left unspecified)."""

    def dur(value: Any) -> Duration:
        if not isinstance(value, Mapping):
            return Duration()
        sec, nsec = int(value.get("sec", 0)), int(value.get("nsec", 0))
        if (sec, nsec) == INFINITE_DURATION or sec >= 2**31 - 1:
            return Duration()
        return Duration(seconds=sec, nanoseconds=nsec)

    def pol(enum: Any, value: Any, default: Any) -> Any:
        try:
            return enum[str(value).upper()]
        except KeyError:
            return default

    history = pol(HistoryPolicy, profile.get("history", "keep_last"), HistoryPolicy.KEEP_LAST)
    if history not in (HistoryPolicy.KEEP_LAST, HistoryPolicy.KEEP_ALL):
        history = HistoryPolicy.KEEP_LAST
    depth = max(int(profile.get("depth", 10) or 10), 1)
    return QoSProfile(
        history=history, depth=depth,
        reliability=pol(ReliabilityPolicy, profile.get("reliability"),
                        ReliabilityPolicy.RELIABLE),
        durability=pol(DurabilityPolicy, profile.get("durability"), DurabilityPolicy.VOLATILE),
        deadline=dur(profile.get("deadline")), lifespan=dur(profile.get("lifespan")),
        liveliness=pol(LivelinessPolicy, profile.get("liveliness"),
                       LivelinessPolicy.SYSTEM_DEFAULT),
        liveliness_lease_duration=dur(profile.get("liveliness_lease_duration")),
        avoid_ros_namespace_conventions=bool(profile.get("avoid_ros_namespace_conventions",
                                                         False)))


#: The state outputs' QoS (:data:`drillriser_ros.interface.STATE_QOS`) for rclpy.
STATE_QOS = rclpy_qos(interface.STATE_QOS)
#: The inputs' QoS (:data:`drillriser_ros.interface.SENSOR_QOS`) for rclpy.
SENSOR_QOS = rclpy_qos(interface.SENSOR_QOS)
