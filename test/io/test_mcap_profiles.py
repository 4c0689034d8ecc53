"""Recording profiles: ``inputs`` / ``compact`` / ``full`` keep the inputs, /diagnostics and the
case in full and thin the state outputs; an inputs-only recording replays to the full
outputs byte for byte. Coarse case (500 m, 25 m elements) and a few seconds keep it cheap."""

import pytest

from drillriser_ros.cli import build_parser, main
from drillriser_ros.commands import node as node_command
from drillriser_ros.interface import INPUTS, OUTPUTS
from drillriser_ros.io.mcap import read as mcap_read
from drillriser_ros.io.mcap.log import (
    DEFAULT_RECORD_PROFILE,
    RECORD_PROFILES,
    STATE_OUTPUTS,
    McapLogger,
    profile_period,
    rerecord,
    twin_logger,
)
from drillriser_ros.replay import payloads, write_synthetic_recording

pytestmark = pytest.mark.io

T0 = 1_700_000_000_000_000_000
COARSE = ["--set", "water_depth=500", "--set", "mesh.element_length=25"]
#: Seconds of feed in the replay test: a few 1 Hz decimation buckets, a few hundred steps.
DURATION_S = 6.0


def _feed(log, seconds, ns="/"):
    """Inputs at 1 Hz, /diagnostics at 1 Hz and every state output at 10 Hz, stamps a few ms
    off the tenths (as a live clock gives them)."""
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PointStamped
    from sensor_msgs.msg import JointState

    for k in range(int(seconds * 10)):
        t = T0 + k * 100_000_000 + 3_000_000
        if k % 10 == 0:
            log.on_inputs("vessel/offset", PointStamped(), t)
            log.on_outputs("/diagnostics", DiagnosticArray(), t)
        log.on_outputs("riser/joint_states", JointState(), t)


@pytest.mark.parametrize("profile, joint_states", [("inputs", 0), ("compact", 5),
                                                   ("full", 50)])
def test_a_profile_keeps_inputs_and_diagnostics_and_thins_the_state_outputs(
        tmp_path, profile, joint_states):
    path = tmp_path / f"{profile}.mcap"
    log = twin_logger(path, "name: profiles\n", profile=profile, namespace="/rig1",
                      threaded=False, handle_signals=False)
    _feed(log, 5.0)
    log.close()
    assert log.stats()["skipped"] == 50 - joint_states and log.stats()["dropped"] == 0
    s = mcap_read.scan(path)
    counts = {t: v["count"] for t, v in s.topics().items()}
    assert counts.pop("/rig1/vessel/offset") == 5 and counts.pop("/diagnostics") == 5
    assert counts == ({"/rig1/riser/joint_states": joint_states} if joint_states else {})
    # a topic the profile never records is not even declared
    assert log.declared("riser/profile") == (profile != "inputs")
    assert s.metadata_dict("drillriser")["record_profile"] == profile
    assert s.metadata_dict("case")["yaml"] == "name: profiles\n"
    assert [a.name for a in s.attachments] == ["case.yaml"]


def test_compact_keeps_the_first_message_of_each_second_of_log_time(tmp_path):
    from sensor_msgs.msg import JointState

    log = McapLogger(tmp_path / "c.mcap", profile="compact", threaded=False,
                     handle_signals=False)
    stamps = [T0 + int(x * 1e9) for x in (0.0, 0.4, 0.99, 1.02, 1.5, 3.7, 3.9, 4.0)]
    for t in stamps:
        log.log("riser/joint_states", JointState(), t)
    log.close()
    kept = [m.log_time for m in mcap_read.scan(tmp_path / "c.mcap").messages]
    assert kept == [stamps[i] for i in (0, 3, 5, 7)]


def test_the_profile_table():
    assert set(STATE_OUTPUTS) == {t.name for k, t in OUTPUTS.items() if k != "diagnostics"}
    assert DEFAULT_RECORD_PROFILE in RECORD_PROFILES
    for profile in RECORD_PROFILES:
        for t in INPUTS.values():  # never an input
            assert profile_period(profile, "/" + t.name) == 0.0
        assert profile_period(profile, "/diagnostics") == 0.0
    assert profile_period("inputs", "/rig1/riser/markers") is None
    assert profile_period("compact", "riser/fatigue") == 1.0
    assert profile_period("full", "/riser/profile") == 0.0
    with pytest.raises(ValueError, match="profile must be one of"):
        McapLogger("unused.mcap", profile="everything", handle_signals=False)


def test_the_node_command_offers_the_logger_profiles():
    """``drillriser node`` keeps its own copy of the names (the logger is imported only with
    --mcap): the two are equal, and the default is the logger's."""
    assert node_command.RECORD_PROFILE_NAMES == tuple(RECORD_PROFILES)
    assert node_command.DEFAULT_RECORD_PROFILE == DEFAULT_RECORD_PROFILE
    args = build_parser().parse_args(["node", "--mcap", "x.mcap"])
    assert args.mcap_profile == DEFAULT_RECORD_PROFILE
    args = build_parser().parse_args(["node", "--mcap", "x.mcap", "--mcap-profile", "inputs"])
    assert args.mcap_profile == "inputs"


