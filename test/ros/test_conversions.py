"""Message conversions without spinning a node: PointCloud2, JointState, DiagnosticArray,
markers and input decoding round-trip to the engine's arrays."""

from __future__ import annotations

import math

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PointStamped, Vector3Stamped
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState, PointCloud2, PointField
from std_msgs.msg import Float64MultiArray
from visualization_msgs.msg import Marker, MarkerArray

from drillriser_ros.assessments.limits import Limits
from drillriser_ros.engine.analysis import solve_static
from drillriser_ros.io.case_file import load_case
from drillriser_ros.messages import conversions as conv
from drillriser_ros.monitors.diagnostics import Status, check_status
from drillriser_ros.monitors.safety import SafetyMonitor

#: PointCloud2 fields are FLOAT32: relative resolution 6e-8, so 1e-6 relative plus a small
#: absolute floor for values near zero.
F32 = {"rtol": 1e-6, "atol": 1e-6}


@pytest.fixture(scope="module")
def static():
    case = load_case(None, {"water_depth": 500.0, "mesh.element_length": 25.0,
                            "environment.current.surface_speed": 0.3,
                            "environment.wind.speed": 0.0, "vessel.offset_x": 20.0,
                            "vessel.offset_y": -5.0})
    return solve_static(case)


def test_point_cloud_fields_and_offsets_decode_to_engine_arrays(static):
    twin, snap = static
    allowable = 0.4 * twin.case.riser.yield_strength
    msg = conv.riser_cloud(snap, conv.header(), allowable)
    assert [f.name for f in msg.fields] == list(conv.CLOUD_FIELDS)
    assert [f.offset for f in msg.fields] == [4 * i for i in range(len(conv.CLOUD_FIELDS))]
    assert {f.datatype for f in msg.fields} == {PointField.FLOAT32}
    assert (msg.height, msg.width, msg.point_step) == (1, snap.z.size, 32)
    assert msg.row_step == 32 * snap.z.size and len(msg.data) == msg.row_step
    assert msg.header.frame_id == "well"
    # survive CDR serialisation as a subscriber would see it
    got = conv.cloud_to_arrays(deserialize_message(serialize_message(msg), PointCloud2))
    np.testing.assert_allclose(got["x"], snap.riser.position[:, 0], **F32)
    np.testing.assert_allclose(got["y"], snap.riser.position[:, 1], **F32)
    np.testing.assert_allclose(got["z"], snap.z, **F32)
    np.testing.assert_allclose(got["bending_moment"], snap.riser.moment_magnitude, rtol=1e-6,
                               atol=1e-3)
    np.testing.assert_allclose(got["von_mises"], snap.riser.von_mises, rtol=1e-6)
    np.testing.assert_allclose(got["utilization"], snap.riser.von_mises / allowable, **F32)
    np.testing.assert_allclose(got["effective_tension"], snap.riser.effective_tension,
                               rtol=1e-6)
    np.testing.assert_allclose(got["contact_force"], snap.contact_force, rtol=1e-6, atol=1e-3)
    ds = conv.cloud_to_arrays(conv.drillstring_cloud(snap, conv.header(), allowable))
    np.testing.assert_allclose(ds["x"], snap.drillstring.position[:, 0], **F32)
    np.testing.assert_allclose(ds["effective_tension"], snap.drillstring.effective_tension,
                               rtol=1e-6, atol=1e-2)


def test_cloud_decoder_honours_offsets_and_types():
    # a foreign layout: float64 x at offset 8 after a uint32, padding at the end
    dtype = np.dtype({"names": ["id", "x"], "formats": ["<u4", "<f8"], "offsets": [0, 8],
                      "itemsize": 24})
    rec = np.zeros(3, dtype)
    rec["id"] = [1, 2, 3]
    rec["x"] = [0.5, -1.25, 1e10]
    msg = PointCloud2(height=1, width=3, point_step=24, row_step=72, data=rec.tobytes(),
                      fields=[PointField(name="id", offset=0, datatype=PointField.UINT32,
                                         count=1),
                              PointField(name="x", offset=8, datatype=PointField.FLOAT64,
                                         count=1)])
    got = conv.cloud_to_arrays(msg)
    assert got["id"].tolist() == [1, 2, 3]
    assert got["x"].tolist() == [0.5, -1.25, 1e10]
    with pytest.raises(ValueError):
        conv.pack_cloud({"x": np.zeros(3), "y": np.zeros(2)}, conv.header())


