"""The lean MCAP writer writes what ``mcap.writer.Writer`` writes, byte for byte.

Both writers get the same calls (schemas and channels registered between messages, metadata
and attachments while a chunk is open, log times out of order, explicit flushes, chunks closed
by size) and the same compression; the files must be equal, and the mcap reader must find
every message through the summary's indexes.
"""

from __future__ import annotations

import io
import random

import mcap.writer as mcap_writer  # a dependency: the reference writer
import pytest

from drillriser_ros.io.mcap.writer import ChunkedWriter


def _calls(seed: int, messages: int) -> list[tuple]:
    """A random but reproducible sequence of writer calls."""
    rng = random.Random(seed)
    calls: list[tuple] = [("start", "ros2", "test/1")]
    calls.append(("schema", "std_msgs/msg/String", "ros2msg", b"string data"))
    calls.append(("channel", "/a", "cdr", 1, {"offered_qos_profiles": "- depth: 5"}))
    calls.append(("metadata", "drillriser", {"version": "x", "ü": "unicode é"}))
    calls.append(("attachment", 5, 7, "case.yaml", "application/yaml", b"a: 1\n" * 50))
    t = 1_700_000_000_000_000_000
    channels = 1
    for i in range(messages):
        r = rng.random()
        if r < 0.02 and channels < 6:
            calls.append(("schema", f"pkg/msg/T{channels}", "ros2msg", b"float64 x"))
            calls.append(("channel", f"/t{channels}", "cdr", channels + 1, {}))
            channels += 1
        elif r < 0.03:
            calls.append(("flush",))
        elif r < 0.035:
            calls.append(("metadata", f"m{i}", {"k": str(i)}))
        t += rng.randrange(-2_000_000, 50_000_000)  # now and then backwards
        size = rng.choice([0, 3, 200, 5000, 40_000])
        calls.append(("message", rng.randrange(1, channels + 1), t, rng.randbytes(size),
                      t + rng.randrange(0, 1000), rng.randrange(0, 3)))
    calls.append(("attachment", 9, 9, "late.bin", "application/octet-stream", b"\x00\x01"))
    return calls


def _run(writer, calls: list[tuple]) -> None:
    for c in calls:
        kind = c[0]
        if kind == "start":
            writer.start(profile=c[1], library=c[2])
        elif kind == "schema":
            writer.register_schema(name=c[1], encoding=c[2], data=c[3])
        elif kind == "channel":
            writer.register_channel(topic=c[1], message_encoding=c[2], schema_id=c[3],
                                    metadata=c[4])
        elif kind == "metadata":
            writer.add_metadata(c[1], c[2])
        elif kind == "attachment":
            writer.add_attachment(create_time=c[1], log_time=c[2], name=c[3],
                                  media_type=c[4], data=c[5])
        elif kind == "flush":
            writer.flush()
        else:
            writer.add_message(channel_id=c[1], log_time=c[2], data=c[3], publish_time=c[4],
                               sequence=c[5])
    writer.finish()


@pytest.mark.parametrize("compression", ["none", "zstd", "lz4"])
@pytest.mark.parametrize("seed,messages,chunk_size", [(1, 400, 64 * 1024), (2, 150, 1),
                                                      (3, 0, 1024), (4, 300, 1 << 20)])
def test_files_equal_mcap_writers_byte_for_byte(compression, seed, messages, chunk_size):
    calls = _calls(seed, messages)
    ours, theirs = io.BytesIO(), io.BytesIO()
    comp = {"none": mcap_writer.CompressionType.NONE, "zstd": mcap_writer.CompressionType.ZSTD,
            "lz4": mcap_writer.CompressionType.LZ4}[compression]
    _run(ChunkedWriter(ours, chunk_size=chunk_size, compression=compression, zstd_level=3),
         calls)
    _run(mcap_writer.Writer(theirs, chunk_size=chunk_size, compression=comp), calls)
    assert ours.getvalue() == theirs.getvalue()


def test_every_message_is_found_through_the_summary():
    from mcap.reader import make_reader

    calls = _calls(5, 500)
    out = io.BytesIO()
    w = ChunkedWriter(out, chunk_size=32 * 1024, compression="zstd", zstd_level=1)
    _run(w, calls)
    assert w.tell() == len(out.getvalue())
    sent = sorted((c[2], c[3]) for c in calls if c[0] == "message")
    out.seek(0)
    reader = make_reader(out)
    summary = reader.get_summary()
    assert summary.statistics.message_count == len(sent)
    assert summary.statistics.chunk_count == len(summary.chunk_indexes) > 1
    got = sorted((m.log_time, m.data) for _, _, m in reader.iter_messages(log_time_order=True))
    assert got == sent
    assert [a.name for a in reader.iter_attachments()] == ["case.yaml", "late.bin"]


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match="compression"):
        ChunkedWriter(io.BytesIO(), compression="gzip")
    with pytest.raises(ValueError, match="chunk_size"):
        ChunkedWriter(io.BytesIO(), chunk_size=0)


class _FailingStream(io.BytesIO):
    def __init__(self, fail_after: int):
        super().__init__()
        self.fail_after = fail_after

    def write(self, data):
        if self.tell() + len(data) > self.fail_after:
            raise OSError(28, "No space left on device")
        return super().write(data)


def test_a_failed_chunk_write_is_raised_not_lost():
    """A disk that fills up while a chunk is written: the caller gets the error."""
    w = ChunkedWriter(_FailingStream(5000), chunk_size=1000, compression="none")
    w.start("ros2", "test")
    sid = w.register_schema("a", "ros2msg", b"")
    cid = w.register_channel("/a", "cdr", sid, {})
    with pytest.raises(OSError, match="No space left"):
        for i in range(100):
            w.add_message(cid, i, bytes(300), i)
        w.finish()
