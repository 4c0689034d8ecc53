"""Hooks that put the fatigue and VIV monitors (:mod:`drillriser_ros.ros.fatigue_monitor`)
into the live node and into replay with a few lines each (create, observe every step,
publish ``riser/fatigue``, add the ``fatigue`` and ``viv`` statuses, save at close)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from ..model.config import Case, with_overrides
from ..model.postpro import Snapshot
from .fatigue_monitor import (
    FATIGUE_TOPIC,
    FatigueMonitor,
    VivMonitor,
    fatigue_cloud,
    fatigue_columns,
)


class NodeHook:
    """Fatigue and VIV monitoring inside :class:`~drillriser_ros.ros.node.TwinNode`.

    Declares the node parameters ``fatigue.state_file`` (string, '' = not persisted) and
    ``fatigue.publish_period`` [s]; creates ``riser/fatigue``; adds the ``fatigue`` and
    ``viv`` statuses to the node's diagnostics updater.
    """

    def __init__(self, node: Any) -> None:
        from rcl_interfaces.msg import ParameterDescriptor
        from sensor_msgs.msg import PointCloud2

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
        from .node import STATE_QOS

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
        self.node._publish(self.pub, FATIGUE_TOPIC,
                           fatigue_cloud(self.fatigue, self.viv.damage_rate(), hdr), stamp_ns)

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


class ReplayHook:
    """The same monitoring in :func:`drillriser_ros.replay.replay` (modes computed at once,
    so a replay is deterministic)."""

    def __init__(self, case: Case, twin: Any, logger: Any,
                 state_path: str | Path | None = None) -> None:
        from .node import STATE_QOS

        self.twin = twin
        self.logger = logger
        self.fatigue = FatigueMonitor(case, twin.structure, state_path)
        self.viv = VivMonitor(case, background=False, current=twin.sea.current)
        self._last_publish = -math.inf
        self._statuses: tuple | None = None
        self._columns: tuple | None = None
        logger.add_topic(FATIGUE_TOPIC, "sensor_msgs/msg/PointCloud2", STATE_QOS)

    def observe(self, snap: Snapshot, dt: float) -> None:
        """After every model step."""
        self.fatigue.observe(snap, dt)

    def statuses(self, updater: Any) -> list:
        """The ``fatigue`` and ``viv`` statuses (asked for at every publication: the
        monitors cache their results, and the statuses are rebuilt only when one changed)."""
        fat = self.fatigue.status()
        viv = self.viv.status(self.twin.sea.current)
        cached = self._statuses
        if cached is not None and cached[0] is fat and cached[1] is viv and \
                cached[2] == updater.status:
            return list(cached[3])
        out = [updater.status("fatigue", *fat), updater.status("viv", *viv)]
        self._statuses = (fat, viv, updater.status, out)
        return list(out)

    def columns(self) -> dict:
        """The columns of ``riser/fatigue`` (:func:`fatigue_columns`), recomputed only when
        a block was counted or the VIV screening changed."""
        rate = self.viv.damage_rate()
        c = self.fatigue.counter
        key = (self.fatigue.blocks, c.duration, c.damage, rate)
        cached = self._columns
        if cached is not None and cached[0][:2] == key[:2] and cached[0][2] is key[2] and \
                cached[0][3] is key[3]:
            return cached[1]
        cols = fatigue_columns(self.fatigue, rate)
        self._columns = (key, cols)
        return cols

    def publish(self, stamp_ns: int, now: float, period: float = 1.0) -> None:
        """Write ``riser/fatigue`` at ``stamp_ns`` (model time ``now`` [s]) every ``period``."""
        if now - self._last_publish < period - 1e-9:
            return
        self._last_publish = now
        from builtin_interfaces.msg import Time

        from . import conversions as conv

        sec, nsec = divmod(stamp_ns, 1_000_000_000)
        hdr = conv.header(Time(sec=int(sec), nanosec=int(nsec)), conv.FRAME_ID)
        # a draft: the bytes of fatigue_cloud()'s message, without building it
        self.logger.log(FATIGUE_TOPIC, conv.cloud_draft(self.columns(), hdr), stamp_ns)

    def close(self) -> None:
        """Count the partial block and save the state."""
        self.fatigue.close()

