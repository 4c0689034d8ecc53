"""Vectorised output messages: drafts built from arrays encode to exactly the bytes of the
rclpy messages, and to exactly the bytes the per-field encoder wrote before (release f0ae72f).

The snapshots are closed-form arrays (no engine), so the recorded hashes depend only on the
conversions and the CDR encoder, not on the physics.
"""

from __future__ import annotations

import hashlib
import math

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker

from drillriser_ros.engine.postpro import PipeResponse, Snapshot
from drillriser_ros.io.mcap import schemas
from drillriser_ros.io.mcap.cdr import cdr_encoder, encode
from drillriser_ros.io.mcap.drafts import Draft, PackedStructs
from drillriser_ros.messages import conversions as conv

pytestmark = pytest.mark.io

#: sha256 (first 16 hex digits) of ``encode(conv.<output>(...))`` computed with the
#: per-point, per-field code of release f0ae72f (rclpy Point / ColorRGBA objects,
#: ``struct.pack`` per sequence) for the snapshots of :func:`_snapshot`.
RECORDED = {
    "full/joint_state": "f80d40fb145def25",
    "full/riser_cloud": "dfabc4ce7ad15c7c",
    "full/drillstring_cloud": "3b3fd428bda42bce",
    "full/markers": "45acfb5ae457da16",
    "no_ds/joint_state": "f80d40fb145def25",
    "no_ds/riser_cloud": "dfabc4ce7ad15c7c",
    "no_ds/drillstring_cloud": "bc24422aaed6312f",
    "no_ds/markers": "dff95ef3f223c247",
    "no_contact/joint_state": "f80d40fb145def25",
    "no_contact/riser_cloud": "5be06b4bfe015d9c",
    "no_contact/drillstring_cloud": "336ecec8dc6429fd",
    "no_contact/markers": "46b0eab7d57522d5",
}
CASES = {"full": {}, "no_ds": {"drillstring": False}, "no_contact": {"contact": False}}
ALLOWABLE = 4.0e8  # [Pa]
HDR = conv.header(Time(sec=1_700_000_123, nanosec=400_000_000), "well")


def _pipe(z: np.ndarray, scale: float) -> PipeResponse:
    s = np.sin(np.pi * z / z[-1])
    pos = scale * np.column_stack([s, 0.3 * s * np.cos(3 * z / z[-1])])
    slope = np.gradient(pos, z, axis=0)
    moment = 1e5 * scale * np.column_stack([s, -0.2 * s])
    te = 1e6 * (1.0 + z / z[-1])
    vm = 1e8 * (0.2 + 1.2 * s ** 2)  # crosses the 0.8 and 1.0 utilisation bands
    return PipeResponse(pos, slope, moment, 0.1 * moment, te, 0.9 * te, vm)


def _snapshot(drillstring: bool = True, contact: bool = True, n: int = 201,
              depth: float = 2000.0) -> Snapshot:
    z = np.linspace(0.0, depth, n)
    cf = np.where((np.arange(n) % 3 == 0) & contact, 1e3 * (1 + np.arange(n) / n), 0.0)
    r = _pipe(z, 12.5)
    d = _pipe(z, 12.0) if drillstring else None
    return Snapshot(123.4, z, r, d, cf, np.zeros((n, 2)), r.slope[-1].copy(),
                    r.slope[0].copy(), 2.5e5, 1.3e5, np.array([21.0, -3.5]))


def _drafts(snap: Snapshot) -> dict[str, Draft]:
    return {"joint_state": conv.joint_state_draft(snap, HDR),
            "riser_cloud": conv.riser_cloud_draft(snap, HDR, ALLOWABLE),
            "drillstring_cloud": conv.drillstring_cloud_draft(snap, HDR, ALLOWABLE),
            "markers": conv.markers_draft(snap, HDR, 10.0, ALLOWABLE)}


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()[:16]


@pytest.mark.parametrize("label", list(CASES))
def test_drafts_encode_to_the_recorded_bytes_of_the_per_field_path(label):
    """Exact: the draft (arrays), the rclpy message it makes, and the old per-point code all
    give one byte string; mcap_ros2's schema-driven encoder (independent) agrees."""
    snap = _snapshot(**CASES[label])
    for name, draft in _drafts(snap).items():
        fast = encode(draft)
        msg = draft.to_msg()
        assert _sha(fast) == RECORDED[f"{label}/{name}"], name
        assert encode(msg) == fast, name
        assert cdr_encoder(schemas.type_name_of(msg))(msg) == fast, name


