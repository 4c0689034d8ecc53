"""The fatigue monitor's state file: atomic writes, checksums, corrupt files kept aside.

A state file is JSON ``{"format", "version", "checksum", "payload"}``; ``checksum`` is the
SHA-256 of the payload's canonical JSON (sorted keys, no spaces), so a truncated, edited or
bit-flipped file is detected. numpy arrays in the payload are stored as
``{"__ndarray__": dtype, "shape": [...], "base64": ...}`` of their little-endian bytes and
floats with Python's shortest round-trip repr, so a restored state equals the saved one bit
for bit (and a large state is written in milliseconds, not as text numbers).

Writes go to a temporary file in the same directory, are flushed and fsync'ed, then
``os.replace``'d over the old file (atomic on POSIX), and the directory is fsync'ed: a crash
leaves either the old or the new state, never a mix. A file that cannot be read as a state
is renamed aside (``<name>.corrupt-<UTC time>``) and reported through
:class:`CorruptStateFile`; it is never overwritten or deleted.
"""

from __future__ import annotations

import base64
import contextlib
import hashlib
import json
import os
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

#: Value of the ``format`` key.
FORMAT = "drillriser-fatigue-state"
#: Version of the layout.
VERSION = 1


class CorruptStateFile(RuntimeError):
    """The state file could not be used; it was renamed to ``kept_as``."""

    def __init__(self, message: str, path: Path, kept_as: Path | None) -> None:
        super().__init__(message)
        self.path = path
        self.kept_as = kept_as


def encode(value: Any) -> Any:
    """``value`` with numpy arrays replaced by their base64 form (see the module docstring)."""
    if isinstance(value, np.ndarray):
        a = np.ascontiguousarray(value)
        le = a.astype(a.dtype.newbyteorder("<"), copy=False)
        return {"__ndarray__": le.dtype.str, "shape": list(a.shape),
                "base64": base64.b64encode(le.tobytes()).decode("ascii")}
    if isinstance(value, dict):
        return {str(k): encode(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [encode(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def decode(value: Any) -> Any:
    """Inverse of :func:`encode`."""
    if isinstance(value, dict):
        if "__ndarray__" in value:
            raw = base64.b64decode(value["base64"].encode("ascii"), validate=True)
            return np.frombuffer(raw, dtype=np.dtype(value["__ndarray__"])).reshape(
                value["shape"]).copy()
        return {k: decode(v) for k, v in value.items()}
    if isinstance(value, list):
        return [decode(v) for v in value]
    return value


def _canonical(payload: Any) -> bytes:
    return json.dumps(payload, sort_keys=True, separators=(",", ":"),
                      allow_nan=False).encode("utf-8")


def checksum(payload: Any) -> str:
    """SHA-256 hex digest of the payload's canonical JSON."""
    return hashlib.sha256(_canonical(payload)).hexdigest()


def save_state(path: str | os.PathLike[str], payload: dict[str, Any]) -> Path:
    """Write ``payload`` (plain JSON types with finite floats, and numpy arrays) to ``path``
    atomically."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    plain = encode(payload)
    doc = {"format": FORMAT, "version": VERSION, "checksum": checksum(plain),
           "payload": plain}
    data = json.dumps(doc, sort_keys=True, allow_nan=False).encode("utf-8")
    fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=f".{p.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, p)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    with contextlib.suppress(OSError):  # make the rename itself durable
        dfd = os.open(p.parent, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)
    return p


def keep_aside(path: Path, reason: str = "corrupt") -> Path:
    """Rename ``path`` to ``<name>.<reason>-<UTC time>[-k]`` (never over an existing file)."""
    stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
    base = path.with_name(f"{path.name}.{reason}-{stamp}")
    target, k = base, 1
    while target.exists():
        target = base.with_name(f"{base.name}-{k}")
        k += 1
    os.replace(path, target)
    return target


def load_state(path: str | os.PathLike[str]) -> dict[str, Any] | None:
    """The payload of the state file at ``path``; None when there is no file.

    Raises
    ------
    CorruptStateFile
        When the file is unreadable, not JSON, not a state file, or fails its checksum;
        the file has then been renamed aside (see :func:`keep_aside`).
    """
    p = Path(path)
    if not p.exists():
        return None
    try:
        doc = json.loads(p.read_bytes().decode("utf-8"))
        if not isinstance(doc, dict) or doc.get("format") != FORMAT:
            raise ValueError("not a drillriser fatigue state file")
        if doc.get("version") != VERSION:
            raise ValueError(f"unsupported version {doc.get('version')!r}")
        payload = doc["payload"]
        if not isinstance(payload, dict) or checksum(payload) != doc.get("checksum"):
            raise ValueError("checksum mismatch")
        payload = decode(payload)
    except (OSError, UnicodeDecodeError, ValueError, KeyError, TypeError,
            AttributeError) as exc:
        kept = None
        with contextlib.suppress(OSError):
            kept = keep_aside(p)
        where = f"kept as {kept}" if kept is not None else "could not be renamed"
        raise CorruptStateFile(f"fatigue state file {p} is unusable ({exc}); {where}", p,
                               kept) from None
    return payload
