"""Robust linear reading of MCAP files, including files whose writer was killed.

A writer killed before ``finish()`` leaves no summary and no footer, and possibly a record cut
in the middle. :func:`scan` walks the file record by record from the start without seeking,
keeps every complete record (each chunk is decompressed and its CRC checked on its own), and
stops at the first incomplete or corrupt one, saying where and why
(:mod:`.recovery` writes what was readable into a new, valid file and summarises a file for
``drillriser mcap-info``).

    s = scan("run.mcap")
    s.complete            # False: no footer (the writer did not finish)
    for m in s.messages:  # (topic, schema name, log_time ns, publish_time ns, data)
        ...
"""

from __future__ import annotations

import io
import struct
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import (
    Attachment,
    Channel,
    Chunk,
    DataEnd,
    Footer,
    Header,
    Message,
    Metadata,
    Schema,
    Statistics,
)
from mcap.stream_reader import breakup_chunk

#: The 8-byte magic at both ends of an MCAP file.
MAGIC = bytes([137, 77, 67, 65, 80, 48, 13, 10])
_RECORD_HEAD = struct.Struct("<BQ")


class McapReadError(ValueError):
    """Not an MCAP file at all (bad magic, empty file)."""


@dataclass(frozen=True)
class RawMessage:
    """One message as stored: topic, schema name, times [ns] and CDR payload."""

    topic: str
    schema_name: str
    log_time: int
    publish_time: int
    sequence: int
    data: bytes
    channel_id: int


@dataclass
class Scan:
    """Everything readable in one MCAP file, and what was not."""

    path: Path
    size: int
    profile: str = ""
    library: str = ""
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    messages: list[RawMessage] = field(default_factory=list)
    metadata: list[tuple[str, dict[str, str]]] = field(default_factory=list)
    attachments: list[Attachment] = field(default_factory=list)
    #: Messages read per channel id (all of them, whatever ``topics`` kept).
    counts: dict[int, int] = field(default_factory=dict)
    #: First / last log time [ns] over all messages read (None when there are none).
    first_ns: int | None = None
    last_ns: int | None = None
    chunks: int = 0
    #: (message_start_time, message_end_time) [ns] of every readable chunk, in file order.
    chunk_times: list[tuple[int, int]] = field(default_factory=list)
    bad_chunks: int = 0
    compression: set[str] = field(default_factory=set)
    data_end: bool = False
    footer: bool = False
    #: Statistics record of the summary (None when the summary is missing).
    statistics: Statistics | None = None
    #: Byte offset just after the last complete record that was read.
    good_until: int = 0
    #: Why reading stopped early (None: it reached the footer).
    error: str | None = None
    #: Problems that did not stop reading (e.g. a chunk with a bad CRC).
    warnings: list[str] = field(default_factory=list)

    @property
    def complete(self) -> bool:
        """The file was finished: the footer and closing magic are present."""
        return self.footer and self.error is None

    @property
    def lost_bytes(self) -> int:
        """Bytes after the last readable record (an interrupted record or garbage)."""
        return max(0, self.size - self.good_until)

    def topics(self) -> dict[str, dict[str, Any]]:
        """{topic: {type, count, first/last log time [ns], qos}} over the readable messages."""
        out: dict[str, dict[str, Any]] = {}
        for ch in self.channels.values():
            sch = self.schemas.get(ch.schema_id)
            out.setdefault(ch.topic, {"type": sch.name if sch else "", "count": 0,
                                      "first_ns": None, "last_ns": None,
                                      "encoding": ch.message_encoding,
                                      "qos": ch.metadata.get("offered_qos_profiles", "")})
        for m in self.messages:
            t = out[m.topic]
            t["count"] += 1
            t["first_ns"] = m.log_time if t["first_ns"] is None else min(t["first_ns"], m.log_time)
            t["last_ns"] = m.log_time if t["last_ns"] is None else max(t["last_ns"], m.log_time)
        return out

    def time_range(self) -> tuple[int, int] | None:
        """(first, last) log time [ns] of the readable messages, None when there are none."""
        if not self.messages:
            return None
        times = [m.log_time for m in self.messages]
        return min(times), max(times)

    def metadata_dict(self, name: str) -> dict[str, str] | None:
        """The first metadata record called ``name``, if any."""
        for n, d in self.metadata:
            if n == name:
                return d
        return None

    def loss_report(self) -> str:
        """One sentence on what could not be read ('' for a complete, clean file)."""
        parts = []
        if not self.footer:
            parts.append("summary and footer missing (the writer did not finish; its last "
                         "open chunk is lost)")
        if self.error:
            parts.append(f"reading stopped at byte {self.good_until} of {self.size}: "
                         f"{self.error}")
        if self.bad_chunks:
            parts.append(f"{self.bad_chunks} corrupt chunk(s) skipped")
        # against every message read (``counts``), not the ones ``topics`` kept: a scan of
        # the input topics leaves the output topics out on purpose
        read = self.messages_read
        if self.statistics is not None and self.statistics.message_count != read:
            parts.append(f"{self.statistics.message_count - read} of "
                         f"{self.statistics.message_count} messages unreadable")
        return "; ".join(parts)

    @property
    def messages_read(self) -> int:
        """Messages read on a known channel, whether ``topics`` kept them or not."""
        return sum(self.counts.values())