def test_rclpy_reads_packed_markers_back_equal():
    """rclpy's own deserialiser decodes the packed bytes into the message to_msg() builds
    (float32 colours compared after the same rounding)."""
    from rclpy.serialization import deserialize_message
    from visualization_msgs.msg import MarkerArray

    draft = conv.markers_draft(_snapshot(), HDR, 10.0, ALLOWABLE)
    back = deserialize_message(encode(draft), MarkerArray)
    riser = draft.markers[0]
    got = np.array([[p.x, p.y, p.z] for p in back.markers[0].points])
    np.testing.assert_array_equal(got, riser.points.array)
    rgba = np.array([[c.r, c.g, c.b, c.a] for c in back.markers[0].colors])
    np.testing.assert_array_equal(rgba, riser.colors.array.astype(np.float32))
    assert [m.ns for m in back.markers] == ["riser", "drillstring", "contact", "vessel"]


def test_packed_structs_behave_as_a_sequence_of_messages():
    xyz = np.arange(12.0).reshape(4, 3)
    pts = PackedStructs(Point, xyz)
    assert len(pts) == 4 and pts[1] == Point(x=3.0, y=4.0, z=5.0)
    assert list(pts)[-1] == Point(x=9.0, y=10.0, z=11.0) and pts[1:3] == list(pts)[1:3]
    assert pts == [Point(x=a, y=b, z=c) for a, b, c in xyz]
    m = Draft(Marker, points=pts).to_msg()
    assert isinstance(m.points, list) and m.points[2] == Point(x=6.0, y=7.0, z=8.0)
    with pytest.raises(ValueError, match=r"\[n, 3\]"):
        PackedStructs(Point, np.zeros((2, 4)))
    with pytest.raises(TypeError, match="all float"):
        PackedStructs(Marker, np.zeros((2, 3)))
    with pytest.raises(AttributeError, match="no field"):
        Draft(Marker, nonsense=1)


@pytest.mark.parametrize("cls_name", ["Point", "Vector3", "ColorRGBA", "Quaternion"])
def test_packed_elements_are_the_messages_their_constructor_makes(cls_name):
    """Elements made by filling the slots equal, print and serialise like the constructor's,
    take later field writes the same way, and keep the class's field checking."""
    import geometry_msgs.msg as gm
    import std_msgs.msg as sm
    from rclpy.serialization import serialize_message

    from drillriser_ros.io.mcap.drafts import _direct_maker

    cls = getattr(gm, cls_name, None) or getattr(sm, cls_name)
    assert _direct_maker(cls) is not None
    names = list(cls.get_fields_and_field_types())
    rows = np.random.default_rng(7).normal(size=(5, len(names))) * 1e3
    made = list(PackedStructs(cls, rows))
    built = [cls(**dict(zip(names, r, strict=True))) for r in rows.tolist()]
    for a, b in zip(made, built, strict=True):
        assert a == b and repr(a) == repr(b)
        assert serialize_message(a) == serialize_message(b)
        assert a._check_fields == b._check_fields
    setattr(made[0], names[0], 2.5)
    setattr(built[0], names[0], 2.5)
    assert made[0] == built[0]


def test_packed_elements_of_an_unknown_layout_use_the_constructor():
    from drillriser_ros.io.mcap.drafts import _direct_maker

    class Plain:  # all-float fields, but not laid out in rosidl's slots
        def __init__(self, x: float = 0.0, y: float = 0.0) -> None:
            self.x, self.y = x, y

        @staticmethod
        def get_fields_and_field_types() -> dict[str, str]:
            return {"x": "double", "y": "double"}

    assert _direct_maker(Plain) is None
    (p,) = list(PackedStructs(Plain, np.array([[1.0, 2.0]])))
    assert (p.x, p.y) == (1.0, 2.0)


def test_a_packed_sequence_of_the_wrong_type_is_refused():
    from drillriser_ros.io.mcap.cdr import CdrError

    m = Draft(Marker, points=PackedStructs(ColorRGBA, np.zeros((2, 4))))
    with pytest.raises(CdrError, match="ColorRGBA"):
        encode(m)


def test_empty_packed_sequence_matches_an_empty_list():
    a = Draft(Marker, points=PackedStructs(Point, np.zeros((0, 3))))
    assert encode(a) == encode(Marker())


def test_a_value_that_does_not_pack_is_converted_as_by_the_per_field_path():
    """A float given to an integer field of a fixed-size sub-message (Duration) takes the
    per-field path, which converts it with int() as before."""
    from builtin_interfaces.msg import Duration

    a = Draft(Marker, lifetime=Draft(Duration, sec=2.0, nanosec=5))
    assert encode(a) == encode(Marker(lifetime=Duration(sec=2, nanosec=5)))