def test_joint_state_names_and_values(static):
    twin, snap = static
    msg = deserialize_message(serialize_message(conv.joint_state(snap, conv.header())),
                              JointState)
    assert list(msg.name) == ["upper_flex_joint", "upper_flex_joint_x", "upper_flex_joint_y",
                              "lower_flex_joint", "lower_flex_joint_x", "lower_flex_joint_y"]
    v = conv.joint_state_values(msg)
    assert v["upper_flex_joint"][0] == pytest.approx(snap.upper_joint_angle, rel=1e-12)
    assert v["lower_flex_joint"][0] == pytest.approx(snap.lower_joint_angle, rel=1e-12)
    assert v["lower_flex_joint_x"][0] == pytest.approx(math.atan(snap.lower_joint[0]))
    assert v["lower_flex_joint_y"][0] == pytest.approx(math.atan(snap.lower_joint[1]))
    assert v["lower_flex_joint_y"][0] < 0  # offset -5 m north tilts the riser south
    assert v["lower_flex_joint"][1] == pytest.approx(snap.lower_joint_moment, rel=1e-12)
    assert v["upper_flex_joint_x"][1] == pytest.approx(
        snap.upper_joint_stiffness * math.atan(snap.upper_joint[0]))


def test_diagnostic_levels_are_bytes():
    statuses = [Status(f"drillriser: c{lv}", lv, "m", "hw", (("k", "v"),)) for lv in range(4)]
    msg = conv.diagnostic_array(statuses, conv.header())
    levels = [s.level for s in msg.status]
    assert levels == [b"\x00", b"\x01", b"\x02", b"\x03"]
    assert levels == [DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR,
                      DiagnosticStatus.STALE]
    assert [conv.status_level(s) for s in msg.status] == [0, 1, 2, 3]
    assert msg.status[0].hardware_id == "hw"
    assert (msg.status[0].values[0].key, msg.status[0].values[0].value) == ("k", "v")


def test_check_status_carries_value_limit_margin_and_node_level(static):
    twin, snap = static
    mon = SafetyMonitor(twin.case, Limits(), twin.structure.tributary)
    res = {r.name: r for r in mon.evaluate(snap, twin.riser_top_tension)}
    st = check_status(res["lower_flex_joint_angle"], "drillriser", "rig7")
    kv = dict(st.values)
    assert st.name == "drillriser: lower_flex_joint_angle" and st.hardware_id == "rig7"
    for key in ("value", "limit", "margin", "unit", "utilisation", "z_m", "depth_m",
                "value_deg", "limit_deg", "margin_deg"):
        assert key in kv
    assert float(kv["value"]) == pytest.approx(snap.lower_joint_angle, rel=1e-5)
    assert float(kv["limit_deg"]) == pytest.approx(4.0)
    assert float(kv["depth_m"]) == 500.0


def test_markers(static):
    twin, snap = static
    msg = conv.markers(snap, conv.header(), 10.0, 0.4 * twin.case.riser.yield_strength)
    assert isinstance(msg, MarkerArray)
    by_ns = {m.ns: m for m in msg.markers}
    assert set(by_ns) == {"riser", "drillstring", "contact", "vessel"}
    riser = by_ns["riser"]
    assert riser.type == Marker.LINE_STRIP and len(riser.points) == snap.z.size
    assert len(riser.colors) == snap.z.size
    assert riser.points[-1].x == pytest.approx(10.0 * snap.riser.position[-1, 0])
    assert riser.points[-1].z == pytest.approx(snap.z[-1])
    assert len(by_ns["contact"].points) == int(np.count_nonzero(snap.contact_force))
    assert by_ns["vessel"].pose.position.x == pytest.approx(10.0 * 20.0)
    np.testing.assert_allclose(conv.utilisation_colors(np.array([0.0, 0.8, 1.0, 5.0])),
                               [[0, 1, 0], [1, 1, 0], [1, 0, 0], [1, 0, 0]])


