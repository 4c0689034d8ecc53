"""Replay: a recording from another writer drives the twin at the recorded times; outputs
are the node's topics, deterministic; what-if overrides; truncated input; pacing; live
playback. Coarse case (500 m, 25 m elements) and recordings of a few seconds keep it cheap."""

import os
import threading
import time

import numpy as np
import pytest
import yaml

from drillriser_ros.cli import main
from drillriser_ros.io.case_file import dump_case, load_case
from drillriser_ros.io.mcap import read as mcap_read
from drillriser_ros.replay import (
    ReplaySettings,
    load_recording,
    payloads,
    replay,
    write_synthetic_recording,
)

pytestmark = pytest.mark.io


#: Private DDS domain of this module's live test (the MCAP/replay tests use 73-75).
DOMAIN_ID = int(os.environ.get("DRILLRISER_MCAP_TEST_DOMAIN_ID", "74"))


@pytest.fixture
def private_context(make_ros_context):
    """An initialised rclpy Context on :data:`DOMAIN_ID` (loopback, see the top conftest)."""
    return make_ros_context(DOMAIN_ID)

COARSE = ["--set", "water_depth=500", "--set", "mesh.element_length=25"]
T0 = 1_700_000_000_000_000_000
X0, X1, T_JUMP = 4.0, 9.0, 1.5  # vessel offset east [m] before / after T_JUMP [s]
DURATION = 3.0  # s


def coarse_case(**extra):
    return load_case(None, {"water_depth": 500.0, "mesh.element_length": 25.0, **extra})


def write_step_feed(path, duration=DURATION):
    """``ros2 bag record``-like file (mcap_ros2 writer): offset X0 -> X1 at T_JUMP, 10 Hz;
    sea state once at the start."""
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

        w.write_message("/sea_state/wave", vs, {"header": hdr(T0), "vector": {
            "x": 2.0, "y": 8.0, "z": 0.0}}, log_time=T0, publish_time=T0)
        w.write_message("/sea_state/current", vs, {"header": hdr(T0), "vector": {
            "x": 0.8, "y": 0.1, "z": 0.0}}, log_time=T0, publish_time=T0)
        for k in range(int(duration * 10) + 1):
            t = T0 + k * 100_000_000
            x = X0 if k * 0.1 < T_JUMP - 1e-9 else X1
            w.write_message("/vessel/offset", ps, {"header": hdr(t), "point": {
                "x": x, "y": 0.0, "z": 0.0}}, log_time=t, publish_time=t)
        w.finish()


@pytest.fixture(scope="module")
def feed(tmp_path_factory):
    path = tmp_path_factory.mktemp("replay") / "feed.mcap"
    write_step_feed(path)
    return path


@pytest.fixture(scope="module")
def baseline(feed, tmp_path_factory):
    out = tmp_path_factory.mktemp("replay_out") / "out.mcap"
    assert main(["replay", str(feed), "--out", str(out), *COARSE]) == 0
    return out


def _top_x(out):
    """(stamp ns, riser top x [m]) of every riser/profile message."""
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import PointCloud2

    from drillriser_ros.messages.conversions import cloud_to_arrays

    s = mcap_read.scan(out, topics=["/riser/profile"])
    rows = []
    for m in s.messages:
        cols = cloud_to_arrays(deserialize_message(m.data, PointCloud2))
        top = int(np.argmax(cols["z"]))
        rows.append((m.log_time, float(cols["x"][top])))
    return rows


def test_outputs_are_the_node_topics(baseline, capsys):
    s = mcap_read.scan(baseline)
    topics = s.topics()
    steps = int(DURATION / 0.1)
    for t in ("/riser/joint_states", "/riser/profile", "/drillstring/profile",
              "/riser/markers"):
        assert topics[t]["count"] == steps + 1, t  # 10 Hz incl. t = 0
    assert topics["/diagnostics"]["count"] >= DURATION  # at least once per second
    assert topics["/vessel/offset"]["count"] == steps + 1  # inputs copied unchanged
    assert topics["/riser/joint_states"]["type"] == "sensor_msgs/msg/JointState"
    assert "reliable" in topics["/riser/joint_states"]["qos"]
    assert "best_effort" in topics["/vessel/offset"]["qos"]
    # stamps from model time: log time = header stamp = t0 + k dt
    js = [m for m in s.messages if m.topic == "/riser/joint_states"]
    assert [m.log_time for m in js] == [T0 + k * 100_000_000 for k in range(steps + 1)]
    assert all(m.publish_time == m.log_time for m in js)
    meta = s.metadata_dict("drillriser")
    assert meta["replay_of"] == "feed.mcap"
    assert yaml.safe_load(s.metadata_dict("case")["yaml"])["water_depth"] == 500.0