#: Record types a linear read decodes (indexes and summary offsets are not needed).
_RECORD_TYPES = {Opcode.HEADER: Header, Opcode.SCHEMA: Schema, Opcode.CHANNEL: Channel,
                 Opcode.CHUNK: Chunk, Opcode.METADATA: Metadata, Opcode.ATTACHMENT: Attachment,
                 Opcode.DATA_END: DataEnd, Opcode.STATISTICS: Statistics,
                 Opcode.FOOTER: Footer}


def _parse(opcode: int, body: bytes) -> Any:
    stream = ReadDataStream(io.BytesIO(body))
    if opcode == Opcode.MESSAGE:
        return Message.read(stream, len(body))
    record = _RECORD_TYPES.get(opcode)
    return record.read(stream) if record is not None else None


def scan(path: str | Path, *, keep_messages: bool = True,
         topics: Iterable[str] | Callable[[str], bool] | None = None) -> Scan:
    """Read every complete record of ``path`` linearly (no seeking, no summary needed).

    Parameters
    ----------
    keep_messages
        False: count messages but do not keep their payloads.
    topics
        Keep only messages of these topics (names, or a predicate on the name); all messages
        are still counted (``counts``, ``first_ns``, ``last_ns``).

    Raises
    ------
    McapReadError
        If the file does not start with the MCAP magic.
    """
    p = Path(path)
    size = p.stat().st_size
    result = Scan(path=p, size=size)
    if topics is None or callable(topics):
        wanted = topics
    else:
        names = set(topics)
        wanted = names.__contains__
    with open(p, "rb") as f:
        if f.read(len(MAGIC)) != MAGIC:
            raise McapReadError(f"{p}: not an MCAP file (bad or missing magic)")
        result.good_until = len(MAGIC)
        in_summary = False

        def keep(msg: Message) -> None:
            ch = result.channels.get(msg.channel_id)
            if ch is None:
                result.warnings.append(f"message on unknown channel {msg.channel_id}")
                return
            result.counts[msg.channel_id] = result.counts.get(msg.channel_id, 0) + 1
            t = msg.log_time
            result.first_ns = t if result.first_ns is None else min(result.first_ns, t)
            result.last_ns = t if result.last_ns is None else max(result.last_ns, t)
            if wanted is not None and not wanted(ch.topic):
                return
            sch = result.schemas.get(ch.schema_id)
            result.messages.append(RawMessage(
                ch.topic, sch.name if sch else "", msg.log_time, msg.publish_time,
                msg.sequence, bytes(msg.data) if keep_messages else b"", msg.channel_id))

        while True:
            head = f.read(_RECORD_HEAD.size)
            if not head:
                result.error = "unexpected end of file (no footer)"
                break
            if len(head) < _RECORD_HEAD.size:
                result.error = "file ends inside a record header"
                break
            opcode, length = _RECORD_HEAD.unpack(head)
            if length > size:
                result.error = f"record of opcode {opcode:#x} claims {length} bytes (corrupt)"
                break
            body = f.read(length)
            if len(body) < length:
                result.error = (f"file ends inside a record (opcode {opcode:#x}, "
                                f"{len(body)} of {length} bytes)")
                break
            try:
                rec = _parse(opcode, body)
            except Exception as exc:  # noqa: BLE001 - any parse failure ends the readable part
                result.error = f"corrupt record (opcode {opcode:#x}): {exc}"
                break
            result.good_until = f.tell()
            if isinstance(rec, Header):
                result.profile, result.library = rec.profile, rec.library
            elif isinstance(rec, Schema):
                if not in_summary or rec.id not in result.schemas:
                    result.schemas[rec.id] = rec
            elif isinstance(rec, Channel):
                if not in_summary or rec.id not in result.channels:
                    result.channels[rec.id] = rec
            elif isinstance(rec, Message):
                keep(rec)
            elif isinstance(rec, Chunk):
                result.chunks += 1
                result.compression.add(rec.compression or "none")
                try:
                    inner = breakup_chunk(rec, validate_crc=True)
                except Exception as exc:  # noqa: BLE001 - skip a bad chunk, keep reading
                    result.bad_chunks += 1
                    result.warnings.append(f"chunk at byte {result.good_until - length - 9} "
                                           f"unreadable: {exc}")
                    continue
                result.chunk_times.append((rec.message_start_time, rec.message_end_time))
                for r in inner:
                    if isinstance(r, Schema):
                        result.schemas[r.id] = r
                    elif isinstance(r, Channel):
                        result.channels[r.id] = r
                    elif isinstance(r, Message):
                        keep(r)
            elif isinstance(rec, Metadata):
                result.metadata.append((rec.name, dict(rec.metadata)))
            elif isinstance(rec, Attachment):
                result.attachments.append(rec)
            elif isinstance(rec, DataEnd):
                result.data_end = True
                in_summary = True
            elif isinstance(rec, Statistics):
                result.statistics = rec
            elif isinstance(rec, Footer):
                result.footer = True
                tail = f.read(len(MAGIC))
                if tail != MAGIC:
                    result.error = "closing magic missing after the footer"
                else:
                    result.good_until = f.tell()
                break
    return result


