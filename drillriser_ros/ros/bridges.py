"""The rig bridges as ROS 2 nodes: NMEA 0183 -> ``vessel/fix`` + ``vessel/imu``, WITS 0 ->
``drilling/*`` + ``riser/tensioner_load``; each reports its input on ``/diagnostics``.

A byte source (:mod:`drillriser_ros.io.links`) reads on its own thread and hands bytes to the
node, which cuts them into lines (:class:`~drillriser_ros.io.nmea.LineBuffer`), parses them
(:mod:`drillriser_ros.io.nmea`, :mod:`drillriser_ros.io.wits`) and publishes at once
(rclpy publishers may be used from any thread); the counters are guarded by one lock, which
the diagnostics timer also takes. Nothing the peer sends raises out of the handler.
"""

from __future__ import annotations

import threading
from collections.abc import Mapping
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from sensor_msgs.msg import Imu, NavSatFix
from std_msgs.msg import Float64

from ..assessments.limits import OK, STALE, WARN
from ..interface import DIAG_TOPIC, RIG_INPUTS
from ..io import links
from ..io.nmea import MAX_LINE_BYTES as NMEA_MAX_LINE_BYTES
from ..io.nmea import Course, Fix, Heading, LineBuffer, NmeaReader
from ..io.wits import MAX_LINE_BYTES as WITS_MAX_LINE_BYTES
from ..io.wits import WitsMapping, WitsReader, default_mapping
from ..messages import rig
from ..messages.conversions import diagnostic_array, header
from ..monitors.diagnostics import Status
from .qos import SENSOR_QOS, STATE_QOS

#: Period of the bridges' ``/diagnostics`` status [s].
DIAGNOSTICS_PERIOD_S = 1.0
#: Time without an accepted record after which the input status is STALE [s].
STALE_AFTER_S = 5.0


