"""Pure conversions between engine data and standard ROS 2 messages (no node, no spinning).

Outgoing: :func:`joint_state`, :func:`riser_cloud` / :func:`drillstring_cloud`
(PointCloud2 packed with numpy), :func:`markers`, :func:`diagnostic_array`. Each has a
``*_draft`` twin returning a :class:`~drillriser_ros.io.mcap.drafts.Draft`
built from arrays (no per-point objects): what a recorder encodes directly
(:func:`drillriser_ros.io.mcap.cdr.encode`), the rclpy message being ``draft.to_msg()``.
Incoming: :func:`offset_from_msg`, :func:`wave_from_msg`, :func:`velocity_from_msg`,
:func:`profile_from_msg` (and :func:`profile_to_msg` for feeds and tests); the rig's
:func:`fix_from_msg`, :func:`yaw_from_imu_msg`, :func:`offset_from_odometry_msg` and
:func:`value_from_msg` (their numbers are checked in :mod:`drillriser_ros.monitors.inputs`).
Decoding helpers (:func:`cloud_to_arrays`) serve tests and sinks.

Frame ``well``: origin at the wellhead (mudline), x east, y north, z up; SI units.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Iterable, Mapping, Sequence

import numpy as np
from builtin_interfaces.msg import Time as TimeMsg
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PointStamped, Pose, Vector3, Vector3Stamped
from nav_msgs.msg import Odometry
from numba import njit
from numpy.typing import NDArray
from sensor_msgs.msg import Imu, JointState, NavSatFix, PointCloud2, PointField
from std_msgs.msg import ColorRGBA, Float64, Float64MultiArray, Header, MultiArrayDimension
from visualization_msgs.msg import Marker, MarkerArray

from ..engine.postpro import PipeResponse, Snapshot
from ..io.mcap.drafts import Draft, Frozen, Mark, PackedStructs, Rows
from ..monitors import position
from ..monitors.diagnostics import Status
from ..monitors.inputs import Fix

#: The frame every message is expressed in.
FRAME_ID = "well"
#: Joint names of ``riser/joint_states`` in order.
JOINT_NAMES = ("upper_flex_joint", "upper_flex_joint_x", "upper_flex_joint_y",
               "lower_flex_joint", "lower_flex_joint_x", "lower_flex_joint_y")
#: Fields of ``riser/profile`` and ``drillstring/profile`` (all FLOAT32) in order.
CLOUD_FIELDS = ("x", "y", "z", "bending_moment", "von_mises", "utilization",
                "effective_tension", "contact_force")
#: Labels of the two dimensions of ``sea_state/current_profile``.
PROFILE_LABELS = ("depth", "depth_m,east_m_s,north_m_s")

_FLOAT32 = PointField.FLOAT32
_JOINT_NAMES = Frozen(JOINT_NAMES)


def header(stamp: TimeMsg | None = None, frame_id: str = FRAME_ID) -> Header:
    """A std_msgs/Header in ``frame_id``."""
    h = Header()
    h.frame_id = frame_id
    if stamp is not None:
        h.stamp = stamp
    return h


# ---------------------------------------------------------------- JointState
def joint_state_fields(snap: Snapshot) -> dict[str, list[float]]:
    """The fields of ``riser/joint_states`` that change: ``position`` [rad] and ``effort``
    [N m] in :data:`JOINT_NAMES` order (see :func:`joint_state`)."""
    pos = []
    eff = []
    for angle, comps, k in ((snap.upper_joint_angle, snap.upper_joint, snap.upper_joint_stiffness),
                            (snap.lower_joint_angle, snap.lower_joint, snap.lower_joint_stiffness)):
        ax, ay = math.atan(float(comps[0])), math.atan(float(comps[1]))
        pos += [angle, ax, ay]
        eff += [k * angle, k * ax, k * ay]
    return {"position": [float(v) for v in pos], "effort": [float(v) for v in eff]}


def joint_state_draft(snap: Snapshot, hdr: Header, marked: bool = False) -> Draft:
    """``riser/joint_states`` as a :class:`~drillriser_ros.io.mcap.drafts.Draft` (see
    :func:`joint_state`); ``marked``: the header and the values as
    :class:`~drillriser_ros.io.mcap.drafts.Mark` fields (for a template)."""
    fields: dict = {"header": hdr, **joint_state_fields(snap)}
    if marked:
        fields = {k: Mark(k, v) for k, v in fields.items()}
    return Draft(JointState, name=_JOINT_NAMES, **fields)


def joint_state(snap: Snapshot, hdr: Header) -> JointState:
    """Flex-joint inclinations [rad] and moments [N m] as a JointState.

    ``upper_flex_joint`` / ``lower_flex_joint``: inclination from vertical; ``_x`` / ``_y``:
    the inclination of the projection on the xz / yz plane (atan of the slope component),
    signed. effort = joint stiffness x angle [N m].
    """
    return joint_state_draft(snap, hdr).to_msg()


def joint_state_values(msg: JointState) -> dict[str, tuple[float, float]]:
    """{name: (position [rad], effort [N m])} of a JointState."""
    eff = list(msg.effort) or [math.nan] * len(msg.name)
    return {n: (float(p), float(e)) for n, p, e in zip(msg.name, msg.position, eff, strict=True)}


# ---------------------------------------------------------------- PointCloud2
@functools.lru_cache(maxsize=16)
def _point_fields(names: tuple[str, ...]) -> Frozen:
    return Frozen(tuple(PointField(name=name, offset=4 * i, datatype=_FLOAT32, count=1)
                        for i, name in enumerate(names)))


def cloud_data(columns: Mapping[str, np.ndarray]) -> tuple[int, bytes]:
    """(points, data) of the PointCloud2 of ``columns`` (:func:`cloud_draft`): one
    ``[n, fields]`` float32 table, little endian, point after point."""
    names = tuple(columns)
    n = len(next(iter(columns.values()))) if columns else 0
    table = np.empty((n, len(names)), dtype="<f4")
    for i, name in enumerate(names):
        col = np.asarray(columns[name], dtype=float)
        if col.shape != (n,):
            raise ValueError(f"column {name!r} has shape {col.shape}, expected ({n},)")
        table[:, i] = col
    return n, table.tobytes()


def cloud_draft(columns: Mapping[str, np.ndarray], hdr: Header, marked: bool = False
                ) -> Draft:
    """An unorganised PointCloud2 (height 1) of FLOAT32 fields, one per column, in order, as a
    :class:`~drillriser_ros.io.mcap.drafts.Draft`: the data is one ``[n, fields]`` float32
    array (little endian, point after point), never built point by point. ``marked``: the
    header and the data as :class:`~drillriser_ros.io.mcap.drafts.Mark` fields."""
    names = tuple(columns)
    n, data = cloud_data(columns)
    step = 4 * len(names)
    h: object = Mark("header", hdr) if marked else hdr
    d: object = Mark("data", data) if marked else data
    return Draft(PointCloud2, header=h, height=1, width=n, fields=_point_fields(names),
                 is_bigendian=False, point_step=step, row_step=step * n, data=d,
                 is_dense=True)


def pack_cloud(columns: Mapping[str, np.ndarray], hdr: Header) -> PointCloud2:
    """An unorganised PointCloud2 (height 1) of FLOAT32 fields, one per column, in order."""
    return cloud_draft(columns, hdr).to_msg()


_NUMPY_OF = {PointField.INT8: "i1", PointField.UINT8: "u1", PointField.INT16: "i2",
             PointField.UINT16: "u2", PointField.INT32: "i4", PointField.UINT32: "u4",
             PointField.FLOAT32: "f4", PointField.FLOAT64: "f8"}


def cloud_to_arrays(msg: PointCloud2) -> dict[str, np.ndarray]:
    """Decode a PointCloud2 into {field name: float64 array} using its fields and offsets."""
    end = ">" if msg.is_bigendian else "<"
    dtype = np.dtype({"names": [f.name for f in msg.fields],
                      "formats": [end + _NUMPY_OF[f.datatype] for f in msg.fields],
                      "offsets": [f.offset for f in msg.fields], "itemsize": msg.point_step})
    count = msg.width * msg.height
    rec = np.frombuffer(bytes(msg.data), dtype=dtype, count=count)
    return {f.name: rec[f.name].astype(float) for f in msg.fields}


def pipe_columns(snap: Snapshot, pipe: PipeResponse, allowable_stress: float
                 ) -> dict[str, np.ndarray]:
    """Columns of one pipe's profile cloud (see :data:`CLOUD_FIELDS`).

    utilization = von Mises / ``allowable_stress`` [-] (1.0 = at the alarm limit);
    contact_force [N] per node level (shared by both pipes).
    """
    return {"x": pipe.position[:, 0], "y": pipe.position[:, 1], "z": snap.z,
            "bending_moment": pipe.moment_magnitude, "von_mises": pipe.von_mises,
            "utilization": pipe.von_mises / allowable_stress,
            "effective_tension": pipe.effective_tension, "contact_force": snap.contact_force}


@njit(cache=True, nogil=True)
def _cloud_table(position: NDArray, z: NDArray, moment: NDArray, von_mises: NDArray,
                 allowable: float, tension: NDArray, contact_force: NDArray,
                 out: NDArray) -> None:
    """:func:`pipe_columns` into the float32 table ``out`` [n, 8] of :func:`cloud_data` in
    one pass (``moment`` the moment magnitude [N m]); each value rounded to float32 as numpy
    rounds it, so the bytes are the same."""
    for i in range(z.shape[0]):
        out[i, 0] = position[i, 0]
        out[i, 1] = position[i, 1]
        out[i, 2] = z[i]
        out[i, 3] = moment[i]
        out[i, 4] = von_mises[i]
        out[i, 5] = von_mises[i] / allowable
        out[i, 6] = tension[i]
        out[i, 7] = contact_force[i]


def pipe_cloud_data(snap: Snapshot, pipe: PipeResponse, allowable_stress: float
                    ) -> tuple[int, bytes]:
    """``cloud_data(pipe_columns(snap, pipe, allowable_stress))`` (the same points and bytes)
    in one compiled pass: what the replay writes at every publication."""
    n = snap.z.size
    table = np.empty((n, len(CLOUD_FIELDS)), dtype="<f4")
    _cloud_table(pipe.position, snap.z, pipe.moment_magnitude, pipe.von_mises,
                 float(allowable_stress), pipe.effective_tension, snap.contact_force, table)
    return n, table.tobytes()


def riser_cloud_draft(snap: Snapshot, hdr: Header, allowable_stress: float) -> Draft:
    """``riser/profile`` as a draft (see :func:`riser_cloud`)."""
    return cloud_draft(pipe_columns(snap, snap.riser, allowable_stress), hdr)


def drillstring_cloud_draft(snap: Snapshot, hdr: Header, allowable_stress: float) -> Draft:
    """``drillstring/profile`` as a draft (see :func:`drillstring_cloud`)."""
    if snap.drillstring is None:
        return cloud_draft({name: np.zeros(0) for name in CLOUD_FIELDS}, hdr)
    return cloud_draft(pipe_columns(snap, snap.drillstring, allowable_stress), hdr)


def riser_cloud(snap: Snapshot, hdr: Header, allowable_stress: float) -> PointCloud2:
    """``riser/profile``: one point per node level."""
    return riser_cloud_draft(snap, hdr, allowable_stress).to_msg()


def drillstring_cloud(snap: Snapshot, hdr: Header, allowable_stress: float) -> PointCloud2:
    """``drillstring/profile`` (an empty cloud when no drillstring is modelled)."""
    return drillstring_cloud_draft(snap, hdr, allowable_stress).to_msg()


# ---------------------------------------------------------------- markers
def utilisation_colors(u: np.ndarray) -> np.ndarray:
    """RGB [n, 3] in [0, 1]: green at 0, yellow at 0.8, red at and beyond 1.0."""
    u = np.minimum(np.maximum(np.asarray(u, float), 0.0), 1.0)  # NaN stays NaN here
    u[np.isnan(u)] = 1.0
    rgb = np.zeros((u.size, 3))
    np.minimum(u / 0.8, 1.0, out=rgb[:, 0])
    rgb[:, 1] = np.where(u <= 0.8, 1.0, (1.0 - u) / 0.2)  # in [0, 1) above 0.8
    return rgb


@functools.lru_cache(maxsize=64)
def color_rgba(r: float, g: float, b: float, a: float = 1.0) -> Frozen:
    # constants: shared, encoded once (to_msg() still makes a new ColorRGBA each time)
    return Frozen(Draft(ColorRGBA, r=float(r), g=float(g), b=float(b), a=float(a)))


@functools.lru_cache(maxsize=64)
def vector3(x: float, y: float = 0.0, z: float = 0.0) -> Frozen:
    # marker sizes depend on the water depth only: the same few values every publication
    return Frozen(Draft(Vector3, x=float(x), y=float(y), z=float(z)))


def _marker(hdr: Header, ns: str, mid: int, kind: int, **fields: object) -> Draft:
    # pose: the default (identity orientation, w = 1); frame_locked False
    return Draft(Marker, header=hdr, ns=ns, id=mid, type=kind,
                 action=fields.pop("action", Marker.ADD), **fields)


@njit(cache=True, nogil=True)
def _marker_arrays(riser_position: NDArray, ds_position: NDArray, z: NDArray,
                   von_mises: NDArray, allowable: float, exaggeration: float,
                   contact_force: NDArray, riser: NDArray, ds: NDArray, rgba: NDArray,
                   contact: NDArray) -> int:
    """The arrays of :func:`markers_values` in one pass: ``riser`` and ``ds`` [n, 3] points
    (lateral position x ``exaggeration``, z), ``rgba`` [n, 4] the riser's
    :func:`utilisation_colors` (alpha 1), ``contact`` the riser points where
    ``contact_force`` > 0, in order; returns their number. ``ds_position`` may have no rows
    (no drillstring). The operations are numpy's in the same order (maximum, minimum, the
    NaN rule), so the values are the same to the bit for every von Mises stress (>= +0, or
    NaN; a -0.0, which the stress never is, colours as +0.0)."""
    n = z.shape[0]
    with_ds = ds_position.shape[0] > 0
    touching = 0
    for i in range(n):
        zi = z[i]
        x = exaggeration * riser_position[i, 0]
        y = exaggeration * riser_position[i, 1]
        riser[i, 0] = x
        riser[i, 1] = y
        riser[i, 2] = zi
        if with_ds:
            ds[i, 0] = exaggeration * ds_position[i, 0]
            ds[i, 1] = exaggeration * ds_position[i, 1]
            ds[i, 2] = zi
        u = von_mises[i] / allowable
        if u != u:
            u = 1.0
        else:  # np.maximum(u, 0), then np.minimum(., 1)
            u = u if u > 0.0 else 0.0
            u = u if u < 1.0 else 1.0
        r = u / 0.8
        rgba[i, 0] = r if r < 1.0 else 1.0
        rgba[i, 1] = 1.0 if u <= 0.8 else (1.0 - u) / 0.2
        rgba[i, 2] = 0.0
        rgba[i, 3] = 1.0
        if contact_force[i] > 0.0:
            contact[touching, 0] = x
            contact[touching, 1] = y
            contact[touching, 2] = zi
            touching += 1
    return touching


_NO_POINTS = np.zeros((0, 2))


def warm_up_kernels(snap: Snapshot) -> float:
    """Compile, or load from numba's cache, the compiled passes of the markers and clouds for
    the array types of ``snap`` (a node's first snapshot; the node calls it at start, so its
    first publication costs what every one costs). Returns the time it took [s]."""
    t0 = time.perf_counter()
    markers_values(snap, 1.0, 1.0)
    for pipe in (snap.riser, snap.drillstring):
        if pipe is not None:
            pipe_cloud_data(snap, pipe, 1.0)
    return time.perf_counter() - t0


def markers_values(snap: Snapshot, exaggeration: float, allowable_stress: float
                   ) -> tuple[tuple, dict[str, object]]:
    """The parts of ``riser/markers`` that change (see :func:`markers`) and a key of what
    else the message depends on (its layout and constants): ``(key, values)``."""
    depth = float(snap.z[-1] - snap.z[0]) or 1.0
    n = snap.z.size
    ds = snap.drillstring
    riser = np.empty((n, 3))
    ds_points = np.empty((n if ds is not None else 0, 3))
    rgba = np.empty((n, 4))
    contact = np.empty((n, 3))
    n_touching = _marker_arrays(snap.riser.position, _NO_POINTS if ds is None else ds.position,
                                snap.z, snap.riser.von_mises, float(allowable_stress),
                                float(exaggeration), snap.contact_force, riser, ds_points,
                                rgba, contact)
    values: dict[str, object] = {"riser_points": PackedStructs(Point, riser),
                                 "riser_colors": PackedStructs(ColorRGBA, rgba)}
    if ds is not None:
        values["drillstring_points"] = PackedStructs(Point, ds_points)
    if n_touching:
        values["contact_points"] = PackedStructs(Point, contact[:n_touching])
    # the vessel box's position: x, y change, its height is the layout's (the key's)
    values["vessel_x"] = float(exaggeration * snap.vessel_offset[0])
    values["vessel_y"] = float(exaggeration * snap.vessel_offset[1])
    key = (depth, n, ds is not None, n_touching, float(snap.z[-1] + 0.01 * depth))
    return key, values


def markers_draft(snap: Snapshot, hdr: Header, exaggeration: float, allowable_stress: float,
                  marked: bool = False) -> Draft:
    """``riser/markers`` as a :class:`~drillriser_ros.io.mcap.drafts.Draft` whose points and
    colours are arrays (:class:`~drillriser_ros.io.mcap.drafts.PackedStructs`); see
    :func:`markers`. ``marked``: the header and :func:`markers_values` as
    :class:`~drillriser_ros.io.mcap.drafts.Mark` fields (for a template)."""
    (depth, *_, vessel_z), values = markers_values(snap, exaggeration, allowable_stress)
    values["header"] = hdr
    if marked:
        values = {k: Mark(k, v) for k, v in values.items()}
    hdr_ = values["header"]
    width = depth / 400.0
    riser = _marker(hdr_, "riser", 0, Marker.LINE_STRIP, scale=vector3(width),
                    points=values["riser_points"], colors=values["riser_colors"],
                    color=color_rgba(0.2, 0.8, 0.2))
    ds_fields: dict[str, object] = {"scale": vector3(width / 3.0),
                                    "color": color_rgba(0.3, 0.5, 1.0)}
    if "drillstring_points" in values:
        ds_fields["points"] = values["drillstring_points"]
    else:
        ds_fields["action"] = Marker.DELETE
    ds = _marker(hdr_, "drillstring", 1, Marker.LINE_STRIP, **ds_fields)
    contact_fields: dict[str, object] = {"scale": vector3(2.5 * width, 2.5 * width,
                                                          2.5 * width),
                                         "color": color_rgba(1.0, 0.5, 0.0)}
    if "contact_points" in values:
        contact_fields["points"] = values["contact_points"]
    contact = _marker(hdr_, "contact", 2, Marker.SPHERE_LIST, **contact_fields)
    position = Draft(Point, x=values["vessel_x"], y=values["vessel_y"], z=vessel_z)
    vessel = _marker(hdr_, "vessel", 3, Marker.CUBE, pose=Draft(Pose, position=position),
                     scale=vector3(0.08 * depth, 0.03 * depth, 0.02 * depth),
                     color=color_rgba(0.7, 0.7, 0.7, 0.8))
    return Draft(MarkerArray, markers=[riser, ds, contact, vessel])


def markers(snap: Snapshot, hdr: Header, exaggeration: float, allowable_stress: float,
            ) -> MarkerArray:
    """Riser / drillstring line strips (lateral deflection x ``exaggeration``), coloured by
    utilisation, contact points and the vessel (a box at the riser top).

    Sizes scale with the water depth L so the scene reads at any depth.
    """
    return markers_draft(snap, hdr, exaggeration, allowable_stress).to_msg()


# ---------------------------------------------------------------- diagnostics
def level_byte(level: int) -> bytes:
    """A diagnostic level as the ``byte`` value rclpy expects (b'\\x00' ... b'\\x03')."""
    return bytes([int(level)])


def diagnostic_status(status: Status) -> DiagnosticStatus:
    """diagnostic_msgs/DiagnosticStatus of a :class:`Status`."""
    msg = DiagnosticStatus()
    msg.level = level_byte(status.level)
    msg.name = status.name
    msg.message = status.message
    msg.hardware_id = status.hardware_id
    msg.values = [KeyValue(key=k, value=v) for k, v in status.values]
    return msg


def diagnostic_array(statuses: Iterable[Status], hdr: Header) -> DiagnosticArray:
    """A DiagnosticArray of several statuses."""
    msg = DiagnosticArray()
    msg.header = hdr
    msg.status = [diagnostic_status(s) for s in statuses]
    return msg


def diagnostic_array_draft(statuses: Iterable[Status], hdr: Header) -> Draft:
    """``/diagnostics`` as a draft: the key/value pairs stay tuples (see
    :func:`diagnostic_array`)."""
    return Draft(DiagnosticArray, header=hdr, status=[
        Draft(DiagnosticStatus, level=level_byte(s.level), name=s.name, message=s.message,
              hardware_id=s.hardware_id, values=Rows(KeyValue, s.values))
        for s in statuses])


def status_level(msg: DiagnosticStatus) -> int:
    """The level of a received DiagnosticStatus as an int (0 OK ... 3 STALE)."""
    lv = msg.level
    return lv[0] if isinstance(lv, (bytes, bytearray)) else int(lv)


# ---------------------------------------------------------------- inputs
def offset_from_msg(msg: PointStamped) -> tuple[float, float, float]:
    """``vessel/offset``: (east, north) offset of the riser top from the well centre [m] and
    its heave z [m] (positive up, from its still-water position; 0 when not measured)."""
    return float(msg.point.x), float(msg.point.y), float(msg.point.z)


def wave_from_msg(msg: Vector3Stamped) -> tuple[float, float, float]:
    """``sea_state/wave``: (height H [m], period [s], direction of travel [deg])."""
    return float(msg.vector.x), float(msg.vector.y), float(msg.vector.z)


def velocity_from_msg(msg: Vector3Stamped) -> tuple[float, float]:
    """``sea_state/current`` or ``sea_state/wind``: (east, north) velocity [m/s]."""
    return float(msg.vector.x), float(msg.vector.y)


def measured_joints_from_msg(msg: JointState) -> list[tuple[str, float]]:
    """``riser/measured/joint_states``: (name, position [rad]) pairs in message order (the
    slot keeps the flex-joint names and checks the values, monitors/inputs.py).

    Raises
    ------
    ValueError
        ``position`` and ``name`` of different lengths.
    """
    names = [str(n) for n in msg.name]
    pos = list(msg.position)
    if len(pos) != len(names):
        raise ValueError(f"measured_joints: {len(names)} names but {len(pos)} positions")
    return [(n, float(p)) for n, p in zip(names, pos, strict=True)]


def fix_from_msg(msg: NavSatFix) -> Fix:
    """``vessel/fix``: the GNSS antenna's WGS-84 position and quality as numbers."""
    return Fix(float(msg.latitude), float(msg.longitude), float(msg.altitude),
               int(msg.status.status), int(msg.position_covariance_type),
               tuple(float(v) for v in msg.position_covariance))