def test_rosbags_decodes_the_packed_markers():
    """rosbags (an independent CDR decoder, types from the schema text) reads the points."""
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    draft = conv.markers_draft(_snapshot(), HDR, 10.0, ALLOWABLE)
    back = store.deserialize_cdr(encode(draft), "visualization_msgs/msg/MarkerArray")
    got = np.array([[p.x, p.y, p.z] for p in back.markers[2].points])
    np.testing.assert_array_equal(got, draft.markers[2].points.array)
    assert back.markers[3].pose.position.x == draft.markers[3].pose.position.x


def test_diagnostics_draft_encodes_like_the_rclpy_message():
    """/diagnostics with key/value pairs kept as tuples (Rows): the bytes of the rclpy
    DiagnosticArray, and the same message back from to_msg()."""
    from diagnostic_msgs.msg import KeyValue

    from drillriser_ros.io.mcap.drafts import Rows
    from drillriser_ros.monitors.diagnostics import Status

    statuses = [Status("drillriser: upper flex joint", 2, "8.1 deg > 4 deg", "rig",
                       (("value", "0.141"), ("limit", "0.0698"), ("unit", "rad"))),
                Status("drillriser: inputs", 0, "héllo", "rig", ())]
    draft = conv.diagnostic_array_draft(statuses, HDR)
    msg = conv.diagnostic_array(statuses, HDR)
    assert encode(draft) == encode(msg) == cdr_encoder(schemas.type_name_of(msg))(msg)
    assert draft.to_msg() == msg
    rows = Rows(KeyValue, (("a", "1"), ("b", "2")))
    assert len(rows) == 2 and rows[1] == KeyValue(key="b", value="2")
    assert list(rows) == [KeyValue(key="a", value="1"), KeyValue(key="b", value="2")]


@pytest.mark.parametrize("trail", [0, 1, 3])
def test_watch_circle_draft_encodes_like_the_rclpy_message(trail):
    """riser/watch_circle as a draft (what the replay writes): the bytes of the MarkerArray
    the node publishes, with no trail (DELETE), one point (DELETE) and three; mcap_ros2's
    schema-driven encoder agrees."""
    from drillriser_ros.messages.watch_circle import (
        watch_circle_markers,
        watch_circle_markers_draft,
    )

    class Circle:
        headings = np.linspace(0.0, 2 * np.pi, 36, endpoint=False)
        drilling = 50.0 + 10.0 * np.sin(headings)
        red = 250.0 + 30.0 * np.cos(headings)
        # sectors, one across 0 deg: the labels' text markers are in the bytes too
        drilling_governing = ("stroke",) * 5 + ("riser_von_mises",) * 28 + ("stroke",) * 3
        non_drilling_governing = ("lower_flex_joint_mean_angle",) * 36

    points = [(0.0, 0.0), (1.5, 2.5), (3.0, 4.0)][:trail]
    draft = watch_circle_markers_draft(Circle, (3.0, 4.0), points, HDR, 2000.0)
    msg = watch_circle_markers(Circle, (3.0, 4.0), points, HDR, 2000.0)
    assert encode(draft) == encode(msg) == cdr_encoder(schemas.type_name_of(msg))(msg)
    assert draft.to_msg() == msg


def test_a_template_renders_the_bytes_of_encoding_the_whole_message():
    """Marked fields replaced in place give the bytes of the message with the new values; a
    value of another encoded size is refused (the caller makes a new template)."""
    from sensor_msgs.msg import JointState

    from drillriser_ros.io.mcap.cdr import LayoutChanged, Template
    from drillriser_ros.io.mcap.drafts import Mark

    def draft(hdr, pos, marked):
        m = (lambda k, v: Mark(k, v)) if marked else (lambda k, v: v)
        return Draft(JointState, header=m("header", hdr), name=["a", "bb", "ccc"],
                     position=m("position", pos), effort=[1.0, 2.0, 3.0])

    t = Template(draft(HDR, [0.0, 0.0, 0.0], True))
    assert t.names == {"header", "position"}
    assert t.base == encode(draft(HDR, [0.0, 0.0, 0.0], False))
    hdr = conv.header(Time(sec=7, nanosec=999_999_999), "well")
    pos = [0.1, -2.5e-3, 3.0]
    assert t.render({"header": hdr, "position": pos}) == encode(draft(hdr, pos, False).to_msg())
    with pytest.raises(LayoutChanged, match="position"):
        t.render({"header": hdr, "position": [1.0]})
    with pytest.raises(LayoutChanged, match="header"):
        t.render({"header": conv.header(Time(sec=7), "other"), "position": pos})


