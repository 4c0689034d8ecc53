"""The MCAP logger: ros2 profile, read back by two independent decoders, QoS, metadata,
chunking, rotation, bounded queue, signals and atexit."""

import math
import os
import signal
import subprocess
import sys
import textwrap
import threading
from pathlib import Path

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PointStamped, Vector3Stamped
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Imu, JointState, PointCloud2, PointField
from std_msgs.msg import ColorRGBA, Float64MultiArray, MultiArrayDimension
from visualization_msgs.msg import Marker, MarkerArray

from drillriser_ros.interface import LATCHED_QOS
from drillriser_ros.io.mcap import read as mcap_read
from drillriser_ros.io.mcap import recovery as mcap_recovery
from drillriser_ros.io.mcap.log import McapLogger, Rotation
from drillriser_ros.io.mcap.qos import parse_qos_yaml, qos_dict, qos_yaml
from drillriser_ros.ros.qos import rclpy_qos

pytestmark = pytest.mark.io

T0 = 1_700_000_000_000_000_000  # ns


def _stamp(msg, t_ns):
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t_ns, 1_000_000_000)
    msg.header.frame_id = "well"
    return msg


def sample_messages(i: int, t_ns: int) -> list[tuple[str, object]]:
    """One of each message kind the twin sees or says (plus fixed arrays and bytes)."""
    off = _stamp(PointStamped(), t_ns)
    off.point.x, off.point.y = 10.0 + i, -3.5
    wave = _stamp(Vector3Stamped(), t_ns)
    wave.vector.x, wave.vector.y, wave.vector.z = 3.0, 9.0 + 0.1 * i, 30.0
    prof = Float64MultiArray()
    prof.layout.dim = [MultiArrayDimension(label="depth", size=2, stride=6),
                       MultiArrayDimension(label="cols", size=3, stride=3)]
    prof.data = [0.0, 1.2, 0.1, 500.0, 0.0, 0.0]
    js = _stamp(JointState(), t_ns)
    js.name = ["upper_flex_joint", "lower_flex_joint"]
    js.position = [0.01 * i, 0.02]
    js.effort = [5e4, 7.3e4]
    imu = _stamp(Imu(), t_ns)
    imu.orientation_covariance[4] = 0.25 * i
    imu.linear_acceleration.z = 9.81
    cloud = _stamp(PointCloud2(), t_ns)
    cloud.fields = [PointField(name="x", offset=0, datatype=PointField.FLOAT32, count=1)]
    cloud.height, cloud.width, cloud.point_step, cloud.row_step = 1, 4, 4, 16
    cloud.data = np.arange(4, dtype="<f4").tobytes()
    markers = MarkerArray()
    m = _stamp(Marker(), t_ns)
    m.ns, m.id, m.type = "riser", 0, Marker.LINE_STRIP
    m.points = [Point(x=float(k), y=0.0, z=10.0 * k) for k in range(5)]
    m.colors = [ColorRGBA(r=1.0, g=0.5, b=0.0, a=1.0)] * 5
    markers.markers = [m]
    diag = DiagnosticArray()
    _stamp(diag, t_ns)
    diag.status = [DiagnosticStatus(level=b"\x01", name="drillriser: x", message="warn",
                                    hardware_id="rig", values=[KeyValue(key="k", value="v")])]
    return [("vessel/offset", off), ("sea_state/wave", wave),
            ("sea_state/current_profile", prof), ("riser/joint_states", js), ("imu", imu),
            ("riser/profile", cloud), ("riser/markers", markers), ("/diagnostics", diag)]


@pytest.fixture(scope="module")
def logged(tmp_path_factory):
    """A file of 30 rounds of every sample message, 0.1 s apart, and what was written."""
    path = tmp_path_factory.mktemp("log") / "twin.mcap"
    written = []
    log = McapLogger(path, case_yaml="name: test_case\nwater_depth: 500.0\n",
                     metadata={"purpose": "test"})
    log.add_topic("vessel/offset", PointStamped, qos_profile_sensor_data)
    log.add_topic("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", LATCHED_QOS)
    for i in range(30):
        t = T0 + i * 100_000_000
        for topic, msg in sample_messages(i, t):
            assert log.log(topic, msg, t + 1000)
            written.append((topic, msg, t + 1000, t))
    log.close()
    return path, written, log.stats()


