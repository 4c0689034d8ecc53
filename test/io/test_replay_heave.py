"""Replay of a recording whose offsets heave: ``vessel/offset`` z reaches ``drillriser: stroke``
at the step boundaries the node's engine takes it at, the same bytes in process and in an
engine process; a bad heave is rejected whole and the last one held."""

from __future__ import annotations

import math

import pytest

from drillriser_ros.assessments.limits import OK, WARN
from drillriser_ros.io.case_file import load_case
from drillriser_ros.io.mcap import read as mcap_read
from drillriser_ros.replay import ReplaySettings, load_recording, payloads, replay

pytestmark = pytest.mark.io

T0 = 1_700_000_000_000_000_000
X = 4.0  # m east, constant: the stroke moves with the heave only
DURATION = 6.0  # s


def heave(t: float) -> float:
    """The recorded z [m] at t [s]: calm, up 8 m, down 8 m, then a 5 m, 4 s swell."""
    if t < 1.0:
        return 0.0
    if t < 2.5:
        return 8.0
    if t < 4.0:
        return -8.0
    return 5.0 * math.sin(2 * math.pi * (t - 4.0) / 4.0)


#: Samples the node would reject (z NaN, beyond inputs.max_heave) where the heave rises:
#: t [s] -> z.
BAD = {1.0: math.nan, 1.1: 20.0}


def write_heave_feed(path, duration=DURATION):
    """``ros2 bag record``-like file (mcap_ros2 writer): offsets at 10 Hz with ``heave(t)``
    as z (and the :data:`BAD` ones), the sea state once at the start."""
    from mcap_ros2.writer import Writer

    from drillriser_ros.io.mcap.schemas import definition_text

    with open(path, "wb") as f:
        w = Writer(f)
        ps = w.register_msgdef("geometry_msgs/msg/PointStamped",
                               definition_text("geometry_msgs/msg/PointStamped"))
        vs = w.register_msgdef("geometry_msgs/msg/Vector3Stamped",
                               definition_text("geometry_msgs/msg/Vector3Stamped"))

        def hdr(t):
            return {"stamp": {"sec": t // 10**9, "nanosec": t % 10**9}, "frame_id": "well"}

        w.write_message("/sea_state/current", vs, {"header": hdr(T0), "vector": {
            "x": 0.5, "y": 0.0, "z": 0.0}}, log_time=T0, publish_time=T0)
        for k in range(int(duration * 10) + 1):
            t = T0 + k * 100_000_000
            z = BAD.get(round(k * 0.1, 1), heave(k * 0.1))
            w.write_message("/vessel/offset", ps, {"header": hdr(t), "point": {
                "x": X, "y": 0.0, "z": z}}, log_time=t, publish_time=t)
        w.finish()


def _strokes(path):
    """[(model time [s], level, heave_m)] of every ``drillriser: stroke`` status."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.serialization import deserialize_message

    from drillriser_ros.messages.conversions import status_level

    out = []
    for m in mcap_read.scan(path, topics=["/diagnostics"]).messages:
        for s in deserialize_message(m.data, DiagnosticArray).status:
            if s.name == "drillriser: stroke":
                kv = {v.key: v.value for v in s.values}
                out.append(((m.log_time - T0) / 1e9, status_level(s), float(kv["heave_m"])))
    return out


def test_heaving_offsets_replayed_as_the_node_takes_them(tmp_path):
    feed = tmp_path / "heave.mcap"
    write_heave_feed(feed)
    rec = load_recording(feed)
    case = load_case(None, {"water_depth": 500.0, "mesh.element_length": 25.0})
    dt = case.time.step
    # diagnostics at every publication: each step boundary's heave is seen
    settings = {"diagnostics_period": 0.05}
    outs = {}
    for flag in (False, True):
        outs[flag] = tmp_path / f"out_{flag}.mcap"
        result = replay(rec, case, outs[flag], ReplaySettings(engine_process=flag,
                                                              parameters=settings))
        assert result.failures == 0 and result.inputs_rejected == len(BAD)
    a, b = payloads(outs[False]), payloads(outs[True])
    assert len(a) == len(b) > 0
    assert a == b
    assert outs[False].read_bytes() == outs[True].read_bytes()

    # the node's rule (monitors/runner.py): the state stepped from boundary k - 1 to k is
    # evaluated with the heave of the latest good sample taken at k - 1 (at the start: t = 0)
    good = [(e.t, e.value[2]) for e in rec.events
            if e.name == "vessel_offset" and math.isfinite(e.value[2]) and abs(e.value[2]) <= 15]
    rows = _strokes(outs[False])
    assert len(rows) >= DURATION / 0.1
    for t, level, z in rows:
        k = round(t / dt)
        boundary = max(k - 1, 0) * dt
        expected = [zz for tt, zz in good if tt <= boundary + 1e-9][-1]
        assert z == pytest.approx(expected, abs=5e-6), t  # 6 significant digits in text
        if abs(z) == 8.0:
            assert level == WARN, (t, z)
        if t < 1.0:
            assert level == OK
    # the rejected samples (t = 1.0, 1.1 s) left the 0 m of t = 0.9 s in use at 1.2 s; the
    # 8 m of t = 1.2 s is in the state stepped from there
    at = {round(t, 6): (z, level) for t, level, z in rows}
    assert (at[1.2], at[1.4]) == ((0.0, OK), (8.0, WARN))
