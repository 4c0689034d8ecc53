"""A lean chunked MCAP writer: the file layout of ``mcap.writer.Writer``, fewer copies.

    w = ChunkedWriter(open("out.mcap", "wb"), chunk_size=512 * 1024, compression="zstd")
    w.start(profile="ros2", library="drillriser_ros/0.x")
    sid = w.register_schema("std_msgs/msg/String", "ros2msg", b"string data")
    cid = w.register_channel("/chatter", "cdr", sid, {"offered_qos_profiles": "..."})
    w.add_message(cid, log_time=1_000, data=cdr_bytes, publish_time=1_000)
    w.flush()    # closes the open chunk and flushes the stream (crash safety)
    w.finish()   # data end, summary, footer (the stream stays open)

Why our own
    ``mcap`` 1.6.0's ``Writer`` builds each message as a record object, writes it field by
    field into a ``BytesIO`` that grows by copying, copies the chunk out, writes the
    compressed chunk into a second ``BytesIO`` and copies that to the file: every payload
    byte is copied four to five times, at about 40 us of Python per message. A replay writes
    160 000 messages (1.4 GB) per hour. Here a message is one ``struct`` header and a
    reference to its bytes until the chunk closes; the chunk is joined once, checksummed,
    compressed and written. It also takes the zstd level (mcap's ``Writer`` has no setting).

What it writes
    Exactly the records, in the order, of ``mcap.writer.Writer`` with its defaults (chunked,
    every index, schemas and channels repeated in the summary, statistics, summary offsets,
    chunk CRCs, no data-section CRC): ``test_mcap_writer.py`` holds the two writers'
    files byte-equal for the same calls and compression, and decodable by ``mcap``,
    ``mcap_ros2`` and ``rosbags``. The format is https://mcap.dev/spec.
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Callable, Mapping
from typing import IO

#: The file's first and last eight bytes.
MAGIC = b"\x89MCAP0\r\n"

#: Record opcodes (MCAP specification).
HEADER, FOOTER, SCHEMA, CHANNEL, MESSAGE, CHUNK, MESSAGE_INDEX, CHUNK_INDEX = 1, 2, 3, 4, 5, 6, 7, 8
ATTACHMENT, ATTACHMENT_INDEX, STATISTICS, METADATA, METADATA_INDEX = 9, 10, 11, 12, 13
SUMMARY_OFFSET, DATA_END = 14, 15

#: Compression names (the chunk record's ``compression`` field; "none" writes "").
COMPRESSIONS = ("zstd", "lz4", "none")

_PREFIX = struct.Struct("<BQ")  # opcode, content length [bytes]
_MESSAGE = struct.Struct("<BQHIQQ")  # prefix, channel id, sequence, log / publish time [ns]
_MESSAGE_SIZE = _MESSAGE.size  # 31 bytes before the payload


def _text(value: str) -> bytes:
    """A length-prefixed UTF-8 string."""
    raw = value.encode("utf-8")
    return struct.pack("<I", len(raw)) + raw


def _string_map(items: Mapping[str, str]) -> bytes:
    """A map<string, string>: its byte length, then the pairs."""
    body = b"".join(_text(k) + _text(v) for k, v in items.items())
    return struct.pack("<I", len(body)) + body


def _record(opcode: int, content: bytes) -> bytes:
    return _PREFIX.pack(opcode, len(content)) + content


def compressor(compression: str, zstd_level: int = 3) -> Callable[[bytes], bytes]:
    """The chunk compression function for ``compression`` (zstd at ``zstd_level``; lz4
    frame at its default, as ``mcap`` writes it; "none": the bytes as they are)."""
    if compression == "zstd":
        import zstandard  # loaded only for the compression chosen (about 40 ms)

        return zstandard.ZstdCompressor(level=int(zstd_level)).compress
    if compression == "lz4":
        import lz4.frame  # loaded only for the compression chosen

        return lz4.frame.compress
    if compression == "none":
        return bytes
    raise ValueError(f"compression must be one of {COMPRESSIONS}, got {compression!r}")


class ChunkedWriter:
    """Writes an MCAP file to ``stream`` (opened for binary writing at its start).

    Parameters
    ----------
    stream
        The output; :meth:`finish` does not close it.
    chunk_size
        A chunk closes once its uncompressed records exceed this many bytes [bytes].
    compression
        ``"zstd"``, ``"lz4"`` or ``"none"``.
    zstd_level
        zstd level [-] (3 is zstd's default, what ``mcap``'s writer uses).
    """

    def __init__(self, stream: IO[bytes], chunk_size: int = 1024 * 1024,
                 compression: str = "zstd", zstd_level: int = 3) -> None:
        if chunk_size <= 0:
            raise ValueError("chunk_size must be positive [bytes]")
        self._compress = compressor(compression, zstd_level)
        self._compression = "" if compression == "none" else compression
        self._stream = stream
        self._pos = 0  # bytes written to the stream
        self.chunk_size = int(chunk_size)
        self._schemas: list[bytes] = []  # the records, for the summary
        self._channels: list[bytes] = []
        # the open chunk: record parts (headers and payload references) and its size
        self._parts: list[bytes] = []
        self._size = 0
        self._indices: dict[int, list[int]] = {}  # channel id: [log time, offset, ...]
        self._chunk_start = 0
        self._chunk_end = 0
        self._chunk_messages = 0
        # statistics (of the chunks written; the open chunk's added when it closes)
        self._message_count = 0
        self._start_time = 0
        self._end_time = 0
        self._channel_counts: dict[int, int] = {}
        self._chunk_count = 0
        self._attachment_count = 0
        self._metadata_count = 0
        # summary indexes (the records)
        self._chunk_indexes: list[bytes] = []
        self._attachment_indexes: list[bytes] = []
        self._metadata_indexes: list[bytes] = []

    def tell(self) -> int:
        """Bytes written to the stream so far (the open chunk not included) [bytes]."""
        return self._pos

    def _write(self, data: bytes) -> None:
        self._stream.write(data)
        self._pos += len(data)

    def start(self, profile: str = "", library: str = "") -> None:
        """The magic and the header record."""
        self._write(MAGIC + _record(HEADER, _text(profile) + _text(library)))

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        """A schema (written into the open chunk); returns its id (1, 2, ...)."""
        sid = len(self._schemas) + 1
        rec = _record(SCHEMA, struct.pack("<H", sid) + _text(name) + _text(encoding)
                      + struct.pack("<I", len(data)) + bytes(data))
        self._schemas.append(rec)
        self._add_to_chunk(rec)
        return sid

    def register_channel(self, topic: str, message_encoding: str, schema_id: int,
                         metadata: Mapping[str, str] | None = None) -> int:
        """A channel (written into the open chunk); returns its id (1, 2, ...)."""
        cid = len(self._channels) + 1
        rec = _record(CHANNEL, struct.pack("<HH", cid, schema_id) + _text(topic)
                      + _text(message_encoding) + _string_map(metadata or {}))
        self._channels.append(rec)
        self._add_to_chunk(rec)
        return cid

    def _add_to_chunk(self, rec: bytes) -> None:
        self._parts.append(rec)
        self._size += len(rec)
        if self._size > self.chunk_size:
            self._finish_chunk()

    def add_message(self, channel_id: int, log_time: int, data: bytes, publish_time: int,
                    sequence: int = 0) -> None:
        """One message [times in ns] into the open chunk; ``data`` is kept by reference
        until the chunk closes (it must not change)."""
        counts = self._channel_counts
        counts[channel_id] = counts.get(channel_id, 0) + 1
        if self._chunk_messages == 0:
            self._chunk_start = log_time
        elif log_time < self._chunk_start:
            self._chunk_start = log_time
        if log_time > self._chunk_end:
            self._chunk_end = log_time
        self._chunk_messages += 1
        index = self._indices.get(channel_id)
        if index is None:
            index = self._indices[channel_id] = []
        index.append(log_time)
        index.append(self._size)
        n = len(data)
        self._parts.append(_MESSAGE.pack(MESSAGE, n + 22, channel_id, sequence, log_time,
                                         publish_time))
        self._parts.append(data)
        self._size += _MESSAGE_SIZE + n
        if self._size > self.chunk_size:
            self._finish_chunk()

    def _finish_chunk(self) -> None:
        """Write the open chunk and its message indexes (nothing without messages: then
        its schema and channel records wait for the next chunk)."""
        if self._chunk_messages == 0:
            return
        self._chunk_count += 1
        # the file's statistics follow from its chunks' (every message is in one)
        if self._message_count == 0 or self._chunk_start < self._start_time:
            self._start_time = self._chunk_start
        self._end_time = max(self._end_time, self._chunk_end)
        self._message_count += self._chunk_messages
        raw = b"".join(self._parts)
        packed = self._compress(raw)
        comp = _text(self._compression)
        head = struct.pack("<QQQI", self._chunk_start, self._chunk_end, len(raw),
                           zlib.crc32(raw)) + comp + struct.pack("<Q", len(packed))
        chunk_start = self._pos
        self._write(_PREFIX.pack(CHUNK, len(head) + len(packed)) + head)
        self._write(packed)
        chunk_length = self._pos - chunk_start
        index_start = self._pos
        offsets = []
        records = []
        at = index_start
        for cid, pairs in self._indices.items():
            body = struct.pack(f"<HI{len(pairs)}Q", cid, 8 * len(pairs), *pairs)
            records.append(_record(MESSAGE_INDEX, body))
            offsets.append(struct.pack("<HQ", cid, at))
            at += 9 + len(body)
        self._write(b"".join(records))
        self._chunk_indexes.append(_record(CHUNK_INDEX, struct.pack(
            "<QQQQI", self._chunk_start, self._chunk_end, chunk_start, chunk_length,
            10 * len(offsets)) + b"".join(offsets) + struct.pack("<Q", at - index_start)
            + comp + struct.pack("<QQ", len(packed), len(raw))))
        self._parts = []
        self._size = 0
        self._indices = {}
        self._chunk_start = self._chunk_end = 0
        self._chunk_messages = 0

    def add_metadata(self, name: str, data: Mapping[str, str]) -> None:
        """A metadata record (outside the chunks, at once)."""
        offset = self._pos
        rec = _record(METADATA, _text(name) + _string_map(data))
        self._write(rec)
        self._metadata_count += 1
        self._metadata_indexes.append(_record(METADATA_INDEX, struct.pack(
            "<QQ", offset, len(rec)) + _text(name)))

    def add_attachment(self, create_time: int, log_time: int, name: str, media_type: str,
                       data: bytes) -> None:
        """An attachment record [times in ns] (outside the chunks, at once)."""
        offset = self._pos
        body = (struct.pack("<QQ", log_time, create_time) + _text(name) + _text(media_type)
                + struct.pack("<Q", len(data)) + bytes(data))
        body += struct.pack("<I", zlib.crc32(body))
        rec = _record(ATTACHMENT, body)
        self._write(rec)
        self._attachment_count += 1
        self._attachment_indexes.append(_record(ATTACHMENT_INDEX, struct.pack(
            "<QQQQQ", offset, len(rec), log_time, create_time, len(data)) + _text(name)
            + _text(media_type)))

    def flush(self) -> None:
        """Close the open chunk and flush the stream."""
        self._finish_chunk()
        self._stream.flush()

    def finish(self) -> None:
        """Close the open chunk; write the data end, the summary and the footer."""
        self._finish_chunk()
        self._write(_record(DATA_END, struct.pack("<I", 0)))  # no data-section CRC
        summary_start = self._pos
        stats = _record(STATISTICS, struct.pack(
            "<QHIIIIQQI", self._message_count, len(self._schemas), len(self._channels),
            self._attachment_count, self._metadata_count, self._chunk_count,
            self._start_time, self._end_time, 10 * len(self._channel_counts))
            + b"".join(struct.pack("<HQ", c, n) for c, n in self._channel_counts.items()))
        groups = [(SCHEMA, self._schemas), (CHANNEL, self._channels), (STATISTICS, [stats]),
                  (CHUNK_INDEX, self._chunk_indexes),
                  (ATTACHMENT_INDEX, self._attachment_indexes),
                  (METADATA_INDEX, self._metadata_indexes)]
        parts = []
        offsets = []
        at = summary_start
        for opcode, records in groups:
            group = b"".join(records)
            parts.append(group)
            offsets.append(_record(SUMMARY_OFFSET, struct.pack("<BQQ", opcode, at,
                                                                len(group))))
            at += len(group)
        summary_offset_start = at
        summary = b"".join(parts) + b"".join(offsets)
        footer_head = _PREFIX.pack(FOOTER, 20) + struct.pack(
            "<QQ", summary_start if summary else 0, summary_offset_start)
        crc = zlib.crc32(footer_head, zlib.crc32(summary))
        self._write(summary + footer_head + struct.pack("<I", crc) + MAGIC)