def test_stats_and_profile(logged):
    path, written, stats = logged
    assert stats["written"] == len(written) and stats["dropped"] == 0
    assert stats["files"] == 1 and stats["current_file"] == str(path)
    s = mcap_read.scan(path)
    assert s.complete and s.profile == "ros2"
    for sch in s.schemas.values():
        assert sch.encoding == "ros2msg" and sch.name.count("/msg/") == 1
    for ch in s.channels.values():
        assert ch.message_encoding == "cdr" and ch.topic.startswith("/")
        assert "offered_qos_profiles" in ch.metadata


@pytest.mark.filterwarnings("ignore::DeprecationWarning")
def test_mcap_ros2_reader_decodes_every_value(logged):
    from mcap_ros2.reader import read_ros2_messages

    path, written, _ = logged
    got = list(read_ros2_messages(str(path)))
    assert len(got) == len(written)
    by_topic = {}
    for m in got:
        by_topic.setdefault(m.channel.topic, []).append(m)
    for topic, msg, log_ns, stamp_ns in written:
        topic = topic if topic.startswith("/") else "/" + topic
        m = by_topic[topic].pop(0)
        assert m.log_time_ns == log_ns
        has_header = hasattr(msg, "header")
        assert m.publish_time_ns == (stamp_ns if has_header else log_ns)
        r = m.ros_msg
        if isinstance(msg, PointStamped):
            assert (r.point.x, r.point.y) == (msg.point.x, msg.point.y)
            assert r.header.frame_id == "well"
        elif isinstance(msg, JointState):
            assert list(r.position) == list(msg.position) and list(r.name) == msg.name
            assert list(r.velocity) == [] and list(r.effort) == list(msg.effort)
        elif isinstance(msg, Imu):
            assert list(r.orientation_covariance) == list(msg.orientation_covariance)
        elif isinstance(msg, PointCloud2):
            assert bytes(r.data) == bytes(msg.data)
        elif isinstance(msg, MarkerArray):
            assert [p.z for p in r.markers[0].points] == [p.z for p in msg.markers[0].points]
        elif isinstance(msg, DiagnosticArray):
            assert r.status[0].level == 1 and r.status[0].values[0].value == "v"
        elif isinstance(msg, Float64MultiArray):
            assert list(r.data) == list(msg.data) and r.layout.dim[0].size == 2


def test_rosbags_decodes_every_value(logged):
    """rosbags: its own reader and CDR decoder, types built from the schema text in the file."""
    from rosbags.highlevel import AnyReader

    path, written, _ = logged
    with AnyReader([Path(path)]) as reader:
        got = [(c.topic, t, reader.deserialize(raw, c.msgtype))
               for c, t, raw in reader.messages()]
        qos = {c.topic: c.ext.offered_qos_profiles for c in reader.connections}
    assert len(got) == len(written)
    got.sort(key=lambda g: g[1])
    expected = sorted(written, key=lambda w: w[2])
    by_topic = {}
    for topic, t, m in got:
        by_topic.setdefault(topic, []).append((t, m))
    for topic, msg, log_ns, _ in expected:
        topic = topic if topic.startswith("/") else "/" + topic
        t, r = by_topic[topic].pop(0)
        assert t == log_ns
        if isinstance(msg, PointStamped):
            assert (r.point.x, r.point.y, r.header.stamp.sec) == (
                msg.point.x, msg.point.y, msg.header.stamp.sec)
        elif isinstance(msg, Vector3Stamped):
            assert r.vector.y == msg.vector.y
        elif isinstance(msg, JointState):
            np.testing.assert_array_equal(r.position, msg.position)
        elif isinstance(msg, Imu):
            np.testing.assert_array_equal(r.orientation_covariance, msg.orientation_covariance)
        elif isinstance(msg, PointCloud2):
            assert bytes(r.data) == bytes(msg.data) and r.fields[0].name == "x"
        elif isinstance(msg, MarkerArray):
            assert [p.x for p in r.markers[0].points] == [p.x for p in msg.markers[0].points]
            assert r.markers[0].colors[0].g == 0.5
        elif isinstance(msg, DiagnosticArray):
            assert r.status[0].level == 1 and r.status[0].hardware_id == "rig"
        elif isinstance(msg, Float64MultiArray):
            np.testing.assert_array_equal(r.data, msg.data)
    # QoS as recorded: sensor data for the input, latched for /diagnostics
    (off,) = qos["/vessel/offset"]
    assert off.reliability.name == "BEST_EFFORT" and off.depth == 5
    assert off.history.name == "KEEP_LAST" and off.durability.name == "VOLATILE"
    (dg,) = qos["/diagnostics"]
    assert dg.durability.name == "TRANSIENT_LOCAL" and dg.reliability.name == "RELIABLE"


