"""Play a recording onto live ROS topics at its recorded timing (like ``ros2 bag play``)."""

from __future__ import annotations

import importlib
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import rclpy
from rclpy.executors import SingleThreadedExecutor

from ..interface import SENSOR_QOS, input_name
from ..io.mcap import read as mcap_read
from ..io.mcap import schemas as mcap_schemas
from ..io.mcap.qos import parse_qos_yaml
from .qos import rclpy_qos


def publish(rec_path: str | Path, rate: float = 1.0, all_topics: bool = False,
            context: Any = None, stop: Callable[[], bool] | None = None,
            node_name: str = "drillriser_replay", wait_subscribers: float = 0.0
            ) -> dict[str, int]:
    """Play a recording onto live ROS topics at its recorded timing (like ``ros2 bag play``).

    Each topic gets a publisher of its recorded type with the QoS recorded in its channel's
    ``offered_qos_profiles`` (sensor-data QoS when there is none). Payloads are published as
    recorded (raw CDR). Only the input topics unless ``all_topics``.

    Parameters
    ----------
    rate
        Playback speed (1 = recorded timing; 0 = as fast as possible).
    context
        An initialised rclpy Context (default: the global one).
    stop
        Called between messages; True stops the playback.
    wait_subscribers
        Wait up to this long [s] for every publisher to have a subscriber before playing
        (volatile topics: messages sent before discovery are lost).

    Returns
    -------
    {topic: messages published}
    """
    s = mcap_read.scan(rec_path)
    msgs = mcap_read.sorted_messages(s)
    node = rclpy.create_node(node_name, context=context)
    pubs: dict[int, Any] = {}
    count: dict[str, int] = {}
    try:
        for cid, ch in s.channels.items():
            if not all_topics and input_name(ch.topic) is None:
                continue
            sch = s.schemas.get(ch.schema_id)
            if sch is None or ch.message_encoding != "cdr":
                continue
            pkg, typ = mcap_schemas.split_type(sch.name)
            cls = getattr(importlib.import_module(f"{pkg}.msg"), typ)
            try:
                profiles = parse_qos_yaml(ch.metadata.get("offered_qos_profiles", ""))
            except Exception:  # noqa: BLE001
                profiles = []
            qos = rclpy_qos(profiles[0] if profiles else SENSOR_QOS)
            pubs[cid] = node.create_publisher(cls, ch.topic, qos)
            count[ch.topic] = 0
        if not msgs:
            return count
        if wait_subscribers > 0:
            ex = SingleThreadedExecutor(context=node.context)
            ex.add_node(node)
            end = time.monotonic() + wait_subscribers
            while time.monotonic() < end and any(p.get_subscription_count() == 0
                                                 for p in pubs.values()):
                ex.spin_once(timeout_sec=0.05)
            ex.shutdown()
        t0 = msgs[0].log_time
        wall0 = time.perf_counter()
        for m in msgs:
            pub = pubs.get(m.channel_id)
            if pub is None:
                continue
            if stop is not None and stop():
                break
            if rate > 0:
                ahead = (m.log_time - t0) / 1e9 / rate - (time.perf_counter() - wall0)
                if ahead > 0:
                    time.sleep(ahead)
            pub.publish(m.data)
            count[m.topic] += 1
    finally:
        node.destroy_node()
    return count
