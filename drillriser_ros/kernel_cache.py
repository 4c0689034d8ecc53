"""Key numba's on-disk kernel cache by the engine's source (run first by the package).

numba invalidates a cached kernel only when the file that defines it changes, not when a
kernel it calls from another file does (numba/numba#1833; numba's documentation, "Cache
invalidation fails to recognize changes in functions defined in a different file"): after an
edit of ``engine/banded.py`` alone, a cached Newton kernel of ``engine/integrator.py`` would go
on running the old solves, silently. The engine's kernels call across files (stepper ->
integrator -> banded, forces -> contact and morison), so the cache lives in a directory named
by a hash of every source file of ``drillriser_ros/engine`` and the numba version: any change
there starts a fresh cache (one compile, about 20 s), a checkout that goes back finds its old
one. The directory is ``$XDG_CACHE_HOME/drillriser_ros/numba/<hash>`` (``~/.cache`` without
``XDG_CACHE_HOME``); the :data:`KEEP` most recently used are kept. ``NUMBA_CACHE_DIR`` set by
the user wins; if the directory cannot be made, numba's default (``__pycache__`` beside the
sources) stays.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
from importlib.metadata import version
from pathlib import Path

#: Cache directories (source versions) kept.
KEEP = 4


def source_key(model_dir: Path, numba_version: str) -> str:
    """Hash of every ``*.py`` of ``model_dir`` (names and bytes) and the numba version."""
    h = hashlib.sha256(numba_version.encode())
    for path in sorted(model_dir.glob("*.py")):
        h.update(b"\0" + path.name.encode() + b"\0" + path.read_bytes())
    return h.hexdigest()[:16]


def _numba_version() -> str:
    try:
        return version("numba")
    except Exception:  # noqa: BLE001 - no metadata: the key still follows the sources
        return "?"


def configure() -> str | None:
    """Point numba's cache at the directory of the present sources; returns it (None when
    ``NUMBA_CACHE_DIR`` was set by the user or the directory could not be made)."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return None
    root = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / \
        "drillriser_ros" / "numba"
    target = root / source_key(Path(__file__).parent / "engine", _numba_version())
    try:
        target.mkdir(parents=True, exist_ok=True)
        os.utime(target)
        old = sorted((p for p in root.iterdir() if p.is_dir() and p != target),
                     key=lambda p: p.stat().st_mtime, reverse=True)
        for p in old[KEEP - 1:]:
            shutil.rmtree(p, ignore_errors=True)
    except OSError:
        return None
    # read by numba when it is first imported (child processes inherit it too); if it
    # already is, set its config before any cached kernel of the package is defined
    os.environ["NUMBA_CACHE_DIR"] = str(target)
    if "numba" in sys.modules:
        sys.modules["numba"].config.CACHE_DIR = str(target)
    return str(target)