def test_rclpy_deserialises_the_payloads(logged):
    from rclpy.serialization import deserialize_message

    path, written, _ = logged
    s = mcap_read.scan(path)
    types = {"/riser/markers": MarkerArray, "/diagnostics": DiagnosticArray, "/imu": Imu}
    originals = {("/" + t.lstrip("/"), log): msg for t, msg, log, _ in written}
    checked = 0
    for m in s.messages:
        if m.topic in types:
            assert deserialize_message(m.data, types[m.topic]) == originals[(m.topic,
                                                                             m.log_time)]
            checked += 1
    assert checked == 90


def test_metadata_and_attachment_explain_the_file(logged):
    path, _, _ = logged
    d = mcap_recovery.info(path)
    assert d["metadata"]["case"]["yaml"].startswith("name: test_case")
    meta = d["metadata"]["drillriser"]
    assert meta["software"] == "drillriser_ros" and meta["version"] and meta["purpose"] == "test"
    assert [a["name"] for a in d["attachments"]] == ["case.yaml"]
    assert d["summary_present"] and d["complete"]


def test_qos_yaml_is_rosbag2_shaped():
    text = qos_yaml(qos_profile_sensor_data)
    assert text.splitlines()[0] == "- history: keep_last"
    (p,) = parse_qos_yaml(text)
    assert list(p) == ["history", "depth", "reliability", "durability", "deadline", "lifespan",
                       "liveliness", "liveliness_lease_duration",
                       "avoid_ros_namespace_conventions"]
    assert p["reliability"] == "best_effort" and p["depth"] == 5
    assert p["deadline"] == {"sec": 9223372036, "nsec": 854775807}
    back = rclpy_qos(p)
    for key in ("history", "depth", "reliability", "durability"):
        assert getattr(back, key) == getattr(qos_profile_sensor_data, key)
    # the older integer spelling is understood too
    (old,) = parse_qos_yaml("- history: 1\n  depth: 7\n  reliability: 2\n  durability: 1\n"
                            "  liveliness: 1\n")
    assert (old["history"], old["reliability"], old["durability"]) == (
        "keep_last", "best_effort", "transient_local")
    assert qos_dict({"deadline": {"sec": 1, "nsec": 5}})["deadline"] == {"sec": 1, "nsec": 5}


def test_chunks_close_every_second_of_log_time(tmp_path):
    path = tmp_path / "c.mcap"
    with McapLogger(path, handle_signals=False) as log:
        for i in range(55):  # 5.4 s at 10 Hz
            msg = _stamp(PointStamped(), T0 + i * 100_000_000)
            log.log("vessel/offset", msg, T0 + i * 100_000_000)
    s = mcap_read.scan(path)
    assert len(s.messages) == 55
    assert s.chunks >= 5
    for start, end in s.chunk_times:
        assert end - start < 1_000_000_000


def test_rotation_by_duration_gives_several_valid_files(tmp_path):
    base = tmp_path / "rot.mcap"
    log = McapLogger(base, rotation=Rotation(max_duration=2.0), case_yaml="name: r\n",
                     handle_signals=False)
    for i in range(70):  # 6.9 s
        t = T0 + i * 100_000_000
        log.log("vessel/offset", _stamp(PointStamped(), t), t)
    log.close()
    files = log.files
    assert [f.name for f in files] == [f"rot_{k:04d}.mcap" for k in range(len(files))]
    assert len(files) == 4
    total = 0
    for k, f in enumerate(files):
        s = mcap_read.scan(f)
        assert s.complete and s.metadata_dict("drillriser")["file_index"] == str(k)
        assert s.metadata_dict("case")["yaml"] == "name: r\n"
        first, last = s.time_range()
        assert last - first < 2_000_000_000
        total += len(s.messages)
    assert total == 70