def yaw_from_imu_msg(msg: Imu) -> float:
    """``vessel/imu``: the vessel's ENU yaw [rad] from the orientation quaternion (REP-103 /
    REP-145). Raises ValueError when the orientation is marked not provided
    (``orientation_covariance[0] == -1``) or is not a unit quaternion."""
    if float(msg.orientation_covariance[0]) == -1.0:
        raise ValueError("vessel_imu: orientation not provided (orientation_covariance[0] "
                         "= -1)")
    q = msg.orientation
    return position.yaw_from_quaternion(float(q.x), float(q.y), float(q.z), float(q.w))


def offset_from_odometry_msg(msg: Odometry) -> tuple[float, float]:
    """``vessel/odometry``: (east, north) [m] of the pose's position in its header frame
    (``position.z`` is not read: an odometry frame's z has no still-water datum)."""
    p = msg.pose.pose.position
    return float(p.x), float(p.y)


def value_from_msg(msg: Float64) -> float:
    """A ``std_msgs/Float64`` drilling value (hook load [N], rotary speed [rev/min], ...)."""
    return float(msg.data)


def profile_from_msg(msg: Float64MultiArray) -> np.ndarray:
    """``sea_state/current_profile`` rows (depth below surface [m], east, north [m/s]) [k, 3].

    With a two-dimensional layout, dim[0] counts rows and dim[1] must have size 3;
    without a layout the data is read as consecutive triples. Raises ValueError otherwise.
    """
    data = np.asarray(msg.data, dtype=float)[int(msg.layout.data_offset):]
    dims = list(msg.layout.dim)
    if dims:
        if len(dims) != 2 or dims[1].size != 3:
            raise ValueError("current_profile layout must be [rows, 3]")
        rows = int(dims[0].size)
        stride = int(dims[1].stride) or 3
        if stride != 3 or data.size < rows * 3:
            raise ValueError("current_profile data does not match its layout")
        data = data[:rows * 3]
    if data.size % 3:
        raise ValueError(f"current_profile needs triples, got {data.size} values")
    return data.reshape(-1, 3)


