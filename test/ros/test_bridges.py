"""The bridges end to end on loopback: a test sender on 127.0.0.1 (UDP NMEA, TCP WITS) ->
bridge node -> a test subscriber in rclpy; and the links' reconnection under a peer that
connects and disconnects in a loop, a server that is not there, a serial device that is gone.

Own domain (``DRILLRISER_TEST_BRIDGES_DOMAIN_ID``, default 81), loopback discovery and the
loopback-only DDS profile from the top-level conftest.
"""

from __future__ import annotations

import math
import os
import socket
import threading
import time

import pytest

from drillriser_ros.io import links, rig_feed, wits

pytestmark = pytest.mark.ros

DOMAIN_ID = int(os.environ.get("DRILLRISER_TEST_BRIDGES_DOMAIN_ID", "81"))
#: Wall-clock bound on any wait (a safety net, never asserted on).
WAIT_S = 20.0


@pytest.fixture
def bridge_context(make_ros_context):
    return make_ros_context(DOMAIN_ID)


class Probe:
    """A subscriber node and one executor spinning it with the bridge under test."""

    def __init__(self, context, bridge, topics: dict[str, type]) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor

        from drillriser_ros.ros.qos import SENSOR_QOS, STATE_QOS

        self.node = rclpy.create_node("drillriser_bridge_probe", context=context)
        self.got: dict[str, list] = {t: [] for t in topics}
        self.diagnostics: list = []
        for topic, cls in topics.items():
            self.node.create_subscription(cls, topic, self.got[topic].append, SENSOR_QOS)
        self.node.create_subscription(DiagnosticArray, "/diagnostics",
                                      self.diagnostics.append, STATE_QOS)
        self.bridge = bridge
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(bridge)
        self.executor.add_node(self.node)

    def spin_until(self, cond, what: str) -> None:
        deadline = time.monotonic() + WAIT_S
        while time.monotonic() < deadline:
            if cond():
                return
            self.executor.spin_once(timeout_sec=0.02)
        raise AssertionError(f"timed out waiting for {what}")

    def matched(self) -> bool:
        """The bridge's publishers have found the probe's subscriptions."""
        pubs = [p for p in self.bridge.publishers
                if p.topic_name not in ("/rosout", "/parameter_events")]
        return bool(pubs) and all(p.get_subscription_count() > 0 for p in pubs)

    def status(self, name: str):
        for arr in reversed(self.diagnostics):
            for s in arr.status:
                if s.name == name:
                    return s
        return None

    def close(self) -> None:
        self.executor.shutdown()
        self.bridge.destroy_node()
        self.node.destroy_node()


def test_nmea_bridge_udp_to_fix_and_imu(bridge_context):
    from sensor_msgs.msg import Imu, NavSatFix, NavSatStatus

    from drillriser_ros.messages.conversions import status_level
    from drillriser_ros.messages.rig import yaw_of
    from drillriser_ros.ros.bridges import NmeaBridgeNode

    source = links.UdpSource("127.0.0.1", 0)  # an ephemeral port on loopback
    bridge = NmeaBridgeNode(source, context=bridge_context, diagnostics_period=0.2)
    probe = Probe(bridge_context, bridge, {"vessel/fix": NavSatFix, "vessel/imu": Imu})
    sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        bridge.start()
        probe.spin_until(probe.matched, "discovery")
        lat, lon, heading = 28.1234567, -88.7654321, 300.0

        def send() -> None:
            t = time.time()
            text = rig_feed.gnss_epoch(lat, lon, heading, t % 86400.0, 10.0, 0.5) + \
                "$GPGGA,garbage*00\r\n" + rig_feed.sentence("GPGSV,1,1,01,03,03,111,00")
            sender.sendto(text.encode() + b"\xff\x00\r\n", source.address)

        deadline = time.monotonic() + WAIT_S
        while not (probe.got["vessel/fix"] and probe.got["vessel/imu"]):
            assert time.monotonic() < deadline, "no fix / imu received"
            send()
            for _ in range(10):
                probe.executor.spin_once(timeout_sec=0.02)
        fix = probe.got["vessel/fix"][-1]
        assert fix.latitude == pytest.approx(lat, abs=1e-7)  # 5 decimals of minutes
        assert fix.longitude == pytest.approx(lon, abs=1e-7)
        assert fix.status.status == NavSatStatus.STATUS_FIX
        assert fix.status.service == NavSatStatus.SERVICE_GPS
        assert fix.position_covariance_type == NavSatFix.COVARIANCE_TYPE_APPROXIMATED
        stamp = fix.header.stamp.sec + fix.header.stamp.nanosec * 1e-9
        assert abs(stamp - time.time()) < 5.0
        imu = probe.got["vessel/imu"][-1]
        assert math.degrees(yaw_of(imu)) == pytest.approx(90.0 - heading + 360.0)
        assert imu.angular_velocity_covariance[0] == -1.0
        c = bridge.reader.counts
        assert c.rejected["bad_checksum"] >= 1 and c.rejected["not_ascii"] >= 1
        assert c.unused["GSV"] >= 1
        probe.spin_until(lambda: probe.status("drillriser nmea-bridge: input") is not None,
                         "the input status")
        st = probe.status("drillriser nmea-bridge: input")
        kv = {v.key: v.value for v in st.values}
        assert int(kv["rejected.bad_checksum"]) >= 1 and int(kv["accepted.GGA"]) >= 1
        assert kv["source"].startswith("udp 127.0.0.1:")
        assert status_level(st) in (0, 1)  # WARN while garbage arrives, OK in a quiet period
    finally:
        sender.close()
        probe.close()


