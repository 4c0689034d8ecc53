"""A synthetic rig feed written by another writer (``mcap_ros2``): tests, docs, benchmarks."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from ..io.mcap import schemas as mcap_schemas


def write_synthetic_recording(path: str | Path, duration: float, *, offset_rate: float = 1.0,
                              sea_state_every: float = 60.0, water_depth: float = 2000.0,
                              start_ns: int = 1_700_000_000_000_000_000,
                              profile: bool = True, surge_amplitude: float = 0.0,
                              surge_period: float = 9.0, wave_height: float | None = None,
                              wave_period: float | None = None,
                              wave_direction: float | None = None,
                              current_speed: float | None = None,
                              current_direction: float | None = None) -> int:
    """A rig feed written by another writer (``mcap_ros2.writer.Writer``, as ``ros2 bag
    record`` would: ros2 profile, no QoS metadata): vessel offset at ``offset_rate`` [Hz],
    wave, current, wind (and a current profile) every ``sea_state_every`` [s], for
    ``duration`` [s] from ``start_ns`` [ns].

    The values are smooth deterministic functions of time t [s]: a slow drift of the vessel
    within 1 % of ``water_depth`` [m] (east 0.4 % +/- 0.3 % at a 600 s period, north +/- 0.2 %
    at 900 s), a sea that builds and eases over an hour (waves 2.5 -> 4 m, 8.5 -> 9.5 s,
    direction +/- 10 deg; current 1.0 -> 1.2 m/s, direction +/- 15 deg; wind 5 -> 8 m/s).

    Real-sea options (the defaults leave the feed as above, byte for byte):

    surge_amplitude, surge_period
        A surge ``surge_amplitude`` sin(2 pi t / ``surge_period``) [m, s] added to the east
        offset (0: none).
    wave_height, wave_period, wave_direction
        Hold the wave's height [m], period [s] or direction of travel [deg] at this value.
    current_speed, current_direction
        Hold the surface current's speed [m/s] or direction (towards, from east through
        north) [deg] at this value; the current profile (``profile``) then follows that
        direction too.

    Returns the number of messages.
    """
    from mcap_ros2.writer import Writer  # mcap_ros2 is optional (tests and benchmarks)

    if surge_amplitude and not surge_period > 0:
        raise ValueError(f"surge_period must be > 0 s, got {surge_period!r}")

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
                vec("/sea_state/wave", t_ns,
                    2.5 + 1.5 * build if wave_height is None else float(wave_height),
                    8.5 + 1.0 * build if wave_period is None else float(wave_period),
                    10.0 * math.sin(2 * math.pi * t / 1800.0) if wave_direction is None
                    else float(wave_direction))
                ang = math.radians(15.0 * math.sin(2 * math.pi * t / 2400.0)
                                   if current_direction is None else float(current_direction))
                speed = 1.0 + 0.2 * build if current_speed is None else float(current_speed)
                vec("/sea_state/current", t_ns, speed * math.cos(ang), speed * math.sin(ang), 0.0)
                vec("/sea_state/wind", t_ns, 5.0 + 3.0 * build, 1.0, 0.0)
                n += 3
                if profile:
                    if current_direction is None:  # the default feed's profile, along east
                        rows = [(0.0, speed, 0.0), (0.3 * water_depth, 0.6 * speed, 0.05),
                                (water_depth, 0.0, 0.0)]
                    else:
                        ce, cn = speed * math.cos(ang), speed * math.sin(ang)
                        rows = [(0.0, ce, cn), (0.3 * water_depth, 0.6 * ce, 0.6 * cn),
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
            if surge_amplitude:
                x += surge_amplitude * math.sin(2 * math.pi * t / surge_period)
            y = water_depth * 0.002 * math.sin(2 * math.pi * t / 900.0)
            w.write_message("/vessel/offset", sch["geometry_msgs/msg/PointStamped"],
                            {"header": header(t_ns), "point": {"x": x, "y": y, "z": 0.0}},
                            log_time=t_ns, publish_time=t_ns)
            n += 1
        w.finish()
    return n