def velocity_to_msg(header_: Header, east: float, north: float) -> Vector3Stamped:
    """A velocity (east, north) [m/s] as a ``Vector3Stamped`` (z 0), e.g.
    ``sea_state/current_estimate``."""
    msg = Vector3Stamped(header=header_)
    msg.vector.x, msg.vector.y = float(east), float(north)
    return msg


def inclinations_from_msg(msg: Float64MultiArray) -> np.ndarray:
    """``riser/measured/inclinations`` rows (height z [m], inclination x, y [rad]) [k, 3]:
    the layout of ``sea_state/current_profile`` (:func:`profile_from_msg`)."""
    try:
        return profile_from_msg(msg)
    except ValueError as exc:
        raise ValueError(str(exc).replace("current_profile", "measured_inclinations")) from None


def profile_to_msg(rows: Sequence[Sequence[float]] | np.ndarray) -> Float64MultiArray:
    """A labelled Float64MultiArray of profile rows (depth [m], east, north [m/s])."""
    a = np.asarray(rows, dtype=float).reshape(-1, 3)
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label=PROFILE_LABELS[0], size=a.shape[0],
                                          stride=a.size),
                      MultiArrayDimension(label=PROFILE_LABELS[1], size=3, stride=3)]
    msg.layout.data_offset = 0
    msg.data = [float(v) for v in a.ravel()]
    return msg


