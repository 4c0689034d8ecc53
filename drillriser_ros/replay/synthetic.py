"""A synthetic rig feed written by another writer (``mcap_ros2``): tests, docs, benchmarks."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from ..io.mcap import schemas as mcap_schemas


def write_synthetic_recording(path: str | Path, duration: float, *, offset_rate: float = 1.0,
                              sea_state_every: float = 60.0, water_depth: float = 2000.0,
                              start_ns: int = 1_700_000_000_000_000_000,
                              profile: bool = True) -> int:
    """A rig feed written by another writer (``mcap_ros2.writer.Writer``, as ``ros2 bag
    record`` would: ros2 profile, no QoS metadata): vessel offset at ``offset_rate`` [Hz],
    wave, current, wind (and a current profile) every ``sea_state_every`` [s].

    The values are smooth deterministic functions of time (slow drift of the vessel within
    1 % of ``water_depth``, a sea that builds and eases). Returns the number of messages.
    """
    from mcap_ros2.writer import Writer  # mcap_ros2 is optional (tests and benchmarks)

    defs = {t: mcap_schemas.definition_text(t) for t in
            ("geometry_msgs/msg/PointStamped", "geometry_msgs/msg/Vector3Stamped",
             "std_msgs/msg/Float64MultiArray")}
    n = 0
    with open(path, "wb") as f:
        w = Writer(f)
        sch = {t: w.register_msgdef(t, d) for t, d in defs.items()}

        def header(t_ns: int) -> dict[str, Any]:
            return {"stamp": {"sec": t_ns // 1_000_000_000, "nanosec": t_ns % 1_000_000_000},
                    "frame_id": "well"}

        def vec(topic: str, t_ns: int, x: float, y: float, z: float) -> None:
            w.write_message(topic, sch["geometry_msgs/msg/Vector3Stamped"],
                            {"header": header(t_ns), "vector": {"x": x, "y": y, "z": z}},
                            log_time=t_ns, publish_time=t_ns)

        steps = int(math.floor(duration * offset_rate + 1e-9))
        sea_period = max(int(round(sea_state_every * offset_rate)), 1)
        for j in range(steps + 1):
            t = j / offset_rate
            t_ns = start_ns + int(round(t * 1e9))
            if j % sea_period == 0:
                build = 0.5 * (1 - math.cos(2 * math.pi * t / 3600.0))
                vec("/sea_state/wave", t_ns, 2.5 + 1.5 * build, 8.5 + 1.0 * build,
                    10.0 * math.sin(2 * math.pi * t / 1800.0))
                ang = math.radians(15.0 * math.sin(2 * math.pi * t / 2400.0))
                speed = 1.0 + 0.2 * build
                vec("/sea_state/current", t_ns, speed * math.cos(ang), speed * math.sin(ang), 0.0)
                vec("/sea_state/wind", t_ns, 5.0 + 3.0 * build, 1.0, 0.0)
                n += 3
                if profile:
                    rows = [(0.0, speed, 0.0), (0.3 * water_depth, 0.6 * speed, 0.05),
                            (water_depth, 0.0, 0.0)]
                    data = [float(v) for r in rows for v in r]
                    w.write_message("/sea_state/current_profile",
                                    sch["std_msgs/msg/Float64MultiArray"],
                                    {"layout": {"dim": [
                                        {"label": "depth", "size": len(rows),
                                         "stride": len(data)},
                                        {"label": "depth_m,east_m_s,north_m_s", "size": 3,
                                         "stride": 3}], "data_offset": 0}, "data": data},
                                    log_time=t_ns, publish_time=t_ns)
                    n += 1
            x = water_depth * (0.004 + 0.003 * math.sin(2 * math.pi * t / 600.0))
            y = water_depth * 0.002 * math.sin(2 * math.pi * t / 900.0)
            w.write_message("/vessel/offset", sch["geometry_msgs/msg/PointStamped"],
                            {"header": header(t_ns), "point": {"x": x, "y": y, "z": 0.0}},
                            log_time=t_ns, publish_time=t_ns)
            n += 1
        w.finish()
    return n