class WitsServer:
    """A WITS server on 127.0.0.1: each accepted client gets ``frames`` (after ``delay``
    seconds) and is closed."""

    def __init__(self, frames: list[str], keep_open: float = 0.0, delay: float = 0.0) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(4)
        self.sock.settimeout(0.2)
        self.port = self.sock.getsockname()[1]
        self.frames, self.keep_open, self.delay = frames, keep_open, delay
        self.clients = 0
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        while not self.stop.is_set():
            try:
                conn, _ = self.sock.accept()
            except TimeoutError:
                continue
            self.clients += 1
            with conn:
                self.stop.wait(self.delay)
                try:
                    for f in self.frames:
                        conn.sendall(f.encode())
                        time.sleep(0.05)
                except (BrokenPipeError, ConnectionResetError):
                    continue  # the bridge hung up (it reconnects, or the test is over)
                self.stop.wait(self.keep_open)
        self.sock.close()

    def close(self) -> None:
        self.stop.set()
        self.thread.join(timeout=2.0)


def test_wits_bridge_tcp_to_drilling_topics_and_reconnects(bridge_context):
    from std_msgs.msg import Float64

    from drillriser_ros.ros.bridges import WitsBridgeNode

    si = {"hook_load": 2.2e6, "weight_on_bit": 1.2e5, "rotary_speed": 110.0,
          "mud_density": 1450.0, "tensioner_load": 8.5e6}
    m = wits.default_mapping("imperial")
    frames = ["&&\r\n0114 1\r\n", rig_feed.wits_frame_si(si, m),  # a frame without its end
              "&&\r\n0199123\r\n0120abc\r\n!!\r\n"]
    server = WitsServer(frames)  # closes after each client: the bridge reconnects
    topics = {"drilling/hook_load": Float64, "drilling/weight_on_bit": Float64,
              "drilling/rotary_speed": Float64, "drilling/mud_density": Float64,
              "riser/tensioner_load": Float64}
    source = links.TcpClientSource("127.0.0.1", server.port)
    bridge = WitsBridgeNode(source, m, context=bridge_context, diagnostics_period=0.2)
    probe = Probe(bridge_context, bridge, topics)
    try:
        probe.spin_until(probe.matched, "discovery")
        bridge.start()
        probe.spin_until(lambda: all(probe.got.values()) and source.counts.connects >= 2,
                         "drilling values and a reconnection")
        got = {t.split("/")[1]: probe.got[t][-1].data for t in topics}
        assert got == pytest.approx(si, rel=1e-5)
        c = bridge.reader.counts
        assert c.unterminated_frames >= 1
        assert c.rejected["unknown_item"] >= 1 and c.rejected["malformed_item"] >= 1
        assert source.counts.disconnects >= 1
        probe.spin_until(lambda: probe.status("drillriser wits-bridge: input") is not None,
                         "the input status")
        kv = {v.key: v.value for v in probe.status("drillriser wits-bridge: input").values}
        assert int(kv["accepted.hook_load"]) >= 1 and kv["units"] == "imperial"
    finally:
        probe.close()
        server.close()


def test_listener_survives_a_peer_connecting_in_a_loop():
    src = links.TcpListenSource("127.0.0.1", 0)
    stop = threading.Event()
    got: list[bytes] = []
    ends: list[int] = []
    t = src.start(stop, lambda d, _: got.append(d), lambda: ends.append(1))
    try:
        for _ in range(20):
            with socket.create_connection(src.address, timeout=2.0):
                pass
        with socket.create_connection(src.address, timeout=2.0) as s:
            s.sendall(b"&&\r\n0120100\r\n!!\r\n")
        deadline = time.monotonic() + WAIT_S
        while src.counts.disconnects < 21 and time.monotonic() < deadline:
            time.sleep(0.02)
        assert src.counts.connects == 21 and src.counts.disconnects == 21
        assert b"".join(got) == b"&&\r\n0120100\r\n!!\r\n" and len(ends) == 21
    finally:
        stop.set()
        t.join(timeout=2.0)
    assert not t.is_alive()


def test_backoff_when_nothing_answers_or_the_device_is_gone():
    b = links.Backoff()
    delays = [b.next() for _ in range(8)]
    assert delays == [0.5, 1.0, 2.0, 4.0, 8.0, 10.0, 10.0, 10.0]
    with socket.socket() as s:  # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    for src in (links.TcpClientSource("127.0.0.1", port),
                links.SerialSource("/dev/drillriser-no-such-device", 9600)):
        stop = threading.Event()
        t = src.start(stop, lambda d, _: None, lambda: None)
        time.sleep(1.8)  # attempts at 0, 0.5, 1.5 s
        stop.set()
        t.join(timeout=2.0)
        assert not t.is_alive()
        assert 2 <= src.counts.failures <= 4, src.describe()
        assert not src.counts.connected and src.counts.last_error


def test_serial_device_that_vanishes_is_reopened(tmp_path):
    """A pyserial URL (socket://) stands in for the device: it goes away and comes back."""
    # pyserial empties the input buffer when it opens a port: the frame comes a little later
    server = WitsServer([rig_feed.wits_frame({"0120": 60.0})], delay=0.3)
    src = links.SerialSource(f"socket://127.0.0.1:{server.port}", 9600)
    stop = threading.Event()
    got: list[bytes] = []
    t = src.start(stop, lambda d, _: got.append(d), lambda: None)
    try:
        deadline = time.monotonic() + WAIT_S
        while src.counts.connects < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert src.counts.connects >= 2 and src.counts.disconnects >= 1
        assert b"0120" in b"".join(got)
    finally:
        stop.set()
        t.join(timeout=2.0)
        server.close()
