"""The twin's ROS 2 interface as plain data: every topic, its message type and its QoS.

One table read by the live node (:mod:`drillriser_ros.ros`), the recorder
(:mod:`drillriser_ros.io.mcap`) and the replay (:mod:`drillriser_ros.replay`), so a recording
carries the QoS the node really offers and a replay writes the topics the node publishes.

Nothing here imports rclpy: QoS profiles are mappings with rmw's policy names
(``keep_last``, ``best_effort``, ``transient_local``); :func:`drillriser_ros.ros.qos.rclpy_qos`
turns one into an rclpy ``QoSProfile``. Topic names are relative (resolved in the node's
namespace) except ``/diagnostics``.

    interface.INPUTS["vessel_offset"].name       # "vessel/offset"
    interface.OUTPUTS["markers"].type_name       # "visualization_msgs/msg/MarkerArray"
    interface.topics()                           # {name: Topic} of every topic
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any


def _frozen(d: dict[str, Any]) -> Mapping[str, Any]:
    return MappingProxyType(d)


#: QoS of the twin's sensor-like inputs (rclpy's ``qos_profile_sensor_data``: best effort,
#: keep last 5): a late sample is worth less than the next one.
SENSOR_QOS: Mapping[str, Any] = _frozen({"history": "keep_last", "depth": 5,
                                         "reliability": "best_effort",
                                         "durability": "volatile"})
#: QoS of the twin's state outputs (reliable, keep last 5).
STATE_QOS: Mapping[str, Any] = _frozen({"history": "keep_last", "depth": 5,
                                        "reliability": "reliable", "durability": "volatile"})
#: rclpy's default QoS (reliable, keep last 10): what a topic outside this table is assumed
#: to use when it is recorded without a QoS.
DEFAULT_QOS: Mapping[str, Any] = _frozen({"history": "keep_last", "depth": 10,
                                          "reliability": "reliable", "durability": "volatile"})
#: QoS of latched topics (reliable + transient local).
LATCHED_QOS: Mapping[str, Any] = _frozen({"history": "keep_last", "depth": 1,
                                          "reliability": "reliable",
                                          "durability": "transient_local"})


@dataclass(frozen=True)
class Topic:
    """One topic of the twin."""

    #: Topic name (relative unless it starts with ``/``).
    name: str
    #: Message type ``pkg/msg/Type``.
    type_name: str
    #: QoS profile (rmw policy names, see :data:`SENSOR_QOS`).
    qos: Mapping[str, Any]
    #: What it carries (units in the text).
    doc: str


#: Inputs, by input name, in report order.
INPUTS: Mapping[str, Topic] = _frozen({
    "vessel_offset": Topic("vessel/offset", "geometry_msgs/msg/PointStamped", SENSOR_QOS,
                           "riser top offset from the well centre (x east, y north) [m]"),
    "wave": Topic("sea_state/wave", "geometry_msgs/msg/Vector3Stamped", SENSOR_QOS,
                  "x wave height H [m], y period [s], z direction of travel [deg]"),
    "current": Topic("sea_state/current", "geometry_msgs/msg/Vector3Stamped", SENSOR_QOS,
                     "surface current velocity (x east, y north) [m/s]"),
    "current_profile": Topic("sea_state/current_profile", "std_msgs/msg/Float64MultiArray",
                             SENSOR_QOS,
                             "measured profile rows (depth below surface [m], east, north "
                             "[m/s])"),
    "wind": Topic("sea_state/wind", "geometry_msgs/msg/Vector3Stamped", SENSOR_QOS,
                  "wind velocity at 10 m (x east, y north) [m/s]"),
})

#: Outputs, by output name, in publication order.
OUTPUTS: Mapping[str, Topic] = _frozen({
    "joint_states": Topic("riser/joint_states", "sensor_msgs/msg/JointState", STATE_QOS,
                          "flex-joint inclinations [rad] and moments [N m]"),
    "riser_profile": Topic("riser/profile", "sensor_msgs/msg/PointCloud2", STATE_QOS,
                           "one point per node level of the riser"),
    "drillstring_profile": Topic("drillstring/profile", "sensor_msgs/msg/PointCloud2",
                                 STATE_QOS, "one point per node level of the drillstring"),
    "markers": Topic("riser/markers", "visualization_msgs/msg/MarkerArray", STATE_QOS,
                     "riser, drillstring, contact and vessel markers"),
    "diagnostics": Topic("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", STATE_QOS,
                         "safety alarms and health"),
    "watch_circle": Topic("riser/watch_circle", "visualization_msgs/msg/MarkerArray",
                          STATE_QOS, "yellow and red watch circles, vessel, offset trail "
                          "(monitors/watch_circle.py)"),
    "fatigue": Topic("riser/fatigue", "sensor_msgs/msg/PointCloud2", STATE_QOS,
                     "fatigue damage-rate profile (monitors/fatigue.py)"),
})

#: Input name -> topic name.
INPUT_TOPICS: Mapping[str, str] = _frozen({n: t.name for n, t in INPUTS.items()})
#: Output topic names.
JOINT_TOPIC = OUTPUTS["joint_states"].name
RISER_CLOUD_TOPIC = OUTPUTS["riser_profile"].name
DS_CLOUD_TOPIC = OUTPUTS["drillstring_profile"].name
MARKER_TOPIC = OUTPUTS["markers"].name
DIAG_TOPIC = OUTPUTS["diagnostics"].name


def topics() -> dict[str, Topic]:
    """{topic name: :class:`Topic`} of every topic the node subscribes or publishes."""
    return {t.name: t for t in (*INPUTS.values(), *OUTPUTS.values())}


def input_name(topic: str) -> str | None:
    """The input fed by ``topic`` (exact, with a leading ``/`` or under a namespace), or None."""
    t = topic.strip("/")
    for name, info in INPUTS.items():
        if t == info.name or t.endswith("/" + info.name):
            return name
    return None


def default_qos(topic: str) -> dict[str, Any]:
    """QoS assumed for a topic recorded without one: the table's for the twin's inputs (under
    any namespace), :data:`DEFAULT_QOS` otherwise."""
    name = input_name(topic)
    return dict(INPUTS[name].qos if name is not None else DEFAULT_QOS)
