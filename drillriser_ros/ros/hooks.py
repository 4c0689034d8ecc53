"""What attaches the live monitors to :class:`~drillriser_ros.ros.node.TwinNode`: the fatigue and
VIV monitors (:mod:`drillriser_ros.monitors.fatigue`: create, observe every step, publish
``riser/fatigue``, add the ``fatigue`` and ``viv`` statuses, save at close) and the watch circle
(:mod:`drillriser_ros.monitors.watch_circle`: its parameters, ``riser/watch_circle`` and its
statuses). The replay's counterpart is :mod:`drillriser_ros.replay.hooks`."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from sensor_msgs.msg import PointCloud2
from visualization_msgs.msg import MarkerArray

from ..assessments import operability as op
from ..case.checks import with_overrides
from ..engine.postpro import Snapshot
from ..messages import conversions as conv
from ..messages.conversions import pack_cloud
from ..messages.watch_circle import watch_circle_markers
from ..monitors.diagnostics import Status
from ..monitors.fatigue import FATIGUE_TOPIC, FatigueMonitor, VivMonitor, fatigue_columns
from ..monitors.watch_circle import TOPIC, WatchCircleManager, parameter_defaults
from .qos import STATE_QOS


def operating_parameters(node: Any) -> dict[str, float]:
    """The riser and drillstring top tension ratios [-] and the weight on bit [N] of the
    node's ``operating.*`` parameters (what the background jobs assume)."""
    g = node.get_parameter
    return {"riser_top_tension_ratio": float(g("operating.riser_top_tension_ratio").value),
            "drillstring_top_tension_ratio":
                float(g("operating.drillstring_top_tension_ratio").value),
            "weight_on_bit": float(g("operating.weight_on_bit").value)}

class NodeHook:
    """Fatigue and VIV monitoring inside :class:`~drillriser_ros.ros.node.TwinNode`.

    Declares the node parameters ``fatigue.state_file`` (string, '' = not persisted) and
    ``fatigue.publish_period`` [s]; creates ``riser/fatigue``; adds the ``fatigue`` and
    ``viv`` statuses to the node's diagnostics updater.
    """

    def __init__(self, node: Any) -> None:
        node.declare_parameter("fatigue.state_file", "", ParameterDescriptor(
            description="fatigue state file to continue from and save to ('' = none)",
            read_only=True))
        node.declare_parameter("fatigue.publish_period", 1.0, ParameterDescriptor(
            description="period of riser/fatigue [s]"))
        self.node = node
        path = str(node.get_parameter("fatigue.state_file").value or "") or None
        self.fatigue = FatigueMonitor(node.case, node.twin.structure, path, threaded=True)
        self._operating = self._operating_values()
        self.viv = VivMonitor(node.case, background=True, current=node.twin.sea.current)
        self.pub = node.create_publisher(PointCloud2, FATIGUE_TOPIC, STATE_QOS)
        self._last_publish = -math.inf
        node.updater.add(self.statuses)
        node.get_logger().info(f"fatigue: {self.fatigue.spots.count} hot spots, "
                               f"{self.fatigue.state_message}")

    def observe(self, snap: Snapshot, dt: float) -> None:
        """After every model step."""
        self.fatigue.observe(snap, dt)

    def resync(self) -> None:
        """After the twin jumped to a static state (engine thread): end the stress sequence."""
        self.fatigue.discontinuity()

    def publish(self, hdr: Any, stamp_ns: int, now: float) -> None:
        """From the publish timer: ``riser/fatigue`` every ``fatigue.publish_period``."""
        period = float(self.node.get_parameter("fatigue.publish_period").value)
        if now - self._last_publish < period - 1e-9:
            return
        self._last_publish = now
        cloud = pack_cloud(fatigue_columns(self.fatigue, self.viv.damage_rate()), hdr)
        self.node._publish(self.pub, FATIGUE_TOPIC, cloud, stamp_ns)

    def _operating_values(self) -> dict[str, float]:
        """The operator's live top tensions and weight on bit as case keys."""
        get = self.node.get_parameter
        return {"riser.top_tension_ratio": float(get("operating.riser_top_tension_ratio").value),
                "drillstring.top_tension_ratio":
                    float(get("operating.drillstring_top_tension_ratio").value),
                "drillstring.weight_on_bit": float(get("operating.weight_on_bit").value)}

    def _follow_operating(self) -> None:
        """Recompute the VIV modes (in the background) after a change of top tension."""
        now = self._operating_values()
        if now == self._operating:
            return
        self._operating = now
        case = with_overrides(self.node.case, now)
        self.viv = VivMonitor(case, background=True, current=self.node.twin.sea.current)

    def statuses(self) -> list:
        """The ``fatigue`` and ``viv`` statuses."""
        self._follow_operating()
        up = self.node.updater
        out = [up.status("fatigue", *self.fatigue.status())]
        out.append(up.status("viv", *self.viv.status(self.node.twin.sea.current)))
        return out

    def close(self) -> None:
        """Count the partial block and save the state."""
        self.fatigue.close()