def test_replay_outputs_from_templates_are_the_bytes_of_the_messages():
    """The replay's publications (templates per layout: contact points come and go, the
    drillstring too) are byte for byte the rclpy messages of the node's conversions."""
    import dataclasses

    from drillriser_ros.case.schema import Case
    from drillriser_ros.interface import (
        DS_CLOUD_TOPIC,
        JOINT_TOPIC,
        MARKER_TOPIC,
        RISER_CLOUD_TOPIC,
    )
    from drillriser_ros.monitors import params as prm
    from drillriser_ros.replay import ReplaySettings
    from drillriser_ros.replay.outputs import Outputs

    class Logger:
        def __init__(self):
            self.data = {}

        def log(self, topic, data, stamp, publish_time=None):
            self.data[topic] = data

    logger = Logger()
    out = Outputs(logger, Case(), ReplaySettings(), prm.defaults(), "riser", "drillriser")
    out.allowable = ALLOWABLE
    labels = ["full", "full", "no_contact", "full", "no_ds", "no_contact", "full"]
    for i, label in enumerate(labels):
        snap = _snapshot(**CASES[label])
        scale = 1.0 + 0.1 * i  # new values in the same layout
        snap = dataclasses.replace(
            snap, vessel_offset=scale * snap.vessel_offset,
            riser=dataclasses.replace(snap.riser, position=scale * snap.riser.position,
                                      von_mises=scale * snap.riser.von_mises))
        stamp = 1_700_000_000_000_000_000 + 100_000_000 * i
        out.publish(snap, stamp, [], list, 0.1 * i)
        sec, nsec = divmod(stamp, 1_000_000_000)
        hdr = conv.header(Time(sec=sec, nanosec=nsec), "well")
        want = {JOINT_TOPIC: conv.joint_state(snap, hdr),
                RISER_CLOUD_TOPIC: conv.riser_cloud(snap, hdr, ALLOWABLE),
                MARKER_TOPIC: conv.markers(snap, hdr, 10.0, ALLOWABLE)}
        if snap.drillstring is not None:
            want[DS_CLOUD_TOPIC] = conv.drillstring_cloud(snap, hdr, ALLOWABLE)
        for topic, msg in want.items():
            assert logger.data.pop(topic) == encode(msg), (i, topic)
    assert out.templates.made == 4 + 1 + 1  # full: 4 topics; no contact, no drillstring: markers


def test_watch_circle_markers_name_the_governing_check_per_sector():
    """One TEXT_VIEW_FACING marker per sector of equal governing check (the run across
    0 deg is one sector), on its circle at the sector's middle, after a DELETEALL of the
    namespace; the draft gives the message's bytes."""
    from drillriser_ros.messages.watch_circle import (
        RED,
        YELLOW,
        watch_circle_markers,
        watch_circle_markers_draft,
    )

    class Circle:
        headings = np.linspace(0.0, 2 * np.pi, 12, endpoint=False)
        drilling = np.full(12, 50.0)
        red = np.full(12, 200.0)
        # yellow: stroke at 330 and 0 deg, von Mises 30..300 deg; red: one check all round
        drilling_governing = ("stroke",) + ("riser_von_mises",) * 10 + ("stroke",)
        non_drilling_governing = ("lower_flex_joint_mean_angle",) * 12

    msg = watch_circle_markers(Circle, (3.0, 4.0), [], HDR, 2000.0)
    assert encode(watch_circle_markers_draft(Circle, (3.0, 4.0), [], HDR, 2000.0)) == \
        encode(msg)
    assert msg.markers[0].ns == "watch_circle/sector"
    assert msg.markers[0].action == Marker.DELETEALL
    texts = [m for m in msg.markers if m.type == Marker.TEXT_VIEW_FACING
             and m.action == Marker.ADD]
    assert sorted(m.text for m in texts) == ["LFJ mean", "stroke", "von Mises"]
    assert sorted(m.id for m in texts) == [0, 1, 2] and {m.ns for m in texts} == \
        {"watch_circle/sector"}
    at = {m.text: (m.pose.position.x, m.pose.position.y, m.pose.position.z) for m in texts}
    # stroke: headings 330 and 0 deg -> the middle at 345 deg; von Mises: 30..300 -> 165 deg
    for text, deg in (("stroke", 345.0), ("von Mises", 165.0)):
        th = np.radians(deg)
        np.testing.assert_allclose(at[text], (50.0 * np.cos(th), 50.0 * np.sin(th), 2000.0),
                                   atol=1e-9)
    assert math.hypot(*at["LFJ mean"][:2]) == pytest.approx(200.0)
    colours = {m.text: (m.color.r, m.color.g, m.color.b) for m in texts}
    assert colours == {"stroke": pytest.approx(YELLOW[:3]), "von Mises": pytest.approx(YELLOW[:3]),
                       "LFJ mean": pytest.approx(RED[:3])}