class BridgeNode(Node):
    """What both bridges share: the source thread, line cutting, the diagnostics status."""

    #: ``drillriser nmea-bridge`` / ``drillriser wits-bridge``.
    label = "bridge"

    def __init__(self, node_name: str, source: links.Source, max_line: int,
                 stale_after: float = STALE_AFTER_S,
                 diagnostics_period: float = DIAGNOSTICS_PERIOD_S, **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        self.source = source
        self.stale_after = float(stale_after)
        self.lock = threading.Lock()
        self.buffer = LineBuffer(max_line)
        self._too_long_seen = 0
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.last_accepted: float | None = None
        self.published = 0
        self._rejected_at_last_report = 0
        self._pub_diag = self.create_publisher(DiagnosticArray, DIAG_TOPIC, STATE_QOS)
        self.create_timer(float(diagnostics_period), self._on_diagnostics)

    # ------------------------------------------------------------------ source
    def start(self) -> None:
        """Start reading the source on its thread."""
        if self._thread is None:
            self._thread = self.source.start(self._stop, self._on_data, self._on_end)

    def stop(self) -> None:
        """Stop the source thread (waits for it briefly)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)

    def destroy_node(self) -> None:
        self.stop()
        super().destroy_node()

    def now_s(self) -> float:
        """The node's clock [s]."""
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_data(self, data: bytes, datagram: bool) -> None:
        received = self.now_s()
        with self.lock:
            lines = list(self.buffer.feed_datagram(data) if datagram
                         else self.buffer.feed(data))
            new = self.buffer.too_long - self._too_long_seen
            if new:
                self._too_long_seen = self.buffer.too_long
                self.reader.dropped_too_long(new)
            for line in lines:
                try:
                    self.handle_line(line, received)
                except Exception as exc:  # noqa: BLE001 - a publisher error must not end us
                    self.get_logger().error(f"{self.label}: {type(exc).__name__}: {exc}",
                                            throttle_duration_sec=10.0)

    def _on_end(self) -> None:
        with self.lock:
            self.buffer.reset()
            self.end_of_stream()

    # ------------------------------------------------------------------ per bridge
    reader: Any

    def handle_line(self, line: bytes, received: float) -> None:  # pragma: no cover
        raise NotImplementedError

    def end_of_stream(self) -> None:
        """The connection ended: drop partial frames."""

    def rejected_total(self) -> int:
        return sum(self.reader.counts.rejected.values())

    def warn_total(self) -> int:
        """Rejections and events that make the status WARN when they grow."""
        return self.rejected_total()

    def extra_values(self) -> list[tuple[str, str]]:
        return []

    # ------------------------------------------------------------------ diagnostics
    def input_status(self, now: float) -> Status:
        """``drillriser <bridge>: input``: counts as key/values; WARN when anything was
        rejected since the last report, STALE without an accepted record for a while."""
        with self.lock:
            self.tick(now)
            rejected = self.rejected_total()
            warn = self.warn_total()
            recent = warn - self._rejected_at_last_report
            self._rejected_at_last_report = warn
            values = [("source", self.source.describe()), *self.source.counts.as_pairs(),
                      *self.reader.counts.as_pairs(), *self.extra_values(),
                      ("published", str(self.published)),
                      ("rejected_total", str(rejected))]
            age = None if self.last_accepted is None else now - self.last_accepted
        if age is None:
            level, text = STALE, f"nothing accepted yet from {self.source.describe()}"
        elif age > self.stale_after:
            level, text = STALE, f"nothing accepted for {age:.1f} s"
        elif recent:
            level, text = WARN, f"{recent} line(s) rejected or flagged in the last period"
        else:
            level, text = OK, "input accepted"
        if not self.source.counts.connected and self.source.counts.last_error:
            text += f"; link down ({self.source.counts.last_error})"
        values.append(("age_s", "never" if age is None else f"{age:.2f}"))
        return Status(f"{self.label}: input", level, text, self.source.describe(),
                      tuple(values))

    def tick(self, now: float) -> None:
        """Periodic work under the lock (frame timeouts)."""

    def _on_diagnostics(self) -> None:
        now = self.get_clock().now()
        status = self.input_status(now.nanoseconds * 1e-9)
        self._pub_diag.publish(diagnostic_array([status], header(now.to_msg(), "")))


class NmeaBridgeNode(BridgeNode):
    """NMEA 0183 (GGA, GNS, HDT, VTG) -> ``vessel/fix`` (NavSatFix), ``vessel/imu`` (Imu)."""

    label = "drillriser nmea-bridge"

    def __init__(self, source: links.Source, uere: Mapping[int, float] = rig.DEFAULT_UERE,
                 heading_sigma_deg: float = rig.DEFAULT_HEADING_SIGMA_DEG,
                 gnss_frame: str = rig.GNSS_FRAME, vessel_frame: str = rig.VESSEL_FRAME,
                 node_name: str = "drillriser_nmea_bridge", **kwargs: Any) -> None:
        self.reader = NmeaReader()
        super().__init__(node_name, source, NMEA_MAX_LINE_BYTES, **kwargs)
        self.uere = dict(uere)
        self.heading_sigma_deg = float(heading_sigma_deg)
        self.gnss_frame, self.vessel_frame = gnss_frame, vessel_frame
        self.last_course: Course | None = None
        self._pub_fix = self.create_publisher(NavSatFix, RIG_INPUTS["vessel_fix"].name,
                                              SENSOR_QOS)
        self._pub_imu = self.create_publisher(Imu, RIG_INPUTS["vessel_imu"].name, SENSOR_QOS)

    def handle_line(self, line: bytes, received: float) -> None:
        rec = self.reader.parse(line, received)
        if rec is None:
            return
        self.last_accepted = received
        if isinstance(rec, Fix):
            self._pub_fix.publish(rig.navsat_fix(rec, rig.stamp_msg(rec.stamp),
                                                 self.gnss_frame, self.uere))
            self.published += 1
        elif isinstance(rec, Heading):
            self._pub_imu.publish(rig.heading_imu(rec, rig.stamp_msg(received),
                                                  self.vessel_frame, self.heading_sigma_deg))
            self.published += 1
        else:
            self.last_course = rec

    def warn_total(self) -> int:
        """Rejected lines, and fixes lost, heading jumps, implausible or out-of-order times."""
        return self.rejected_total() + sum(self.reader.counts.events.values())

    def extra_values(self) -> list[tuple[str, str]]:
        c = self.last_course
        if c is None:
            return []
        return [("course_over_ground_deg", f"{c.course_deg:.1f}"),
                ("speed_over_ground_m_s", f"{c.speed:.2f}")]


class WitsBridgeNode(BridgeNode):
    """WITS level 0 -> ``drilling/hook_load``, ``drilling/weight_on_bit``,
    ``drilling/rotary_speed``, ``drilling/mud_density``, ``riser/tensioner_load`` (Float64,
    SI units)."""

    label = "drillriser wits-bridge"

    def __init__(self, source: links.Source, mapping: WitsMapping | None = None,
                 node_name: str = "drillriser_wits_bridge", **kwargs: Any) -> None:
        self.mapping = mapping or default_mapping()
        self.reader = WitsReader(self.mapping)
        super().__init__(node_name, source, WITS_MAX_LINE_BYTES, **kwargs)
        self._pubs = {item.name: self.create_publisher(Float64, RIG_INPUTS[item.name].name,
                                                       SENSOR_QOS)
                      for item in self.mapping.items.values()}

    def handle_line(self, line: bytes, received: float) -> None:
        values = self.reader.parse(line, received)
        if values is None:
            return
        self.last_accepted = received
        for name, v in values.items():
            self._pubs[name].publish(rig.float64(v))
            self.published += 1

    def end_of_stream(self) -> None:
        self.reader.reset()

    def tick(self, now: float) -> None:
        self.reader.timeout(now)

    def rejected_total(self) -> int:
        return sum(self.reader.counts.rejected.values()) + self.reader.counts.unterminated_frames

    def extra_values(self) -> list[tuple[str, str]]:
        return [("units", self.mapping.units)] + [
            (f"item.{i.name}", f"{i.code} [{i.unit}]") for i in self.mapping.items.values()]
