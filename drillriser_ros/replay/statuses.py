"""The last ``/diagnostics`` status of each check in a recording, and what a live run ended
with: the riser top's offset against the watch circle and the operating values in use.

    last = last_statuses("out/live_twin/live_twin.mcap")  # {"drillriser: operating": Status}
    print("\\n".join(arrival_lines(last)))

    python -m drillriser_ros.replay.statuses out/live_twin/live_twin.mcap   # make demo

Reads the file with :func:`~drillriser_ros.io.mcap.read.scan` (a recording whose writer was
killed too) and decodes ``/diagnostics`` with the schema stored in the file (no ROS
installation needed).
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..io.mcap.read import decoded, scan
from ..monitors.diagnostics import Status

#: Topic of the statuses.
DIAGNOSTICS = "/diagnostics"
LEVELS = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}
#: The operating values of ``drillriser: operating``: (status key, label, unit, factor).
OPERATING = (("hook_load", "hook load", "kN", 1e-3),
             ("weight_on_bit", "weight on bit", "kN", 1e-3),
             ("rotary_speed", "rotary speed", "rpm", 1.0),
             ("mud_density", "mud density", "kg/m3", 1.0),
             ("tensioner_load", "tensioner load", "kN", 1e-3))
_KEYS = {"hook_load": "hook_load_N", "weight_on_bit": "weight_on_bit_N",
         "rotary_speed": "rotary_speed_rpm", "mud_density": "mud_density_kg_m3",
         "tensioner_load": "tensioner_load_N"}


def _level(value: Any) -> int:
    """A decoded status level (bytes of one octet, or an int) as an int."""
    return value[0] if isinstance(value, (bytes, bytearray)) else int(value)


def last_statuses(path: str | Path) -> dict[str, Status]:
    """{status name: its last Status} over every ``/diagnostics`` message of ``path``."""
    out: dict[str, Status] = {}
    for _, msg in decoded(scan(path, topics=[DIAGNOSTICS]), [DIAGNOSTICS]):
        for s in msg.status:
            out[s.name] = Status(s.name, _level(s.level), s.message, s.hardware_id,
                                 tuple((kv.key, kv.value) for kv in s.values))
    return out


def _find(statuses: dict[str, Status], check: str) -> Status | None:
    return next((s for n, s in statuses.items() if n.endswith(f": {check}")), None)


def _number(values: dict[str, str], key: str, factor: float = 1.0) -> str:
    try:
        return f"{float(values[key]) * factor:.1f}"
    except (KeyError, ValueError):
        return "?"


def arrival_lines(statuses: dict[str, Status]) -> list[str]:
    """What the node ended with: the riser top's offset (and where it came from) against
    the watch circle, and each operating value in use with its source."""
    lines = []
    circle, inputs = _find(statuses, "watch_circle"), _find(statuses, "inputs")
    source = dict(inputs.values).get("position_source", "?") if inputs else "?"
    if circle is not None:
        kv = dict(circle.values)
        lines.append(f"offset     {_number(kv, 'offset_m')} m towards "
                     f"{_number(kv, 'offset_heading_deg')} deg from the well (position "
                     f"source: {source}); there the yellow circle is "
                     f"{_number(kv, 'yellow_radius_m')} m, the red "
                     f"{_number(kv, 'red_radius_m')} m")
        lines.append(f"circle     {LEVELS.get(circle.level, circle.level)}: {circle.message}")
    else:
        lines.append(f"offset     no watch-circle status recorded (position source: {source})")
    op = _find(statuses, "operating")
    if op is not None:
        kv = dict(op.values)
        parts = [f"{label} {_number(kv, _KEYS[name], factor)} {unit} "
                 f"({kv.get(f'{name}.source', '?')})" for name, label, unit, factor in OPERATING]
        lines.append("operating  " + ", ".join(parts))
    else:
        lines.append("operating  no operating status recorded")
    return lines


def estimate_lines(statuses: dict[str, Status],
                   truth: tuple[float, float] | None = None) -> list[str]:
    """The current fitted to the measured flex-joint angles (``current_estimate``) and the
    model against them (``model_vs_measured``); with ``truth`` (speed [m/s], direction [deg
    counter-clockwise from east, towards]) the estimate's error against it. Nothing when
    neither status was recorded."""
    est, res = _find(statuses, "current_estimate"), _find(statuses, "model_vs_measured")
    if est is None and res is None:
        return []
    lines = []
    if res is not None:
        lines.append(f"measured   {LEVELS.get(res.level, res.level)}: {res.message}")
    if est is not None:
        line = f"estimate   {LEVELS.get(est.level, est.level)}: {est.message}"
        kv = dict(est.values)
        if truth is not None:
            try:
                speed, direction = float(kv["speed_m_s"]), float(kv["direction_deg"])
            except (KeyError, ValueError):
                line += f"; hidden truth {truth[0]:g} m/s towards {truth[1]:g} deg"
            else:
                turn = (direction - truth[1] + 180.0) % 360.0 - 180.0
                line += (f"; hidden truth {truth[0]:g} m/s towards {truth[1]:g} deg: speed "
                         f"{100 * (speed / truth[0] - 1):+.1f} %, direction {turn:+.1f} deg")
        lines.append(line)
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    """Print :func:`arrival_lines` (and :func:`estimate_lines`) of the recording named on
    the command line; ``--true-current SPEED,DIR`` compares the estimate with it."""
    args = list(sys.argv[1:] if argv is None else argv)
    truth = None
    if len(args) == 3 and args[1] == "--true-current":
        try:
            speed, direction = (float(v) for v in args[2].split(","))
        except ValueError:
            args = []
        else:
            truth = (speed, direction)
            args = args[:1]
    if len(args) != 1:
        print("usage: python -m drillriser_ros.replay.statuses FILE.mcap "
              "[--true-current SPEED,DIR]", file=sys.stderr)
        return 2
    last = last_statuses(args[0])
    for line in arrival_lines(last) + estimate_lines(last, truth):
        print(f"   {line}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
