"""What a recording holds, and a valid copy of whatever of it can still be read.

    info("run.mcap")                       # JSON-able summary (``drillriser mcap-info``)
    recover("run.mcap", "run_fixed.mcap")  # after a kill -9: every readable record, finished

Both read the file linearly with :func:`drillriser_ros.io.mcap.read.scan`, so a file whose
writer was killed (no summary, a record cut short) is handled like a complete one.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .read import scan, sorted_messages


@dataclass(frozen=True)
class Recovery:
    """What :func:`recover` wrote."""

    source: Path
    out: Path
    messages: int
    channels: int
    chunks_read: int
    bad_chunks: int
    lost_bytes: int
    report: str


def recover(path: str | Path, out: str | Path, *, compression: str = "zstd") -> Recovery:
    """Write every readable schema, channel, message, metadata and attachment of ``path``
    into a new, finished MCAP file ``out`` (messages in log-time order)."""
    # mcap's writer loads its compressors (zstandard, lz4): only a recovery writes with it
    from mcap.writer import CompressionType, Writer

    s = scan(path)
    outp = Path(out)
    if outp.resolve() == s.path.resolve():
        raise ValueError("--recover must write a different file than it reads")
    comp = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4,
            "none": CompressionType.NONE}[compression]
    outp.parent.mkdir(parents=True, exist_ok=True)
    with open(outp, "wb") as f:
        w = Writer(f, compression=comp)
        w.start(profile=s.profile, library=s.library or "drillriser_ros mcap-info --recover")
        schema_ids: dict[int, int] = {}
        channel_ids: dict[int, int] = {}
        for sid, sch in s.schemas.items():
            schema_ids[sid] = w.register_schema(name=sch.name, encoding=sch.encoding,
                                                data=sch.data)
        for cid, ch in s.channels.items():
            channel_ids[cid] = w.register_channel(
                topic=ch.topic, message_encoding=ch.message_encoding,
                schema_id=schema_ids.get(ch.schema_id, 0), metadata=dict(ch.metadata))
        for name, data in s.metadata:
            w.add_metadata(name, data)
        w.add_metadata("recovery", {"source": s.path.name, "chunks_read": str(s.chunks),
                                    "bad_chunks": str(s.bad_chunks),
                                    "lost_bytes": str(s.lost_bytes),
                                    "report": s.loss_report() or "file was complete"})
        for a in s.attachments:
            w.add_attachment(create_time=a.create_time, log_time=a.log_time, name=a.name,
                             media_type=a.media_type, data=a.data)
        for m in sorted_messages(s):
            w.add_message(channel_id=channel_ids[m.channel_id], log_time=m.log_time,
                          data=m.data, publish_time=m.publish_time, sequence=m.sequence)
        w.finish()
    return Recovery(s.path, outp, len(s.messages), len(s.channels), s.chunks, s.bad_chunks,
                    s.lost_bytes, s.loss_report())


def info(path: str | Path) -> dict[str, Any]:
    """A JSON-able summary of ``path``: header, topics, counts, time range, metadata, health."""
    s = scan(path, keep_messages=False)
    tr = s.time_range()
    return {
        "file": str(s.path),
        "size_bytes": s.size,
        "profile": s.profile,
        "library": s.library,
        "complete": s.complete,
        "summary_present": s.data_end and s.footer,
        "footer_present": s.footer,
        "chunks": s.chunks,
        "bad_chunks": s.bad_chunks,
        "compression": sorted(s.compression),
        "messages": len(s.messages),
        "summary_message_count": s.statistics.message_count if s.statistics else None,
        "start_ns": tr[0] if tr else None,
        "end_ns": tr[1] if tr else None,
        "duration_s": (tr[1] - tr[0]) / 1e9 if tr else 0.0,
        "topics": s.topics(),
        "schemas": sorted({sch.name for sch in s.schemas.values()}),
        "metadata": {name: data for name, data in s.metadata},
        "attachments": [{"name": a.name, "media_type": a.media_type, "bytes": len(a.data)}
                        for a in s.attachments],
        "readable_until_byte": s.good_until,
        "lost_bytes": s.lost_bytes,
        "error": s.error,
        "warnings": list(s.warnings),
        "loss_report": s.loss_report(),
    }