def test_input_decoding_and_profile_round_trip():
    p = PointStamped()
    p.point.x, p.point.y, p.point.z = 3.0, -4.0, 99.0
    assert conv.offset_from_msg(p) == (3.0, -4.0, 99.0)  # z: the heave
    v = Vector3Stamped()
    v.vector.x, v.vector.y, v.vector.z = 4.0, 10.0, 30.0
    assert conv.wave_from_msg(v) == (4.0, 10.0, 30.0)
    assert conv.velocity_from_msg(v) == (4.0, 10.0)
    rows = [[0.0, 1.0, 0.5], [100.0, 0.5, 0.2]]
    msg = deserialize_message(serialize_message(conv.profile_to_msg(rows)), Float64MultiArray)
    assert [d.label for d in msg.layout.dim] == list(conv.PROFILE_LABELS)
    np.testing.assert_array_equal(conv.profile_from_msg(msg), rows)
    bare = Float64MultiArray(data=[0.0, 1.0, 0.0, 50.0, 0.5, 0.0])
    assert conv.profile_from_msg(bare).shape == (2, 3)
    with pytest.raises(ValueError):
        conv.profile_from_msg(Float64MultiArray(data=[1.0, 2.0]))
    broken = conv.profile_to_msg(rows)
    broken.layout.dim[1].size = 2
    with pytest.raises(ValueError):
        conv.profile_from_msg(broken)


def _exaggerated(position, z, exaggeration):
    """The numpy form of the markers' points: lateral position x exaggeration, then z."""
    out = np.empty((z.size, 3))
    np.multiply(exaggeration, position, out=out[:, :2])
    out[:, 2] = z
    return out


@pytest.mark.parametrize("with_drillstring", [True, False])
def test_marker_kernel_equals_the_numpy_form_to_the_bit(with_drillstring):
    """riser/markers' points, colours and contact points from the compiled pass are the
    numpy operations' values exactly: utilisations of 0, below 0, past 1, at 0.8 and 1, NaN
    and infinite included."""
    rng = np.random.default_rng(3)
    n = 64
    pos = rng.normal(size=(n, 2))
    ds_pos = rng.normal(size=(n, 2)) if with_drillstring else np.zeros((0, 2))
    z = np.linspace(0.0, 2000.0, n)
    allow = 3.7e8
    vm = rng.uniform(-0.2, 1.5, n) * allow
    vm[:6] = [np.nan, 0.0, -1.0, 0.8 * allow, allow, np.inf]
    cf = np.where(rng.random(n) < 0.4, rng.uniform(0, 1e4, n), 0.0)
    riser, ds, rgba, contact = (np.empty((n, 3)), np.empty((ds_pos.shape[0], 3)),
                                np.empty((n, 4)), np.empty((n, 3)))
    k = conv._marker_arrays(pos, ds_pos, z, vm, allow, 10.0, cf, riser, ds, rgba, contact)
    ref = _exaggerated(pos, z, 10.0)
    np.testing.assert_array_equal(riser, ref)
    assert riser.tobytes() == ref.tobytes()
    if with_drillstring:
        assert ds.tobytes() == _exaggerated(ds_pos, z, 10.0).tobytes()
    colours = np.ones((n, 4))
    colours[:, :3] = conv.utilisation_colors(vm / allow)
    assert rgba.astype("<f4").tobytes() == colours.astype("<f4").tobytes()
    assert k == int(np.count_nonzero(cf > 0))
    assert contact[:k].tobytes() == ref[cf > 0].tobytes()


def test_cloud_kernel_gives_the_bytes_of_the_numpy_table(static):
    """The replay's compiled profile cloud (pipe_cloud_data) is the numpy table's bytes, for
    both pipes of a real snapshot and with NaN, inf, huge and tiny values (float32 rounding,
    overflow and underflow as numpy does them)."""
    import dataclasses

    twin, snap = static
    allowable = 0.4 * twin.case.riser.yield_strength
    for pipe in (snap.riser, snap.drillstring):
        assert conv.pipe_cloud_data(snap, pipe, allowable) == \
            conv.cloud_data(conv.pipe_columns(snap, pipe, allowable))
    odd = snap.riser.von_mises.copy()
    odd[:5] = [np.nan, np.inf, 1e300, 1e-300, 3.4028235e38]
    pos = snap.riser.position.copy()
    pos[0] = [np.nan, -1e-46]
    pipe = dataclasses.replace(snap.riser, von_mises=odd, position=pos)
    with np.errstate(over="ignore"):  # 1e300 to float32 overflows to inf, as it should
        expected = conv.cloud_data(conv.pipe_columns(snap, pipe, allowable))
    assert conv.pipe_cloud_data(snap, pipe, allowable) == expected
