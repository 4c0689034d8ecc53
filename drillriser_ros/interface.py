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
                           "riser top offset from the well centre (x east, y north) [m]; "
                           "z: its heave from the still-water position [m] (positive up, "
                           "0 when not measured)"),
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

#: Inputs from the rig's own systems, by input name: what the NMEA bridge
#: (``drillriser nmea-bridge``, GNSS and gyro compass) and the WITS bridge
#: (``drillriser wits-bridge``, drilling data acquisition and tensioner load cells) publish,
#: and a DP system's local position. Kept apart from :data:`INPUTS` until the node's input
#: set (monitors/inputs.py) has a slot for each; see docs/rig_integration.md.
#: ``std_msgs/Float64`` for the drilling values: no common_interfaces message carries a
#: hook load, weight on bit, rotary speed or mud density (the units are in the docs).
RIG_INPUTS: Mapping[str, Topic] = _frozen({
    "vessel_fix": Topic("vessel/fix", "sensor_msgs/msg/NavSatFix", SENSOR_QOS,
                        "GNSS antenna position (WGS-84 latitude, longitude [deg], altitude "
                        "[m]), fix status and service, position covariance [m^2] (ENU)"),
    "vessel_imu": Topic("vessel/imu", "sensor_msgs/msg/Imu", SENSOR_QOS,
                        "vessel heading as an ENU orientation (yaw = 90 deg - true heading, "
                        "REP-103 / REP-145), orientation covariance [rad^2]; angular "
                        "velocity and linear acceleration may be marked not provided (-1)"),
    "vessel_odometry": Topic("vessel/odometry", "nav_msgs/msg/Odometry", SENSOR_QOS,
                             "DP system's local vessel position (x east, y north) [m] and "
                             "heading (ENU yaw) in its header frame"),
    "hook_load": Topic("drilling/hook_load", "std_msgs/msg/Float64", SENSOR_QOS,
                       "hook load (WITS 0114, average) [N]"),
    "weight_on_bit": Topic("drilling/weight_on_bit", "std_msgs/msg/Float64", SENSOR_QOS,
                           "weight on bit (WITS 0116, average) [N]"),
    "rotary_speed": Topic("drilling/rotary_speed", "std_msgs/msg/Float64", SENSOR_QOS,
                          "rotary speed (WITS 0120, average) [rev/min]"),
    "mud_density": Topic("drilling/mud_density", "std_msgs/msg/Float64", SENSOR_QOS,
                         "mud density in (WITS 0124) [kg/m^3]"),
    "tensioner_load": Topic("riser/tensioner_load", "std_msgs/msg/Float64", SENSOR_QOS,
                            "riser tensioners' total load (configured WITS item, no standard "
                            "one) [N]"),
})
#: Rig input name -> topic name.
RIG_INPUT_TOPICS: Mapping[str, str] = _frozen({n: t.name for n, t in RIG_INPUTS.items()})

#: Measurements of the riser itself, by input name: what the twin compares its own state
#: with and fits the current to (docs/assimilation.md). Optional: never receiving one is OK.
MEASURED_INPUTS: Mapping[str, Topic] = _frozen({
    "measured_joints": Topic("riser/measured/joint_states", "sensor_msgs/msg/JointState",
                             SENSOR_QOS,
                             "measured flex-joint inclinations [rad] under the names of "
                             "riser/joint_states: upper_flex_joint_x, upper_flex_joint_y, "
                             "lower_flex_joint_x, lower_flex_joint_y (either joint may be "
                             "absent; other names are ignored)"),
    "measured_inclinations": Topic("riser/measured/inclinations", "std_msgs/msg/Float64MultiArray",
                                   SENSOR_QOS,
                                   "inclinometers along the riser: rows (height z of "
                                   "riser/profile [m], inclination x, y [rad]), the layout "
                                   "of sea_state/current_profile (docs/assimilation.md)"),
})
#: Measured input name -> topic name.
MEASURED_INPUT_TOPICS: Mapping[str, str] = _frozen({n: t.name
                                                    for n, t in MEASURED_INPUTS.items()})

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
    "measured_residuals": Topic("riser/measured/residuals", "sensor_msgs/msg/JointState",
                                STATE_QOS, "measured minus modelled flex-joint angle [rad] "
                                "per measured name, one per measured sample taken in (1 Hz at "
                                "most; monitors/assimilation.py)"),
    "current_estimate": Topic("sea_state/current_estimate", "geometry_msgs/msg/Vector3Stamped",
                              STATE_QOS, "surface current fitted to the measured flex-joint "
                              "angles (east, north, 0) [m/s], one per fit "
                              "(docs/assimilation.md)"),
    "current_profile_estimate": Topic("sea_state/current_profile_estimate",
                                      "std_msgs/msg/Float64MultiArray", STATE_QOS,
                                      "the case's current law at the estimated surface "
                                      "velocity, rows (depth [m], east, north [m/s]) as "
                                      "sea_state/current_profile"),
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
    return {t.name: t for t in (*INPUTS.values(), *MEASURED_INPUTS.values(),
                                *OUTPUTS.values())}


def input_name(topic: str) -> str | None:
    """The input fed by ``topic`` (exact, with a leading ``/`` or under a namespace), or None."""
    t = topic.strip("/")
    for name, info in INPUTS.items():
        if t == info.name or t.endswith("/" + info.name):
            return name
    return None


def measured_input_name(topic: str) -> str | None:
    """The measured input fed by ``topic`` (exact, with a leading ``/`` or under a
    namespace), or None."""
    t = topic.strip("/")
    for name, info in MEASURED_INPUTS.items():
        if t == info.name or t.endswith("/" + info.name):
            return name
    return None


def default_qos(topic: str) -> dict[str, Any]:
    """QoS assumed for a topic recorded without one: the table's for the twin's inputs and
    measured inputs (under any namespace), :data:`DEFAULT_QOS` otherwise."""
    name = input_name(topic)
    if name is not None:
        return dict(INPUTS[name].qos)
    measured = measured_input_name(topic)
    return dict(MEASURED_INPUTS[measured].qos if measured is not None else DEFAULT_QOS)