def sorted_messages(s: Scan) -> list[RawMessage]:
    """The readable messages in log-time order (stable for equal times)."""
    return sorted(s.messages, key=lambda m: m.log_time)


def decoder_for(schema: Schema, channel: Channel) -> Any:
    """A function CDR bytes -> message object, built from the schema text (no ROS needed)."""
    from mcap_ros2.decoder import DecoderFactory  # mcap_ros2 is optional (decoding only)

    dec = DecoderFactory().decoder_for(channel.message_encoding, schema)
    if dec is None:
        raise McapReadError(f"no decoder for channel {channel.topic!r} "
                            f"({channel.message_encoding}, {schema.encoding})")
    return dec


def decoded(s: Scan, topics: Iterable[str] | None = None) -> Iterator[tuple[RawMessage, Any]]:
    """(raw message, decoded object) in log-time order, decoding with each schema's text."""
    wanted = None if topics is None else set(topics)
    decoders: dict[int, Any] = {}
    for m in sorted_messages(s):
        if wanted is not None and m.topic not in wanted:
            continue
        dec = decoders.get(m.channel_id)
        if dec is None:
            ch = s.channels[m.channel_id]
            dec = decoders[m.channel_id] = decoder_for(s.schemas[ch.schema_id], ch)
        yield m, dec(m.data)
