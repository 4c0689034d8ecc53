"""The node's outputs for one replayed snapshot, encoded and written to the replay's logger.

The four topics written at every publication (``riser/joint_states``, ``riser/profile``,
``drillstring/profile``, ``riser/markers``) keep their layout from one publication to the
next: the same number of points, the same constants; only the stamp and the arrays change.
Each is encoded once as a :class:`~drillriser_ros.io.mcap.cdr.Template` per layout, and
later publications replace the marked fields' bytes in place (the bytes of encoding the
message whole: a test holds them equal to the rclpy message's). ``/diagnostics`` is built as a
draft when due.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from builtin_interfaces.msg import Time

from ..case.schema import Case
from ..interface import DIAG_TOPIC, DS_CLOUD_TOPIC, JOINT_TOPIC, MARKER_TOPIC, RISER_CLOUD_TOPIC
from ..io.mcap.cdr import LayoutChanged, Template
from ..io.mcap.drafts import Draft, Frozen
from ..messages import conversions as conv
from ..monitors import params as prm
from ..monitors.diagnostics import Updater

#: Most templates kept per topic (``riser/markers`` has one per number of contact points).
MAX_TEMPLATES = 512


class Templates:
    """CDR templates per (topic, layout key); :meth:`bytes` gives a message's bytes."""

    def __init__(self) -> None:
        self._by_key: dict[tuple[str, Any], Template] = {}
        #: Templates made (a new layout, or a layout that changed under its key).
        self.made = 0

    def bytes(self, topic: str, key: Any, draft: Callable[[], Draft],
              values: dict[str, Any], cache: dict | None = None) -> bytes:
        """The bytes of ``topic``'s message: rendered from the template of ``key`` with
        ``values``, or, for a new layout, encoded from ``draft()`` (the message with its
        changing fields marked), which becomes the template. ``cache``: see
        :meth:`~drillriser_ros.io.mcap.cdr.Template.render`."""
        t = self._by_key.get((topic, key))
        if t is not None:
            try:
                return t.render(values, cache)
            except LayoutChanged:
                pass
        if len(self._by_key) >= MAX_TEMPLATES:
            self._by_key.clear()
        t = self._by_key[(topic, key)] = Template(draft())
        self.made += 1
        return t.base


class Outputs:
    """Writes one publication of the node's outputs for a snapshot to ``logger``."""

    def __init__(self, logger: Any, case: Case, settings: Any, params: dict,
                 hardware_id: str, node_name: str) -> None:
        self._time = Time
        self.conv = conv
        self.logger = logger
        self.case = case
        self.settings = settings
        self.limits = prm.limits_from(params)
        self.allowable = self.limits.von_mises_fraction * case.riser.yield_strength
        self.updater = Updater(node_name, hardware_id, float(params["diagnostics_period"]))
        self.node_name = node_name
        self.hardware_id = hardware_id
        self.templates = Templates()

    def publish(self, snap: Any, stamp_ns: int, levels: list,
                statuses: Callable[[], list], now: float) -> None:
        """Write one publication; ``levels`` (name and level of every status) decide whether
        ``/diagnostics`` is due, and only then are the full ``statuses()`` built."""
        conv = self.conv
        sec, nsec = divmod(stamp_ns, 1_000_000_000)
        hdr = conv.header(self._time(sec=int(sec), nanosec=int(nsec)), conv.FRAME_ID)
        log = self.logger.log  # publish time = header stamp
        shared: dict = {}  # the header's encodings, shared by this publication's messages

        def tpl(topic: str, key: Any, draft: Callable[[], Draft], values: dict) -> bytes:
            return self.templates.bytes(topic, key, draft, values, shared)
        allowable = self.allowable

        values: dict[str, Any] = conv.joint_state_fields(snap)
        values["header"] = hdr
        log(JOINT_TOPIC, tpl(JOINT_TOPIC, None,
                             lambda: conv.joint_state_draft(snap, hdr, marked=True), values),
            stamp_ns, publish_time=stamp_ns)
        pipes = [(RISER_CLOUD_TOPIC, snap.riser)]
        if snap.drillstring is not None:
            pipes.append((DS_CLOUD_TOPIC, snap.drillstring))
        for topic, pipe in pipes:
            n, data = conv.pipe_cloud_data(snap, pipe, allowable)
            log(topic, tpl(topic, n, lambda p=pipe: conv.cloud_draft(
                conv.pipe_columns(snap, p, allowable), hdr, marked=True),
                {"header": hdr, "data": data}), stamp_ns, publish_time=stamp_ns)
        if self.settings.markers:
            ex = self.settings.marker_exaggeration
            key, values = conv.markers_values(snap, ex, allowable)
            values["header"] = hdr
            log(MARKER_TOPIC, tpl(MARKER_TOPIC, key, lambda: conv.markers_draft(
                snap, hdr, ex, allowable, marked=True), values), stamp_ns,
                publish_time=stamp_ns)
        if self.updater.due(now, levels):
            full = statuses()
            log(DIAG_TOPIC, conv.diagnostic_array_draft(full, Frozen(hdr)), stamp_ns,
                publish_time=stamp_ns)
            self.updater.mark_published(now, full)