def test_inputs_applied_at_their_recorded_times(baseline):
    rows = _top_x(baseline)
    jump = T0 + int(T_JUMP * 1e9)
    before = [x for t, x in rows if t <= jump]
    after = [x for t, x in rows if t > jump]
    # started static under the first recorded offset; unchanged until the jump
    np.testing.assert_allclose(before, X0, atol=1e-9)
    # then the top follows the bounded offset follower (a 5 m jump in one sample is no vessel
    # motion: a drive to X1 at vessel.max_acceleration) started at T_JUMP exactly, stepped at
    # the case's time step; float32 cloud -> 1e-5 m
    from drillriser_ros.engine.vessel import follow, still_target

    vessel, dt = coarse_case().vessel, coarse_case().time.step
    target = still_target((X1, 0.0), T_JUMP)
    x, v, t_model, expected = (X0, 0.0), (0.0, 0.0), T_JUMP, []
    for t, _ in rows:
        if t <= jump:
            continue
        while t_model < (t - T0) / 1e9 - 1e-9:
            x, v, _ = follow(x, v, target, t_model, dt, vessel.max_speed,
                             vessel.max_acceleration, vessel.max_wave_acceleration)
            t_model += dt
        expected.append(x[0])
    np.testing.assert_allclose(after, expected, atol=1e-5)


def test_two_replays_give_identical_payloads(feed, baseline, tmp_path):
    out = tmp_path / "again.mcap"
    assert main(["replay", str(feed), "--out", str(out), *COARSE]) == 0
    a, b = payloads(baseline), payloads(out)
    assert len(a) == len(b) > 0
    assert a == b
    assert out.read_bytes() == baseline.read_bytes()  # the whole file: chunks, indexes, summary


