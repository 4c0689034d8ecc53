"""The heave on the live node over loopback: ``vessel/offset`` z reaches ``drillriser: stroke``
(test/ros/conftest.py Harness, a test-published /clock), is held while the offset is stale,
and a replay of the node's own recording gives the same stroke statuses."""

from __future__ import annotations

import pytest

from drillriser_ros.assessments.limits import ERROR, OK, STALE, WARN

pytestmark = pytest.mark.ros

#: x of every offset sample [m]: small, so the stroke is the heave's (set-down 0.01 m).
X = 5.0


def _kv(status) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


def _offset(h, z: float, x: float = X) -> None:
    """Publish one vessel/offset sample (x, 0, z) stamped now."""
    from geometry_msgs.msg import PointStamped

    from drillriser_ros.messages.conversions import header

    if h.node.get_clock().now().nanoseconds == 0:  # stamps are checked against /clock
        h.publish_clock()
    msg = PointStamped()
    msg.header = header(h.node.get_clock().now().to_msg())
    msg.point.x, msg.point.y, msg.point.z = x, 0.0, float(z)
    h.pub["vessel_offset"].publish(msg)


def test_offset_z_drives_the_stroke_status_and_is_held_while_stale(harness_factory):
    h = harness_factory()
    z = [0.0]
    feed = lambda: _offset(h, z[0])  # noqa: E731
    h.advance(3.0, each=feed)
    s = h.status("stroke")
    assert s is not None and h.level("stroke") == OK, s.message
    assert _kv(s)["heave_m"] == "0" and "heave +0.00 m" in s.message

    z[0] = 8.0  # the vessel up 8 m: the telescopic joint strokes out towards its end
    assert h.advance(3.0, each=feed, until=lambda: h.level("stroke") in (WARN, ERROR))
    s = h.status("stroke")
    assert _kv(s)["heave_m"] == "8" and "heave +8.00 m" in s.message
    assert "down-stroke" in s.message
    assert h.node.engine.heave == 8.0

    z[0] = 0.0
    assert h.advance(3.0, each=feed, until=lambda: h.level("stroke") == OK)
    assert _kv(h.status("stroke"))["heave_m"] == "0"

    z[0] = -8.0  # down 8 m: the up-stroke
    assert h.advance(3.0, each=feed, until=lambda: h.level("stroke") in (WARN, ERROR))
    assert "up-stroke" in h.status("stroke").message

    # the feed stops: `inputs` turns STALE and the stroke keeps the last heave with the
    # last offset (docs/ros_interface.md, "Heave")
    assert h.advance(4.0, until=lambda: h.level("inputs") == STALE)
    s = h.status("stroke")
    assert _kv(s)["heave_m"] == "-8" and h.level("stroke") in (WARN, ERROR)
    h.advance(2.0)
    assert _kv(h.status("stroke"))["heave_m"] == "-8"

    # a heave beyond inputs.max_heave is rejected whole: the model keeps the last sample
    z[0] = 16.0
    rejected = h.node.inputs.slots["vessel_offset"].rejected
    feed()
    h.wait_input("vessel_offset", rejected=rejected + 1)
    assert "inputs.max_heave" in h.node.inputs.slots["vessel_offset"].last_reject_reason
    h.advance(1.0)
    assert h.level("inputs") == STALE and _kv(h.status("stroke"))["heave_m"] == "-8"


def _stroke_statuses(path) -> dict[int, tuple]:
    """{header stamp [ns]: (level, name, message, hardware_id, key-values)} of every
    ``drillriser: stroke`` status in the ``/diagnostics`` of an MCAP file (the fields, not
    the CDR bytes: a re-serialisation's alignment padding is not initialised)."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.serialization import deserialize_message

    from drillriser_ros.io.mcap import read as mcap_read
    from drillriser_ros.messages.conversions import status_level

    out = {}
    for m in mcap_read.scan(path, topics=["/diagnostics"]).messages:
        arr = deserialize_message(m.data, DiagnosticArray)
        stamp = arr.header.stamp.sec * 10**9 + arr.header.stamp.nanosec
        for s in arr.status:
            if s.name == "drillriser: stroke":
                out[stamp] = (status_level(s), s.name, s.message, s.hardware_id,
                              tuple((kv.key, kv.value) for kv in s.values))
    return out


def _heave_changes(path) -> list[int]:
    """Log times [ns] of the ``vessel/offset`` samples whose z differs from the one before."""
    from geometry_msgs.msg import PointStamped
    from rclpy.serialization import deserialize_message

    from drillriser_ros.io.mcap import read as mcap_read

    out, last = [], 0.0
    for m in mcap_read.scan(path, topics=lambda t: t.endswith("vessel/offset")).messages:
        z = deserialize_message(m.data, PointStamped).point.z
        if z != last:
            out.append(m.log_time)
        last = z
    return out


def test_a_replay_of_the_node_recording_gives_its_stroke_statuses_byte_for_byte(
        harness_factory, tmp_path):
    """The node records itself (MCAP sink) while the offset heaves 0, 8, 0, -8, 3 m; the
    replay of that recording (diagnostics at every publication, so every node stamp has a
    replayed status) gives the node's ``drillriser: stroke`` status, field for field, at every
    stamp the node published one, except within two steps of a change of the heave (the
    live engine may take a sample one step later than the replay). The
    offset stays at the case's (0 m): the replay drives the vessel to a new offset where
    the node resynchronises at it, which would change the set-down, not the heave."""
    from drillriser_ros.io.case_file import dump_case
    from drillriser_ros.io.mcap.log import twin_logger
    from drillriser_ros.replay import ReplaySettings, load_recording, replay

    h = harness_factory()
    assert h.node.case.vessel.offset_x == 0.0 and h.node.case.vessel.offset_y == 0.0
    path = tmp_path / "live.mcap"
    h.node.add_sink(twin_logger(path, dump_case(h.node.case),
                                namespace=h.node.get_namespace(), handle_signals=False))
    z = [0.0]
    feed = lambda: _offset(h, z[0], x=0.0)  # noqa: E731
    for value in (0.0, 8.0, 0.0, -8.0, 3.0):
        z[0] = value
        h.advance(3.0, each=feed)
    h.node.close_sinks()
    live = _stroke_statuses(path)
    out = tmp_path / "replayed.mcap"
    replay(load_recording(path), h.node.case, out,
           ReplaySettings(parameters={"diagnostics_period": 0.05}))
    again = _stroke_statuses(out)
    assert len(live) >= 10 and set(live) <= set(again)
    assert {status[0] for status in live.values()} >= {OK, WARN}
    # the node's engine thread steps on while a sample is in flight, and the recorder stamps
    # the sample when it logs it: at a change of the heave the live node and the replay (the
    # first step boundary after the log time) may take it a step apart; only publications
    # within two steps of a change may differ
    changes = _heave_changes(path)
    dt_ns = int(round(h.node.case.time.step * 1e9))
    differ = [stamp for stamp, status in live.items() if again[stamp] != status]
    near = [t for t in differ if any(abs(t - c) <= 2 * dt_ns for c in changes)]
    assert differ == near, [(t, live[t][2], again[t][2]) for t in differ if t not in near]
    assert len(differ) <= 2 * len(changes)
