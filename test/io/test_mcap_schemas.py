"""ros2msg definition texts: complete (every referenced type defined), rosbag2 layout."""

import pytest

from drillriser_ros.io.mcap import schemas as ms

pytestmark = pytest.mark.io

#: Every type the twin logs (inputs and outputs), plus types with fixed arrays and constants.
TYPES = ["geometry_msgs/msg/PointStamped", "geometry_msgs/msg/Vector3Stamped",
         "std_msgs/msg/Float64MultiArray", "sensor_msgs/msg/JointState",
         "sensor_msgs/msg/PointCloud2", "visualization_msgs/msg/MarkerArray",
         "diagnostic_msgs/msg/DiagnosticArray", "sensor_msgs/msg/Imu",
         "rosgraph_msgs/msg/Clock"]


@pytest.mark.parametrize("name", TYPES)
def test_definition_is_complete(name):
    text = ms.definition_text(name)
    ms.check_definition(name, text)  # strict: raises on any missing type
    sections = ms.split_definition(name, text)
    assert next(iter(sections)) == name
    # every section after the first is introduced by the separator and a MSG: line
    assert text.count(ms.SEPARATOR + "\nMSG: ") == len(sections) - 1
    assert all(k.count("/msg/") == 1 for k in sections)


def test_point_stamped_layout():
    text = ms.definition_text("geometry_msgs/PointStamped")
    assert text.startswith(ms.msg_text("geometry_msgs/msg/PointStamped"))
    assert list(ms.split_definition("geometry_msgs/msg/PointStamped", text)) == [
        "geometry_msgs/msg/PointStamped", "std_msgs/msg/Header", "builtin_interfaces/msg/Time",
        "geometry_msgs/msg/Point"]


def test_strict_check_catches_a_missing_dependency():
    name = "geometry_msgs/msg/PointStamped"
    text = ms.definition_text(name)
    cut = text[:text.index(ms.SEPARATOR + "\nMSG: builtin_interfaces/msg/Time")]
    rest = text[text.index(ms.SEPARATOR + "\nMSG: geometry_msgs/msg/Point"):]
    assert ms.missing_types(name, cut + rest) == ["builtin_interfaces/msg/Time"]
    with pytest.raises(ms.SchemaError, match="builtin_interfaces/msg/Time"):
        ms.check_definition(name, cut + rest)


def test_field_type_parsing():
    text = ("# comment Foo bar\nHeader header\nint32 A=1\nstring<=8 s\nPoint[] pts\n"
            "other_pkg/Thing[<=3] t  # trailing\nfloat64[9] cov\nbyte b 0\n")
    assert ms.field_types(text, "geometry_msgs") == [
        "std_msgs/msg/Header", "geometry_msgs/msg/Point", "other_pkg/msg/Thing"]


def test_names():
    from geometry_msgs.msg import PointStamped

    assert ms.type_name_of(PointStamped) == "geometry_msgs/msg/PointStamped"
    assert ms.type_name_of(PointStamped()) == "geometry_msgs/msg/PointStamped"
    assert ms.full_name("std_msgs/Header") == "std_msgs/msg/Header"
    with pytest.raises(ms.SchemaError):
        ms.split_type("no_slash")
    with pytest.raises(ms.SchemaError, match="not found"):
        ms.msg_file("std_msgs/msg/DoesNotExist")


def test_compiled_cdr_matches_the_schema_driven_encoder():
    """mcap_cdr (fast path) gives the same bytes as mcap_ros2's encoder driven by the schema
    text, and rclpy reads them back equal, for many message shapes."""
    from geometry_msgs.msg import Point32, PolygonStamped
    from rclpy.serialization import deserialize_message
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import CameraInfo, JointState, NavSatFix
    from std_msgs.msg import Bool, Empty, Int8MultiArray, String

    from drillriser_ros.io.mcap import cdr as mcap_cdr
    from drillriser_ros.io.mcap.cdr import cdr_encoder

    ci = CameraInfo()
    ci.d, ci.distortion_model = [1.0, 2.0], "plumb_bob"
    ci.k[2] = 3.0
    poly = PolygonStamped()
    poly.polygon.points = [Point32(x=1.0, y=2.0, z=3.0)] * 3
    js = JointState()
    js.name, js.position = ["a", "bb", "ccc"], [1.0]
    msgs = [NavSatFix(), ci, Clock(), Empty(), String(data="héllo"), Bool(data=True), poly,
            Int8MultiArray(data=[-1, 2, 3]), js]
    for m in msgs:
        fast = mcap_cdr.encode(m)
        assert fast == cdr_encoder(ms.type_name_of(m))(m), type(m).__name__
        assert deserialize_message(fast, type(m)) == m