def test_replay_output_decodes_with_rosbags_and_mcap_ros2(baseline):
    """Every message the replay wrote (drafts encoded from arrays) is read by two independent
    decoders, and both give the same riser top as rclpy (float32 cloud: exact equality)."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.highlevel import AnyReader

    counts = mcap_read.scan(baseline).topics()
    n_mcap = dict.fromkeys(counts, 0)
    with open(baseline, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, _, msg in reader.iter_decoded_messages():
            n_mcap[channel.topic] += 1
            if channel.topic == "/riser/markers":
                assert [k.ns for k in msg.markers] == ["riser", "drillstring", "contact",
                                                       "vessel"]
    assert n_mcap == {t: d["count"] for t, d in counts.items()}
    n_rb = dict.fromkeys(counts, 0)
    with AnyReader([baseline]) as reader:
        for conn, _, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            n_rb[conn.topic] += 1
            if conn.topic == "/riser/markers":
                assert len(msg.markers[0].points) == len(msg.markers[0].colors) > 0
    assert n_rb == n_mcap


def test_the_command_reports_speed_and_where_the_time_went(feed, tmp_path, capsys):
    assert main(["replay", str(feed), "--out", str(tmp_path / "o.mcap"), *COARSE]) == 0
    cap = capsys.readouterr()
    assert "x real time" in cap.out
    assert "CPU time" in cap.err and "engine" in cap.err and "output path" in cap.err


def test_what_if_override_changes_the_response(feed, baseline, tmp_path, capsys):
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    out = tmp_path / "whatif.mcap"
    assert main(["replay", str(feed), "--out", str(out), *COARSE,
                 "--set", "riser.top_tension_ratio=1.4"]) == 0
    assert "x real time" in capsys.readouterr().out
    case = yaml.safe_load(mcap_read.scan(out).metadata_dict("case")["yaml"])
    assert case["riser"]["top_tension_ratio"] == 1.4

    def last_lower(path):
        s = mcap_read.scan(path, topics=["/riser/joint_states"])
        js = deserialize_message(s.messages[-1].data, JointState)
        return js.position[list(js.name).index("lower_flex_joint")]

    base, stiff = last_lower(baseline), last_lower(out)
    assert stiff < base  # more top tension, straighter riser, smaller lower joint angle


def test_our_own_truncated_recording(tmp_path, capsys):
    """A recording from the twin's logger, cut mid-chunk: replay uses what is there, with the
    case stored in the file, and says what was lost."""
    from geometry_msgs.msg import PointStamped

    from drillriser_ros.io.mcap.log import McapLogger

    src = tmp_path / "rig.mcap"
    with McapLogger(src, case_yaml=dump_case(coarse_case()), handle_signals=False,
                    threaded=False) as log:
        for k in range(41):  # 4 s at 10 Hz, chunks of 1 s
            t = T0 + k * 100_000_000
            m = PointStamped()
            m.point.x = 3.0
            log.log("vessel/offset", m, t)
    data = src.read_bytes()
    s = mcap_read.scan(src)
    start = T0 + 2_000_000_000
    # cut in the middle of the chunk that holds t = 2 s
    from mcap.opcode import Opcode
    pos, chunk_at = 8, []
    while pos + 9 <= len(data):
        op, length = data[pos], int.from_bytes(data[pos + 1:pos + 9], "little")
        if op == Opcode.CHUNK:
            chunk_at.append((pos, length))
        pos += 9 + length
    times = s.chunk_times
    idx = next(i for i, (a, b) in enumerate(times) if a <= start <= b)
    cut_pos = chunk_at[idx][0] + chunk_at[idx][1] // 2
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[:cut_pos])
    rec = load_recording(cut)
    assert not rec.complete and "summary and footer missing" in rec.loss_report
    assert rec.case_yaml is not None and rec.duration < 2.0

    out = tmp_path / "out.mcap"
    assert main(["replay", str(cut), "--out", str(out)]) == 0  # case from the file
    err = capsys.readouterr().err
    assert "incomplete" in err and "the case stored in the recording" in err
    assert "lost from the input" in err
    o = mcap_read.scan(out)
    assert o.complete and o.metadata_dict("drillriser")["replay_source_complete"] == "false"
    assert yaml.safe_load(o.metadata_dict("case")["yaml"])["water_depth"] == 500.0
    n = o.topics()["/riser/joint_states"]["count"]
    assert n == int(round(rec.duration / 0.1)) + 1


def test_rate_paces_the_replay(feed, tmp_path):
    """--rate R: the replay waits for wall time (a fake sleep records the requests)."""
    slept = []
    rec = load_recording(feed)
    replay(rec, coarse_case(), tmp_path / "paced.mcap",
           ReplaySettings(rate=0.01, duration=0.5, markers=False), sleep=slept.append)
    assert len(slept) == 5 and all(s > 0 for s in slept)


def test_synthetic_feed_and_bad_input(tmp_path, capsys):
    path = tmp_path / "syn.mcap"
    n = write_synthetic_recording(path, 4.0, offset_rate=2.0, sea_state_every=2.0,
                                  water_depth=500.0)
    rec = load_recording(path)
    assert sum(rec.counts().values()) == n and rec.counts()["current_profile"] == 3
    assert main(["replay", str(path), "--out", str(tmp_path / "o.mcap"), *COARSE,
                 "--no-markers", "--duration", "1"]) == 0
    s = mcap_read.scan(tmp_path / "o.mcap")
    assert "/riser/markers" not in s.topics()
    assert s.topics()["/sea_state/current_profile"]["count"] == 1
    assert main(["replay", str(path)]) == 2
    assert "--out" in capsys.readouterr().err


def test_publish_plays_onto_live_topics(feed, private_context):
    import rclpy
    from geometry_msgs.msg import PointStamped, Vector3Stamped
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import qos_profile_sensor_data

    from drillriser_ros.ros.playback import publish

    # loopback only: test/conftest.py sets LOCALHOST and selects config/dds/loopback_only.xml
    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    node = rclpy.create_node("replay_listener", context=private_context)
    got = []
    node.create_subscription(PointStamped, "/vessel/offset", lambda m: got.append(m.point.x),
                             qos_profile_sensor_data)
    waves = []
    for topic in ("/sea_state/wave", "/sea_state/current"):
        node.create_subscription(Vector3Stamped, topic, waves.append, qos_profile_sensor_data)
    ex = SingleThreadedExecutor(context=private_context)
    ex.add_node(node)
    done = threading.Event()
    counts = {}

    def play():
        counts.update(publish(feed, rate=1.0, context=private_context, wait_subscribers=10.0))
        done.set()

    th = threading.Thread(target=play)
    th.start()
    end = time.monotonic() + 30
    while not done.is_set() and time.monotonic() < end:
        ex.spin_once(timeout_sec=0.05)
    for _ in range(20):
        ex.spin_once(timeout_sec=0.05)
    th.join(5)
    ex.shutdown()
    node.destroy_node()
    assert counts["/vessel/offset"] == int(DURATION * 10) + 1
    assert counts["/sea_state/wave"] == 1
    assert len(got) >= counts["/vessel/offset"] // 2
    assert set(got) <= {X0, X1}


@pytest.mark.parametrize("method", ["fork", "spawn"])
def test_engine_process_gives_the_same_bytes_as_stepping_in_process(tmp_path, monkeypatch,
                                                                    method):
    """The replay's engine in a second process (the default for long replays on two cores),
    forked or spawned, writes exactly what stepping in the replay's own process writes: every
    payload, in order, on a feed with an offset jump and a failed-input-free sea state."""
    from drillriser_ros.replay import engine

    monkeypatch.setattr(engine, "start_method", lambda: method)
    feed = tmp_path / "feed.mcap"
    write_step_feed(feed, duration=6.0)
    rec = load_recording(feed)
    case = coarse_case()
    outs = {}
    for flag in (False, True):
        outs[flag] = tmp_path / f"out_{flag}.mcap"
        result = replay(rec, case, outs[flag], ReplaySettings(engine_process=flag))
        assert result.steps == 60 and result.failures == 0
    a, b = payloads(outs[False]), payloads(outs[True])
    assert len(a) == len(b) > 0
    assert a == b
    assert outs[False].read_bytes() == outs[True].read_bytes()


class _Pipe:
    """What Packer sends, kept in order (a stand-in for the pipe's writing end)."""

    def __init__(self):
        self.items = []

    def send(self, obj):
        import pickle

        self.items.append(pickle.loads(pickle.dumps(obj)))  # as the pipe would copy it

    def send_bytes(self, view):
        self.items.append(bytes(view))


@pytest.mark.parametrize("drillstring", [True, False], ids=["pipe-in-pipe", "riser-alone"])
def test_packed_engine_steps_rebuild_every_field_exactly(drillstring):
    """The engine process's packed batches (replay.engine.Packer / Unpacker) give back every
    step the engine made: each array equal to the bit, the constants shared and read-only,
    the varying arrays read-only views; across batches and a change of layout (the first
    step has no sliding speeds)."""
    import dataclasses

    from drillriser_ros.engine.twin import Twin
    from drillriser_ros.replay.engine import BATCH, Packer, Unpacker, local_engine

    twin = Twin(coarse_case(**{"drillstring.enabled": drillstring}))
    twin.set_inputs(vessel_offset=(12.0, -3.0))
    made = list(local_engine(twin, 0.1, BATCH + 5, time.process_time, {"engine": 0.0}))
    pipe = _Pipe()
    packer = Packer(pipe)
    for step in made:
        packer.add(step)
    packer.flush()
    unpack, got = Unpacker(), []
    items = iter(pipe.items)
    for heads in items:
        got += unpack(heads, next(items))
    assert len(pipe.items) == 4  # two batches: a tuple and a buffer each

    def fields(x, path=""):
        if dataclasses.is_dataclass(x):
            for f in dataclasses.fields(x):
                yield from fields(getattr(x, f.name), f"{path}.{f.name}")
        else:
            yield path, x

    assert len(got) == len(made)
    for a, b in zip(made, got, strict=True):
        for (path, x), (_, y) in zip(fields(a), fields(b), strict=True):
            if isinstance(x, np.ndarray):
                assert x.dtype == y.dtype and x.shape == y.shape, path
                np.testing.assert_array_equal(x, y, err_msg=path)
                if b.k > 1:
                    assert not y.flags.writeable, path
            else:
                assert x == y, path
    assert (got[-1].slip is None) == (not drillstring)
    assert got[-1].snap.z is got[2].snap.z  # the constants travel once per layout


class _FakeRecv:
    """A pipe's reading end that yields ``batches`` batches (heads, bytes), then ``last``."""

    def __init__(self, batches, last):
        self.items = []
        for i in range(batches):
            self.items += [(i,), bytes([i])]
        self.items.append(last)
        self.read = 0

    def recv(self):
        if self.read >= len(self.items):
            raise EOFError
        item = self.items[self.read]
        self.read += 1
        if isinstance(item, BaseException):
            raise item
        return item

    def recv_bytes(self):
        return self.recv()


def test_pipe_reader_reads_ahead_up_to_its_bound_then_waits_for_the_writer():
    """The replay's pipe reader (replay.engine._drain) takes the engine's batches as they
    come into a bounded queue, so the engine can run ahead of a slower writer by that many
    batches and no further; it hands on the closing message and stops after it."""
    import queue
    import threading

    from drillriser_ros.replay.engine import _drain

    recv = _FakeRecv(10, 1.5)
    q = queue.Queue(maxsize=4)
    stop = threading.Event()
    t = threading.Thread(target=_drain, args=(recv, q, stop), daemon=True)
    t.start()
    deadline = time.monotonic() + 10.0
    while not q.full() and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(0.2)
    assert q.qsize() == 4 and recv.read == 2 * 5  # the fifth batch waits for room
    got = [q.get() for _ in range(11)]
    t.join(5.0)
    assert not t.is_alive()
    assert got[:10] == [((i,), bytes([i])) for i in range(10)] and got[10] == 1.5


def test_pipe_reader_reports_a_pipe_closed_early_and_stops_when_told():
    import queue
    import threading

    from drillriser_ros.replay.engine import _drain

    q = queue.Queue()
    _drain(_FakeRecv(2, EOFError()), q, threading.Event())
    items = [q.get_nowait() for _ in range(3)]
    assert isinstance(items[2], EOFError) and q.empty()
    # told to stop while the queue is full: returns instead of waiting for room
    full = queue.Queue(maxsize=1)
    stop = threading.Event()
    t = threading.Thread(target=_drain, args=(_FakeRecv(5, 1.0), full, stop), daemon=True)
    t.start()
    time.sleep(0.3)
    stop.set()
    t.join(5.0)
    assert not t.is_alive() and full.qsize() == 1


@pytest.mark.parametrize("method", ["fork", "spawn"])
def test_closing_the_engine_early_stops_its_process(tmp_path, monkeypatch, method):
    """A replay stopped after its first step (an error in the writer, Ctrl-C), or before it
    (the output cannot be opened), leaves no engine process behind, though the engine was
    running ahead; forked or spawned."""
    import math
    import multiprocessing as mp
    import threading

    from drillriser_ros.monitors import params as prm
    from drillriser_ros.replay import engine
    from drillriser_ros.replay.engine import EngineJob, process_engine

    monkeypatch.setattr(engine, "start_method", lambda: method)

    feed = tmp_path / "feed.mcap"
    write_step_feed(feed, duration=30.0)
    rec = load_recording(feed)
    case = coarse_case()
    dt = case.time.step
    params = prm.defaults()
    args = (prm.bounds_from(params, case.water_depth, case.gravity), prm.timeouts_from(params),
            float(params["inputs.reject_hold"]))
    job = EngineJob(case, [(e.name, e.value, e.t) for e in rec.events],
                    [max(int(math.ceil(e.t / dt - 1e-9)), 0) for e in rec.events],
                    int(round(rec.duration / dt)), True, args)
    times = {"engine": 0.0}
    steps = process_engine(job, times, queued_batches=2)
    first = next(steps)
    assert first.k == 0
    steps.close()
    assert not [p for p in mp.active_children() if p.name == "drillriser-replay-engine"]
    assert times["engine"] == 0.0  # no closing message was waited for
    with pytest.raises(StopIteration):
        next(steps)
    # started (at once, so it overlaps the replay's own set-up) and closed before any step
    process_engine(job, times).close()
    assert not [p for p in mp.active_children() if p.name == "drillriser-replay-engine"]
    # nor the thread that hands the process its job
    assert not [t for t in threading.enumerate() if t.name == "drillriser-replay-engine-job"]


def test_a_replay_whose_output_cannot_be_opened_leaves_no_engine_process(tmp_path):
    import multiprocessing as mp

    feed = tmp_path / "feed.mcap"
    write_step_feed(feed, duration=6.0)
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    with pytest.raises(OSError):
        replay(load_recording(feed), coarse_case(), blocker / "out.mcap",
               ReplaySettings(engine_process=True))
    assert not [p for p in mp.active_children() if p.name == "drillriser-replay-engine"]


def test_the_engine_process_is_forked_only_while_no_other_thread_runs():
    """A fork copies the locks other threads hold: with a second thread running the engine
    process is spawned."""
    import sys
    import threading

    from drillriser_ros.replay.engine import start_method

    if threading.active_count() == 1 and sys.platform.startswith("linux"):
        assert start_method() == "fork"
    release = threading.Event()
    other = threading.Thread(target=release.wait, daemon=True)
    other.start()
    try:
        assert start_method() == "spawn"
    finally:
        release.set()
        other.join()


_ENGINE_CHILD = """
import math, sys, time
from drillriser_ros.io.case_file import load_case
from drillriser_ros.monitors import params as prm
from drillriser_ros.replay import engine, load_recording

method, feed = sys.argv[1], sys.argv[2]
engine.start_method = lambda: method
rec = load_recording(feed)
case = load_case(None, {"water_depth": 500.0, "mesh.element_length": 25.0})
dt = case.time.step
params = prm.defaults()
args = (prm.bounds_from(params, case.water_depth, case.gravity), prm.timeouts_from(params),
        float(params["inputs.reject_hold"]))
job = engine.EngineJob(case, [(e.name, e.value, e.t) for e in rec.events],
                       [max(int(math.ceil(e.t / dt - 1e-9)), 0) for e in rec.events],
                       int(round(rec.duration / dt)), True, args)
steps = engine.process_engine(job, {"engine": 0.0}, queued_batches=100_000)
next(steps)
print(steps._proc.pid, flush=True)
time.sleep(120)
"""


@pytest.mark.parametrize("method", ["fork", "spawn"])
def test_the_engine_process_ends_when_the_replay_is_killed(tmp_path, method):
    """SIGKILL of a replay whose engine process, forked or spawned, is computing (its steps
    drained into an unbounded queue, so it never waits on the pipe): the engine process is
    gone within 2 s (it is bound to its parent's life, :mod:`.monitors.lifeline`)."""
    import signal
    import subprocess
    import sys

    import psutil  # installed with distributed (the sweep extra)

    feed = tmp_path / "feed.mcap"
    write_step_feed(feed, duration=3600.0)
    proc = subprocess.Popen([sys.executable, "-c", _ENGINE_CHILD, method, str(feed)],
                            stdout=subprocess.PIPE, text=True)
    child = None
    try:
        line = proc.stdout.readline()
        assert line.strip().isdigit(), f"no engine process reported ({line!r})"
        child = psutil.Process(int(line))
        assert child.ppid() == proc.pid
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
        deadline = time.monotonic() + 3.0
        while time.monotonic() < deadline:
            try:
                if child.status() == psutil.STATUS_ZOMBIE:
                    break
            except psutil.NoSuchProcess:
                break
            time.sleep(0.05)
        waited = 3.0 - (deadline - time.monotonic())
        assert not child.is_running() or child.status() == psutil.STATUS_ZOMBIE, \
            f"the engine process outlived the replay by {waited:.1f} s"
        assert waited <= 2.0
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.stdout.close()
        if child is not None:  # an engine process left behind by a failure: this test's own
            try:
                child.kill()
            except psutil.NoSuchProcess:
                pass
