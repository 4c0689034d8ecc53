"""What a replay counts as lost from its input: only messages it could not read.

A node run records the inputs and its own outputs; the replay reads the inputs only and
leaves the outputs out on purpose. A complete recording reports nothing lost (in the
replay's messages, its output metadata and ``drillriser mcap-info``); a truncated one and
one with a corrupt chunk report what is really gone.
"""

from __future__ import annotations

import io

import pytest
from mcap.opcode import Opcode
from mcap.records import Chunk, Message
from mcap.stream_reader import StreamReader, breakup_chunk

from drillriser_ros.cli import main
from drillriser_ros.io.case_file import dump_case, load_case
from drillriser_ros.io.mcap import read as mcap_read
from drillriser_ros.replay import load_recording

pytestmark = pytest.mark.io

T0 = 1_700_000_000_000_000_000
#: Recording length [s] at 10 Hz (chunks of <= 1 s: several chunks).
SECONDS = 4
RATE_HZ = 10


def _coarse_yaml() -> str:
    return dump_case(load_case(None, {"water_depth": 500.0, "mesh.element_length": 25.0}))


def write_node_like_recording(path) -> int:
    """What ``drillriser node --mcap`` writes, in small: the twin's logger with the case,
    the vessel offset and sea state (inputs) and joint states and diagnostics (outputs) at
    10 Hz. Returns the number of messages."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from geometry_msgs.msg import PointStamped, Vector3Stamped
    from sensor_msgs.msg import JointState

    from drillriser_ros.io.mcap.log import McapLogger

    n = 0
    with McapLogger(path, case_yaml=_coarse_yaml(), handle_signals=False,
                    threaded=False) as log:
        wave = Vector3Stamped()
        wave.vector.x, wave.vector.y = 1.0, 8.0
        assert log.log("sea_state/wave", wave, T0)
        n += 1
        for k in range(SECONDS * RATE_HZ + 1):
            t = T0 + k * 1_000_000_000 // RATE_HZ
            off = PointStamped()
            off.point.x = 2.0 + 0.05 * k
            joints = JointState(name=["upper_flex_joint", "lower_flex_joint"],
                                position=[0.01, 0.02])
            diag = DiagnosticArray(status=[DiagnosticStatus(name="drillriser: solver",
                                                            message="real time")])
            assert log.log("vessel/offset", off, t)
            assert log.log("riser/joint_states", joints, t)
            assert log.log("/diagnostics", diag, t)
            n += 3
    return n


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    path = tmp_path_factory.mktemp("loss") / "node.mcap"
    total = write_node_like_recording(path)
    return path, total


def _chunks(data: bytes) -> list[tuple[int, int, int]]:
    """(byte offset, record length, messages inside) of every chunk record of a file."""
    out, pos = [], 8
    while pos + 9 <= len(data):
        op, length = data[pos], int.from_bytes(data[pos + 1:pos + 9], "little")
        if op == Opcode.FOOTER:
            break
        if op == Opcode.CHUNK:
            out.append((pos, length))
        pos += 9 + length
    records = StreamReader(io.BytesIO(data), emit_chunks=True).records
    counts = [sum(isinstance(r, Message) for r in breakup_chunk(c))
              for c in records if isinstance(c, Chunk)]
    return [(p, n, c) for (p, n), c in zip(out, counts, strict=True)]


def test_a_complete_recording_reports_nothing_lost(recording, tmp_path, capsys):
    path, total = recording
    inputs = load_recording(path)  # reads the input topics, skips the outputs
    assert inputs.complete and inputs.loss_report == ""
    s = mcap_read.scan(path, topics=["/vessel/offset"])
    assert s.statistics.message_count == total == s.messages_read > len(s.messages)
    assert s.loss_report() == ""

    out = tmp_path / "out.mcap"
    assert main(["replay", str(path), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "lost from the input" not in err and "incomplete" not in err, err
    meta = mcap_read.scan(out).metadata_dict("drillriser")
    assert meta["replay_source_complete"] == "true"
    assert meta["replay_source_loss"] == "none"

    assert main(["mcap-info", str(path)]) == 0
    info = capsys.readouterr().out
    assert "lost:" not in info, info


def test_a_corrupt_chunk_counts_its_messages_as_lost(recording, tmp_path):
    path, total = recording
    data = bytearray(path.read_bytes())
    chunks = _chunks(bytes(data))
    assert len(chunks) >= 3
    pos, length, inside = chunks[1]
    data[pos + 9 + length - 8] ^= 0xFF  # a byte of the compressed records: CRC/zstd fails
    bad = tmp_path / "bad_chunk.mcap"
    bad.write_bytes(bytes(data))
    want = f"1 corrupt chunk(s) skipped; {inside} of {total} messages unreadable"
    for topics in (None, ["/vessel/offset"]):  # the same loss whatever the scan keeps
        s = mcap_read.scan(bad, topics=topics)
        assert s.loss_report() == want
    assert load_recording(bad).loss_report == want


def test_a_truncated_recording_reports_where_it_ends(recording, tmp_path, capsys):
    path, total = recording
    data = path.read_bytes()
    pos, length, _ = _chunks(data)[2]
    cut_at = pos + length // 2
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[:cut_at])
    s = mcap_read.scan(cut, topics=["/vessel/offset"])
    assert s.messages_read < total
    report = s.loss_report()
    assert report.startswith("summary and footer missing")
    assert f"reading stopped at byte {pos} of {cut_at}" in report

    out = tmp_path / "out.mcap"
    assert main(["replay", str(cut), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert f"lost from the input: {report}" in err
    meta = mcap_read.scan(out).metadata_dict("drillriser")
    assert meta["replay_source_loss"] == report