def test_an_inputs_recording_replays_to_the_full_outputs_byte_for_byte(tmp_path, capsys):
    """A full replay F of a feed; F re-recorded with the ``inputs`` profile (what a rig keeps);
    the replay of that file gives F's outputs, every payload and log time equal.

    Replay against replay: the live node's outputs depend on when its engine thread stepped
    against the wall clock (the node steps in real time and resyncs at its first offset
    sample), which no recording holds. Both inputs are called ``rig.mcap`` (in two folders):
    the replay's ``solver`` status names the file it replays.
    """
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    feed = tmp_path / "a" / "rig.mcap"
    write_synthetic_recording(feed, DURATION_S, offset_rate=2.0, water_depth=500.0,
                              start_ns=T0)
    full = tmp_path / "full.mcap"
    assert main(["replay", str(feed), "--out", str(full), "--in-process", *COARSE]) == 0
    kept = tmp_path / "b" / "rig.mcap"
    rerecord(full, kept, "inputs")
    s = mcap_read.scan(kept)
    meta = s.metadata_dict("drillriser")
    assert meta["record_profile"] == "inputs" and meta["rerecord_of"] == "full.mcap"
    assert meta["replay_of"] == "rig.mcap"  # the source's own metadata kept
    assert {c.topic for c in s.channels.values()} == {
        "/vessel/offset", "/sea_state/wave", "/sea_state/current", "/sea_state/current_profile",
        "/sea_state/wind", "/diagnostics"}
    again = tmp_path / "again.mcap"
    assert main(["replay", str(kept), "--out", str(again), "--in-process"]) == 0
    err = capsys.readouterr().err
    assert "from the case stored in the recording" in err

    def outputs(path):
        return [p for p in payloads(path) if not any(p[0].endswith(t.name)
                                                     for t in INPUTS.values())]
    want, got = outputs(full), outputs(again)
    topics = {t for t, _, _ in want}
    assert {"/riser/joint_states", "/riser/profile", "/drillstring/profile", "/riser/markers",
            "/diagnostics", "/riser/watch_circle", "/riser/fatigue"} <= topics
    assert len(got) == len(want) > 100
    assert got == want
    # and compact holds a subset of those bytes, one per second of each state output
    compact = tmp_path / "compact.mcap"
    rerecord(full, compact, "compact")
    thin = outputs(compact)
    assert set(thin) <= set(want)
    n = sum(1 for t, _, _ in thin if t == "/riser/joint_states")
    assert n == int(DURATION_S) + 1


#: Private DDS domain of the live test below (the MCAP/replay tests use 73-75).
DOMAIN_ID = 78


@pytest.mark.ros
def test_the_node_with_an_inputs_profile_records_inputs_and_diagnostics(make_ros_context,
                                                                         tmp_path):
    """The live node, its recorder in the ``inputs`` profile: the inputs and /diagnostics are
    in the file, no state output (the node does not even build the profiles and markers for
    the recorder), and the file replays."""
    import time
    from pathlib import Path

    import rclpy
    from geometry_msgs.msg import PointStamped
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from rclpy.qos import qos_profile_sensor_data

    from drillriser_ros.io.case_file import dump_case
    from drillriser_ros.ros.node import TwinNode

    context = make_ros_context(DOMAIN_ID)
    coarse = Path(__file__).resolve().parents[1] / "ros" / "cases" / "coarse_500m.yaml"
    node = TwinNode(context=context,
                    parameter_overrides=[Parameter("case_file", value=str(coarse))])
    path = tmp_path / "rig.mcap"
    logger = twin_logger(path, dump_case(node.case), namespace=node.get_namespace(),
                         profile="inputs")
    node.add_sink(logger)
    assert not node._wanted(node._pub_riser) and not node._wanted(node._pub_markers)
    probe = rclpy.create_node("probe", context=context)
    pub = probe.create_publisher(PointStamped, "vessel/offset", qos_profile_sensor_data)
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(node)
    ex.add_node(probe)
    end = time.monotonic() + 30.0  # safety net only
    sent = 0
    try:
        while time.monotonic() < end:
            m = PointStamped()
            m.header.stamp = probe.get_clock().now().to_msg()
            m.point.x = 6.0
            pub.publish(m)
            sent += 1
            for _ in range(4):
                ex.spin_once(timeout_sec=0.025)
            if sent >= 20 and logger.counts().get("/diagnostics", 0) >= 2:
                break
    finally:
        ex.shutdown()
        probe.destroy_node()
        node.destroy_node()  # closes the sink
    st = logger.stats()
    assert st["closed"] and st["dropped"] == 0 and st["errors"] == 0 and st["skipped"] > 0
    s = mcap_read.scan(path)
    assert s.complete and set(s.topics()) == {"/vessel/offset", "/diagnostics"}
    assert s.metadata_dict("drillriser")["record_profile"] == "inputs"
    out = tmp_path / "replayed.mcap"
    assert main(["replay", str(path), "--out", str(out), "--in-process"]) == 0
    assert mcap_read.scan(out).topics()["/riser/profile"]["count"] > 0
