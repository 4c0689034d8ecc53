"""A killed writer's file: its completed chunks read linearly, mcap-info reports it, --recover
writes a valid file, and a cut in the middle of a record is found and survived."""

import os
import signal
import subprocess
import sys
import textwrap

import pytest

from drillriser_ros.cli import main
from drillriser_ros.io.mcap import read as mcap_read
from drillriser_ros.io.mcap import recovery as mcap_recovery

pytestmark = pytest.mark.io

T0 = 1_700_000_000_000_000_000
#: Messages the killed writer logs: 1 Hz sea state and 10 Hz vessel offset over 4.95 s.
N_OFFSET = 50

_WRITER = textwrap.dedent("""
    import sys, time
    from geometry_msgs.msg import PointStamped, Vector3Stamped
    from drillriser_ros.io.mcap.log import McapLogger
    log = McapLogger(sys.argv[1], case_yaml="name: killed\\n")
    T0 = 1_700_000_000_000_000_000
    for i in range(50):
        t = T0 + i * 100_000_000
        m = PointStamped(); m.point.x = 5.0 + 0.1 * i
        m.header.stamp.sec, m.header.stamp.nanosec = divmod(t, 1_000_000_000)
        log.log("vessel/offset", m, t)
        if i % 10 == 0:
            w = Vector3Stamped(); w.vector.x, w.vector.y, w.vector.z = 3.0, 9.0, 0.0
            log.log("sea_state/wave", w, t)
    while log.stats()["written"] < 55:
        time.sleep(0.01)
    time.sleep(0.2)
    print("ready", flush=True)
    time.sleep(60)
""")


@pytest.fixture(scope="module")
def killed(tmp_path_factory):
    """A file whose writer got SIGKILL after writing ~5 s (completed chunks + one open)."""
    path = tmp_path_factory.mktemp("kill") / "killed.mcap"
    proc = subprocess.Popen([sys.executable, "-c", _WRITER, str(path)],
                            stdout=subprocess.PIPE, text=True, env=dict(os.environ))
    try:
        assert proc.stdout.readline().strip() == "ready"
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    return path


def test_completed_chunks_survive_kill_9(killed):
    s = mcap_read.scan(killed)
    assert not s.complete and not s.footer and s.statistics is None
    assert "summary and footer missing" in s.loss_report()
    # the chunk open at the kill (at most ~1 s of log time = 10 offsets) is lost, no more
    offsets = [m for m in s.messages if m.topic == "/vessel/offset"]
    assert N_OFFSET - 11 <= len(offsets) < N_OFFSET
    assert s.chunks >= 4 and s.bad_chunks == 0
    assert s.metadata_dict("case") == {"yaml": "name: killed\n"}
    # log times contiguous from the start: nothing in the middle is missing
    times = sorted(m.log_time for m in offsets)
    assert times == [T0 + i * 100_000_000 for i in range(len(offsets))]


def test_mcap_info_reports_a_killed_file(killed, capsys):
    assert main(["mcap-info", str(killed)]) == 0
    out = capsys.readouterr().out
    assert "INCOMPLETE" in out and "summary:     MISSING" in out
    assert "/vessel/offset" in out and "geometry_msgs/msg/PointStamped" in out
    assert "case.yaml" in out and "drillriser.version" in out


@pytest.mark.filterwarnings("ignore::DeprecationWarning")
def test_recover_writes_a_valid_file(killed, tmp_path, capsys):
    from mcap_ros2.reader import read_ros2_messages

    out = tmp_path / "recovered.mcap"
    assert main(["mcap-info", str(killed), "--recover", str(out)]) == 0
    assert "recovered:" in capsys.readouterr().out
    before = mcap_read.scan(killed)
    after = mcap_read.scan(out)
    assert after.complete and after.profile == "ros2"
    assert len(after.messages) == len(before.messages)
    assert after.metadata_dict("recovery")["source"] == "killed.mcap"
    assert [a.name for a in after.attachments] == ["case.yaml"]
    msgs = list(read_ros2_messages(str(out), topics=["/vessel/offset"]))
    assert [round(m.ros_msg.point.x, 6) for m in msgs] == [
        round(5.0 + 0.1 * i, 6) for i in range(len(msgs))]
    # the recovered channel keeps the QoS metadata
    ch = next(c for c in after.channels.values() if c.topic == "/vessel/offset")
    assert "best_effort" in ch.metadata["offered_qos_profiles"]


def _records(data: bytes) -> list[tuple[int, int, int]]:
    """(offset, opcode, length) of the top-level records of an MCAP byte string."""
    out, pos = [], 8
    while pos + 9 <= len(data):
        op, length = data[pos], int.from_bytes(data[pos + 1:pos + 9], "little")
        out.append((pos, op, length))
        pos += 9 + length
    return out


def test_cut_inside_a_record(killed, tmp_path):
    from mcap.opcode import Opcode

    data = killed.read_bytes()
    last_chunk = [r for r in _records(data) if r[1] == Opcode.CHUNK][-1]
    end = last_chunk[0] + 9 + last_chunk[2] // 2  # the file ends in the middle of a chunk
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[:end])
    s = mcap_read.scan(cut)
    assert s.error is not None and "ends inside" in s.error
    assert s.good_until == last_chunk[0] and s.lost_bytes == end - last_chunk[0]
    assert 0 < len(s.messages) < len(mcap_read.scan(killed).messages)
    d = mcap_recovery.info(cut)
    assert d["lost_bytes"] == s.lost_bytes and not d["complete"]
    r = mcap_recovery.recover(cut, tmp_path / "cut_rec.mcap")
    assert r.messages == len(s.messages) and mcap_read.scan(r.out).complete


def test_corrupt_chunk_is_skipped(killed, tmp_path):
    data = bytearray(killed.read_bytes())
    s = mcap_read.scan(killed)
    # flip a byte inside the compressed payload of the second chunk
    from mcap.opcode import Opcode

    pos, _, length = [r for r in _records(bytes(data)) if r[1] == Opcode.CHUNK][1]
    data[pos + 9 + length - 5] ^= 0xFF
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    b = mcap_read.scan(bad)
    assert b.bad_chunks == 1 and b.chunks == s.chunks
    assert len(b.messages) < len(s.messages)


def test_not_mcap(tmp_path, capsys):
    p = tmp_path / "x.mcap"
    p.write_bytes(b"hello world")
    assert main(["mcap-info", str(p)]) == 2
    assert "not an MCAP file" in capsys.readouterr().err