def _descriptor(name: str, default: Any) -> Any:
    """A read-only ParameterDescriptor with the field's doc, unit and (finite) range."""
    key = name.split(".", 1)[1]
    meta = {f.name: f.metadata for f in dataclasses.fields(op.Operability)}.get(key) or {}
    docs = {"enabled": "compute the watch circle and tension advice in a background process",
            "offset_threshold": "offset change that re-runs the tension advice [m]",
            "dynamic_allowance": "subtract the wave-frequency amplitude of each check"}
    text = docs.get(key) or f"{meta.get('doc', key)} [{meta.get('unit', '-')}]"
    d = ParameterDescriptor(description=f"{text} (read at start; docs/operability.md)",
                            read_only=True)
    lo, hi = meta.get("lo", -math.inf), meta.get("hi", math.inf)
    if math.isfinite(lo) and math.isfinite(hi) and not isinstance(default, bool):
        if isinstance(default, int):
            d.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
        else:
            d.floating_point_range = [FloatingPointRange(from_value=float(lo),
                                                         to_value=float(hi), step=0.0)]
    return d


class NodeWatchCircle:
    """The watch circle of a running :class:`~drillriser_ros.ros.node.TwinNode`.

    Declares the ``operability.*`` parameters, publishes ``riser/watch_circle`` (through
    the node's ``_publish``, so recorders get it) and adds the two statuses to the node's
    diagnostics updater; a 1 Hz timer polls the worker. Attach with :func:`attach`.
    """

    def __init__(self, node: Any) -> None:
        self.node = node
        for name, default in parameter_defaults().items():
            if not node.has_parameter(name):
                node.declare_parameter(name, default, _descriptor(name, default))
        values = {k[len("operability."):]: node.get_parameter(k).value
                  for k in parameter_defaults()}
        self.enabled = bool(values.pop("enabled"))
        threshold = float(values.pop("offset_threshold"))
        settings = op.operability_from_dict(values)
        self.manager = WatchCircleManager(node.case, settings, node.limits,
                                          offset_threshold=threshold)
        self.pub = node.create_publisher(MarkerArray, TOPIC, STATE_QOS)
        node.updater.add(self._statuses)
        self.timer = node.create_timer(1.0, self._tick) if self.enabled else None

    def _operating(self) -> dict[str, float]:
        return operating_parameters(self.node)

    def _tick(self) -> None:
        node = self.node
        now = node.now()
        if now <= 0.0:
            return
        twin = node.twin
        snap = node.snapshot
        m = self.manager
        m.limits = node.limits
        with node.engine.inputs_lock:  # the bow's direction for the drive-off, when fresh
            imu = node.inputs.slots["vessel_imu"]
            heading = None if imu.value is None or imu.stale(now) else float(imu.value)
        m.observe(now, snap.vessel_offset, heading=heading)
        m.poll(now, twin.inputs, twin.sea.current[-1], self._operating())
        circle = m.live_circle()
        if circle is None:
            return
        hdr = conv.header(node.get_clock().now().to_msg(), node.frame_id)
        msg = watch_circle_markers(circle, m.offset, list(m.trail), hdr,
                                   node.case.water_depth)
        publish = getattr(node, "_publish", None)  # the node's publish-and-record path
        if publish is None:
            self.pub.publish(msg)
        else:
            publish(self.pub, TOPIC, msg, node.get_clock().now().nanoseconds)

    def _statuses(self) -> list[Status]:
        if not self.enabled:
            return []
        return self.manager.statuses(self.node.updater.status, self.node.now())

    def close(self) -> None:
        """Stop the worker process."""
        self.manager.close()


def attach(node: Any) -> NodeWatchCircle | None:
    """Attach the live watch circle to ``node`` (None if ``operability.enabled`` is false
    or the settings are invalid: the node runs on without it and logs why)."""
    try:
        wc = NodeWatchCircle(node)
    except (ValueError, TypeError) as exc:
        node.get_logger().error(f"watch circle disabled: {exc}")
        return None
    return wc