def test_rotation_by_size(tmp_path):
    log = McapLogger(tmp_path / "big.mcap", rotation=Rotation(max_size=20_000), chunk_size=4096,
                     compression="none", handle_signals=False)
    rng = np.random.default_rng(1)
    for i in range(40):
        t = T0 + i * 10_000_000
        cloud = _stamp(PointCloud2(), t)
        cloud.data = rng.integers(0, 255, 2000, dtype=np.uint8).tobytes()
        log.log("riser/profile", cloud, t)
    log.close()
    assert len(log.files) >= 3
    assert sum(len(mcap_read.scan(f).messages) for f in log.files) == 40


def test_full_queue_drops_and_counts(tmp_path):
    log = McapLogger(tmp_path / "q.mcap", queue_size=3, handle_signals=False)
    gate = threading.Event()
    real_write = log._write

    def slow_write(item):
        gate.wait(10.0)
        real_write(item)

    log._write = slow_write  # the "disk" stalls
    results = [log.log("vessel/offset", _stamp(PointStamped(), T0 + i), T0 + i)
               for i in range(20)]
    st = log.stats()
    assert st["dropped"] == results.count(False) >= 16
    assert st["queued"] <= 3
    gate.set()
    log.close()
    st = log.stats()
    assert st["written"] + st["dropped"] == 20 and st["queued"] == 0
    assert len(mcap_read.scan(tmp_path / "q.mcap").messages) == st["written"]


def test_compression_choices(tmp_path):
    for comp in ("lz4", "none"):
        with McapLogger(tmp_path / f"{comp}.mcap", compression=comp,
                        handle_signals=False) as log:
            log.log("vessel/offset", _stamp(PointStamped(), T0), T0)
        s = mcap_read.scan(tmp_path / f"{comp}.mcap")
        assert s.complete and s.compression == {comp} and len(s.messages) == 1
    with pytest.raises(ValueError, match="compression"):
        McapLogger(tmp_path / "x.mcap", compression="gzip")


def test_zstd_chunks_are_compressed_at_the_stated_level(logged):
    """Every zstd chunk of a log is zstd level ``ZSTD_LEVEL`` (-1) of its records:
    recompressing each chunk's records at that level gives its bytes exactly."""
    import zstandard
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader

    from drillriser_ros.io.mcap.log import ZSTD_LEVEL

    assert ZSTD_LEVEL == -1
    path, _, _ = logged
    chunks = 0
    with open(path, "rb") as f:
        for record in StreamReader(f, emit_chunks=True).records:
            if isinstance(record, Chunk):
                assert record.compression == "zstd"
                raw = zstandard.ZstdDecompressor().decompress(
                    record.data, max_output_size=record.uncompressed_size)
                assert zstandard.compress(raw, ZSTD_LEVEL) == record.data
                assert zstandard.compress(raw, 3) != record.data  # the level is visible
                chunks += 1
    assert chunks > 0


_WRITER = textwrap.dedent("""
    import sys, time
    from geometry_msgs.msg import PointStamped
    from drillriser_ros.io.mcap.log import McapLogger
    log = McapLogger(sys.argv[1])
    T0 = 1_700_000_000_000_000_000
    for i in range(30):
        m = PointStamped(); m.point.x = float(i)
        log.log("vessel/offset", m, T0 + i * 100_000_000)
    while log.stats()["written"] < 30:
        time.sleep(0.01)
    if sys.argv[2] == "exit":
        sys.exit(0)          # no close(): atexit must finish the file
    print("ready", flush=True)
    time.sleep(60)
""")


@pytest.mark.parametrize("how", ["sigterm", "sigint", "exit"])
def test_finished_on_signal_and_at_exit(tmp_path, how):
    path = tmp_path / f"{how}.mcap"
    proc = subprocess.Popen([sys.executable, "-c", _WRITER, str(path),
                             "exit" if how == "exit" else "wait"],
                            stdout=subprocess.PIPE, text=True, env=dict(os.environ))
    try:
        if how != "exit":
            assert proc.stdout.readline().strip() == "ready"
            proc.send_signal(signal.SIGTERM if how == "sigterm" else signal.SIGINT)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    s = mcap_read.scan(path)
    assert s.complete, s.loss_report()
    assert len(s.messages) == 30
    assert math.isclose(s.statistics.message_count, 30)
