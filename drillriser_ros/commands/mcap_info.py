"""``drillriser mcap-info FILE [--recover OUT]``: what an MCAP file holds, even a broken one.

Reads the file linearly (no summary needed), so a recording whose writer was killed still
reports its topics, types, message counts, time range and metadata, and says whether the
summary/footer is missing and how many bytes at the end could not be read. ``--recover OUT``
writes everything readable into a new, valid file.
"""

from __future__ import annotations

import argparse
import json
import sys
from datetime import UTC, datetime

from ..errors import UserError

NAME = "mcap-info"
HELP = "summarise an MCAP recording (also a truncated one); --recover writes a valid copy"
ORDER = 70


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``drillriser mcap-info``."""
    parser.add_argument("file", metavar="FILE", help="MCAP file")
    parser.add_argument("--recover", metavar="OUT",
                        help="write every readable message, schema, channel, metadata and "
                             "attachment into the new file OUT")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.add_argument("--metadata", action="store_true",
                        help="print metadata values in full (the case YAML, ...)")


def _time(ns: int | None) -> str:
    if ns is None:
        return "-"
    if ns > 10**17:  # looks like a Unix time: show it as UTC too
        utc = datetime.fromtimestamp(ns / 1e9, tz=UTC).strftime("%Y-%m-%d %H:%M:%S.%f")[:-3]
        return f"{ns / 1e9:.3f} s ({utc} UTC)"
    return f"{ns / 1e9:.3f} s"


def _print(d: dict, full_metadata: bool) -> None:
    state = "complete" if d["complete"] else "INCOMPLETE"
    print(f"file:        {d['file']} ({d['size_bytes']} bytes, {state})")
    print(f"profile:     {d['profile'] or '-'}   library: {d['library'] or '-'}")
    print(f"summary:     {'present' if d['summary_present'] else 'MISSING'}   footer: "
          f"{'present' if d['footer_present'] else 'MISSING'}")
    print(f"chunks:      {d['chunks']} ({', '.join(d['compression']) or '-'})"
          + (f", {d['bad_chunks']} corrupt" if d["bad_chunks"] else ""))
    print(f"messages:    {d['messages']}"
          + (f" (summary says {d['summary_message_count']})"
             if d["summary_message_count"] is not None else ""))
    print(f"start:       {_time(d['start_ns'])}")
    print(f"end:         {_time(d['end_ns'])}")
    print(f"duration:    {d['duration_s']:.3f} s")
    print("topics:")
    width = max((len(t) for t in d["topics"]), default=5)
    for topic, t in sorted(d["topics"].items()):
        qos = t["qos"]
        rel = dur = ""
        for line in qos.splitlines():
            key, _, value = line.strip(" -").partition(":")
            if key == "reliability":
                rel = value.strip()
            elif key == "durability":
                dur = value.strip()
        q = f"  [{rel}, {dur}]" if rel else "  [no QoS metadata]"
        print(f"  {topic:<{width}}  {t['count']:>7}  {t['type']}{q}")
    if d["metadata"]:
        print("metadata:")
        for name, values in d["metadata"].items():
            for k, v in values.items():
                text = v if full_metadata or len(v) <= 60 and "\n" not in v else (
                    f"<{len(v)} characters; --metadata shows it>")
                print(f"  {name}.{k}: {text}")
    if d["attachments"]:
        print("attachments:")
        for a in d["attachments"]:
            print(f"  {a['name']} ({a['media_type']}, {a['bytes']} bytes)")
    if d["loss_report"]:
        print(f"lost:        {d['loss_report']}")
        print(f"readable:    up to byte {d['readable_until_byte']}; {d['lost_bytes']} bytes "
              "after it unreadable")
    for w in d["warnings"]:
        print(f"warning:     {w}")


def run(args: argparse.Namespace) -> int:
    """Print the summary; recover with --recover."""
    # the MCAP reader (mcap, zstandard, lz4): ~0.03 s to import, so only when a file is read
    from ..io.mcap import read as mcap_read
    from ..io.mcap import recovery as mcap_recovery

    try:
        d = mcap_recovery.info(args.file)
    except mcap_read.McapReadError as exc:
        raise UserError(str(exc)) from None
    if args.json:
        print(json.dumps(d, indent=2))
    else:
        _print(d, args.metadata)
    if args.recover:
        try:
            r = mcap_recovery.recover(args.file, args.recover)
        except ValueError as exc:
            raise UserError(str(exc)) from None
        print(f"recovered:   {r.messages} messages on {r.channels} channels from "
              f"{r.chunks_read} chunks into {r.out}", file=sys.stderr if args.json else
              sys.stdout)
    return 0
