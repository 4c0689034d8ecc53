"""QoS of recorded channels: the ``offered_qos_profiles`` text rosbag2 writes and reads.

A profile is a mapping with rmw's policy names (``keep_last``, ``best_effort``,
``transient_local``, ``automatic``) and ``{sec, nsec}`` durations, as in
:mod:`drillriser_ros.interface`; an rclpy ``QoSProfile`` is accepted too (read by attribute).
Turning a profile into an rclpy ``QoSProfile`` is :func:`drillriser_ros.ros.qos.rclpy_qos`
(this module imports no ROS).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..safe_yaml import loads  # the strict reader of user YAML (a recording is user input)

#: RMW_DURATION_INFINITE as rosbag2 writes it: {sec: 9223372036, nsec: 854775807}.
INFINITE_DURATION = (9223372036, 854775807)


def _policy_name(value: Any) -> str:
    name = getattr(value, "name", value)
    return str(name).lower()


def _duration(value: Any) -> tuple[int, int]:
    """(sec, nsec) of an rclpy Duration, nanoseconds int, (sec, nsec) or {sec, nsec}.

    0 (rclpy's "unspecified" default) is written as infinite: that is what the RMW reports as
    the offered QoS of such a publisher, and what ``ros2 bag record`` stores.
    """
    if value is None:
        return INFINITE_DURATION
    if isinstance(value, Mapping):
        sec, nsec = int(value["sec"]), int(value["nsec"])
    elif isinstance(value, tuple):
        sec, nsec = int(value[0]), int(value[1])
    else:
        ns = int(getattr(value, "nanoseconds", value))
        sec, nsec = divmod(ns, 1_000_000_000)
    if sec == 0 and nsec == 0:
        return INFINITE_DURATION
    return sec, nsec


def qos_dict(qos: Any = None) -> dict[str, Any]:
    """The nine QoS entries rosbag2 records, from an rclpy QoSProfile or a partial mapping.

    Names follow rmw's strings (``keep_last``, ``best_effort``, ``transient_local``,
    ``automatic``); durations are ``{sec, nsec}``. Missing entries take rclpy's defaults
    (keep last 10, reliable, volatile, automatic liveliness, infinite durations).
    """
    src: Mapping[str, Any]
    if qos is None:
        src = {}
    elif isinstance(qos, Mapping):
        src = qos
    else:
        src = {k: getattr(qos, k) for k in (
            "history", "depth", "reliability", "durability", "deadline", "lifespan",
            "liveliness", "liveliness_lease_duration", "avoid_ros_namespace_conventions")}
    history = _policy_name(src.get("history", "keep_last"))
    liveliness = _policy_name(src.get("liveliness", "automatic"))
    if liveliness == "system_default":  # what Fast DDS / rmw resolve it to
        liveliness = "automatic"
    out: dict[str, Any] = {
        "history": history,
        "depth": int(src.get("depth", 10)),
        "reliability": _policy_name(src.get("reliability", "reliable")),
        "durability": _policy_name(src.get("durability", "volatile")),
    }
    for key in ("deadline", "lifespan"):
        sec, nsec = _duration(src.get(key))
        out[key] = {"sec": sec, "nsec": nsec}
    out["liveliness"] = liveliness
    sec, nsec = _duration(src.get("liveliness_lease_duration"))
    out["liveliness_lease_duration"] = {"sec": sec, "nsec": nsec}
    out["avoid_ros_namespace_conventions"] = bool(src.get("avoid_ros_namespace_conventions",
                                                          False))
    return out


def qos_yaml(qos: Any = None) -> str:
    """``offered_qos_profiles`` text: a YAML list of one profile, as rosbag2 (Jazzy) writes."""
    d = qos_dict(qos)
    lines = []
    first = True
    for key, value in d.items():
        lead = "- " if first else "  "
        first = False
        if isinstance(value, dict):
            lines.append(f"{lead}{key}:")
            lines.append(f"    sec: {value['sec']}")
            lines.append(f"    nsec: {value['nsec']}")
        elif isinstance(value, bool):
            lines.append(f"{lead}{key}: {'true' if value else 'false'}")
        else:
            lines.append(f"{lead}{key}: {value}")
    return "\n".join(lines) + "\n"


def parse_qos_yaml(text: str) -> list[dict[str, Any]]:
    """The profiles of an ``offered_qos_profiles`` text (empty list for empty text).

    Accepts rosbag2's two spellings: policy names (version >= 9) and integers (older).
    """
    if not text or not text.strip():
        return []
    data = loads(text, "offered_qos_profiles")
    if isinstance(data, dict):
        data = [data]
    if not isinstance(data, list):
        raise ValueError("offered_qos_profiles is not a YAML list")
    ints = {"history": {0: "system_default", 1: "keep_last", 2: "keep_all"},
            "reliability": {0: "system_default", 1: "reliable", 2: "best_effort"},
            "durability": {0: "system_default", 1: "transient_local", 2: "volatile"},
            "liveliness": {0: "system_default", 1: "automatic", 3: "manual_by_topic"}}
    out = []
    for item in data:
        prof = dict(item)
        for key, table in ints.items():
            if isinstance(prof.get(key), int):
                prof[key] = table.get(prof[key], "unknown")
        out.append(prof)
    return out

