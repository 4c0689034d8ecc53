"""The interface table (plain data) is what the node, the recorder and the replay use."""

from __future__ import annotations

from rclpy.qos import (
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
)

from drillriser_ros import interface
from drillriser_ros.io.mcap.log import twin_topics
from drillriser_ros.io.mcap.qos import qos_yaml
from drillriser_ros.io.mcap.schemas import type_name_of
from drillriser_ros.monitors.inputs import TOPICS
from drillriser_ros.ros import node
from drillriser_ros.ros.qos import SENSOR_QOS, STATE_QOS, rclpy_qos


def test_plain_qos_becomes_the_profiles_the_node_used_before():
    """Exact equality of every policy with the rclpy profiles of release f0ae72f."""
    assert SENSOR_QOS == qos_profile_sensor_data
    assert STATE_QOS == QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=5,
                                   reliability=ReliabilityPolicy.RELIABLE)


def test_node_types_and_topics_agree_with_the_table():
    assert dict(TOPICS) == {n: t.name for n, t in interface.INPUTS.items()}
    for name, cls in node.INPUT_TYPES.items():
        assert type_name_of(cls) == interface.INPUTS[name].type_name
    published = {node.JOINT_TOPIC, node.RISER_CLOUD_TOPIC, node.DS_CLOUD_TOPIC,
                 node.MARKER_TOPIC, node.DIAG_TOPIC}
    assert published <= {t.name for t in interface.OUTPUTS.values()}


def test_recorded_qos_text_is_the_rclpy_profiles_text():
    """The channels' offered_qos_profiles are those of the node's real rclpy profiles."""
    for topic, (_, qos) in twin_topics().items():
        assert qos_yaml(qos) == qos_yaml(rclpy_qos(qos)), topic
    assert qos_yaml(twin_topics()["vessel/offset"][1]) == qos_yaml(qos_profile_sensor_data)


def test_topic_lookup_and_default_qos():
    assert interface.input_name("/rig/vessel/offset") == "vessel_offset"
    assert interface.input_name("vessel/offsets") is None
    assert interface.default_qos("/ns/sea_state/wave")["reliability"] == "best_effort"
    assert interface.default_qos("/other")["depth"] == 10
