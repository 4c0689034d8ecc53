"""Where the twin's Rerun stream goes and how it is drawn: :class:`SinkSpec` (file, gRPC
server, connect, spawn), :class:`RerunSettings`, and the lazy import of ``rerun``.

    spec = SinkSpec.parse("serve:9877")      # or "out/run.rrd", "rerun+http://...", "spawn"
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from ...assessments.limits import DRILLING_VON_MISES_FRACTION, DRILLSTRING_VON_MISES_FRACTION

#: The SDK version this module is written against (setup.py pins it; .rrd files are only
#: readable by the same or the next viewer version).
RERUN_VERSION = "0.41.0"
#: Application id of the recordings.
APP_ID = "drillriser_ros"


# ---------------------------------------------------------------- limits shown as lines
#: Mean flex-joint angle limit while drilling [deg]. API RP 16Q (1993) Table 3.1.
FLEX_JOINT_MEAN_LIMIT_DEG = 2.0
#: Maximum flex-joint angle limit while drilling [deg]. API RP 16Q (1993) Table 3.1.
FLEX_JOINT_MAX_LIMIT_DEG = 4.0
#: Allowable von Mises stress of the riser as a fraction of yield [-]: the drilling alarm's
#: API RP 16Q (1993) value 0.4 (unconfirmed), so the line drawn is the one the alarm uses.
ALLOWABLE_FRACTION = DRILLING_VON_MISES_FRACTION
#: Allowable von Mises stress of the drillstring as a fraction of the drill pipe's yield [-]:
#: the alarm's API RP 7G value 0.9 (unconfirmed).
DRILLSTRING_ALLOWABLE_FRACTION = DRILLSTRING_VON_MISES_FRACTION
#: Window of the running mean flex-joint angle [s] (several wave periods).
MEAN_WINDOW_S = 60.0


class RerunUnavailable(RuntimeError):
    """rerun-sdk is missing, or the requested sink cannot work here (e.g. no display)."""


def require_rerun() -> Any:
    """Import and return ``rerun``, or raise :class:`RerunUnavailable` with the fix."""
    try:
        import rerun  # rerun is optional: imported when a sink is made
    except ImportError as exc:  # pragma: no cover - rerun is installed with [all]
        raise RerunUnavailable(
            f"Rerun output needs rerun-sdk=={RERUN_VERSION}: pip install "
            f"'rerun-sdk=={RERUN_VERSION}' (or install drillriser_ros with [all])") from exc
    return rerun


# ---------------------------------------------------------------- sink specification
@dataclass(frozen=True)
class SinkSpec:
    """Where a recording goes.

    kind is one of ``"file"`` (``path``), ``"serve"`` (a gRPC server on ``host:port`` that
    viewers connect to later; buffers up to ``memory_limit``), ``"connect"`` (a viewer at
    ``url``) or ``"spawn"`` (start a local viewer; needs a display).
    """

    kind: str
    path: Path | None = None
    url: str | None = None
    #: Interface the gRPC server binds to; 127.0.0.1 keeps it on this machine, "0.0.0.0"
    #: lets viewers on the rig network connect.
    host: str = "127.0.0.1"
    port: int = 9876
    #: Memory the gRPC server (serve) or spawned viewer may use for buffering.
    memory_limit: str = "256MB"

    KINDS = ("file", "serve", "connect", "spawn")

    def __post_init__(self) -> None:
        if self.kind not in self.KINDS:
            raise ValueError(f"rerun sink kind must be one of {', '.join(self.KINDS)}, "
                             f"got {self.kind!r}")
        if self.kind == "file" and self.path is None:
            raise ValueError("a file sink needs a path")
        if self.kind == "connect" and not self.url:
            raise ValueError("a connect sink needs a URL")
        if not 0 < int(self.port) < 65536:
            raise ValueError(f"port must be in 1..65535, got {self.port!r}")

    @classmethod
    def parse(cls, text: str | os.PathLike[str] | SinkSpec) -> SinkSpec:
        """Parse a sink spec string.

        * ``FILE.rrd`` or ``file:FILE`` - save to a file;
        * ``serve``, ``serve:PORT``, ``serve:HOST:PORT`` - serve gRPC (default 127.0.0.1:9876);
        * ``rerun+http://HOST:PORT/proxy`` (or ``rerun://``, ``rerun+https://``) - connect;
        * ``spawn`` - spawn a local viewer.
        """
        if isinstance(text, SinkSpec):
            return text
        if isinstance(text, os.PathLike):
            return cls("file", path=Path(text))
        s = str(text).strip()
        low = s.lower()
        if low.startswith(("rerun://", "rerun+http://", "rerun+https://")):
            return cls("connect", url=s)
        if low == "spawn":
            return cls("spawn")
        if low == "serve" or low.startswith("serve:"):
            parts = s.split(":")[1:]
            try:
                if len(parts) == 0:
                    return cls("serve")
                if len(parts) == 1:
                    return cls("serve", port=int(parts[0]))
                if len(parts) == 2:
                    return cls("serve", host=parts[0], port=int(parts[1]))
            except ValueError:
                pass
            raise ValueError(f"rerun sink {s!r}: expected serve, serve:PORT or serve:HOST:PORT")
        if low.startswith("file:"):
            return cls("file", path=Path(s[5:]))
        if low.endswith(".rrd"):
            return cls("file", path=Path(s))
        raise ValueError(f"rerun sink {s!r}: expected FILE.rrd, file:PATH, serve[:[HOST:]PORT], "
                         "rerun+http://HOST:PORT/proxy or spawn")


# ---------------------------------------------------------------- settings and extras
@dataclass(frozen=True)
class RerunSettings:
    """How the twin is drawn and how fast it is logged."""

    #: Factor applied to lateral positions in the 3D view [-] (paper figures: 10).
    lateral_exaggeration: float = 10.0
    #: The first frame fixes the factor actually used: the largest of lateral_exaggeration,
    #: 5, 2, 1 that keeps its exaggerated deflection within this fraction of the water depth
    #: (so large deflections do not leave the view) [-].
    max_lateral_fraction: float = 0.5
    #: Allowable von Mises stress as a fraction of the riser's / the drill pipe's yield
    #: strength [-] (the drilling alarms' values).
    allowable_fraction: float = ALLOWABLE_FRACTION
    drillstring_allowable_fraction: float = DRILLSTRING_ALLOWABLE_FRACTION
    #: Explicit allowable von Mises stress of the riser / drillstring [Pa] (None: fraction).
    riser_allowable: float | None = None
    drillstring_allowable: float | None = None
    #: Most frames logged per second of wall time [Hz] (0: as fast as they come).
    rate_hz: float = 5.0
    #: Frames held for the logging thread; when full the oldest is dropped [-].
    queue_size: int = 8
    #: Log only the newest queued frame each cycle, dropping the stale ones (live use).
    latest_only: bool = True
    #: Accept a frame only when model time advanced this much since the last one [s].
    every_s: float = 0.0
    #: Contact-point radius per newton of contact force, in display metres [m/N].
    contact_radius_per_newton: float = 5e-4
    #: Largest contact-point radius as a fraction of the water depth [-].
    contact_radius_max_fraction: float = 0.01
    #: Current arrow length per m/s as a fraction of the water depth [1/(m/s)].
    current_arrow_fraction: float = 0.1
    #: Contact forces below this are not drawn [N].
    contact_threshold: float = 1.0
    #: How often a missing viewer (connect sink) is looked for again [s].
    probe_interval_s: float = 2.0
    #: Running-mean window of the flex-joint angles [s].
    mean_window_s: float = MEAN_WINDOW_S
    #: Flex-joint limit lines [deg] (API RP 16Q drilling: 2 mean / 4 max).
    flex_joint_mean_limit_deg: float = FLEX_JOINT_MEAN_LIMIT_DEG
    flex_joint_max_limit_deg: float = FLEX_JOINT_MAX_LIMIT_DEG

    def __post_init__(self) -> None:
        for name in ("lateral_exaggeration", "max_lateral_fraction", "allowable_fraction",
                     "drillstring_allowable_fraction",
                     "contact_radius_per_newton",
                     "contact_radius_max_fraction", "current_arrow_fraction",
                     "probe_interval_s", "mean_window_s", "flex_joint_mean_limit_deg",
                     "flex_joint_max_limit_deg"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive finite number, got {v!r}")
        for name in ("rate_hz", "every_s", "contact_threshold"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
        for name in ("riser_allowable", "drillstring_allowable"):
            v = getattr(self, name)
            if v is not None and not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive stress [Pa] or None, got {v!r}")
        if int(self.queue_size) < 1:
            raise ValueError(f"queue_size must be >= 1, got {self.queue_size!r}")

    @classmethod
    def for_spec(cls, spec: SinkSpec, **changes: Any) -> RerunSettings:
        """Defaults for a sink kind: files keep every accepted frame, viewers the newest."""
        base = cls(rate_hz=0.0, queue_size=1024, latest_only=False) if spec.kind == "file" \
            else cls()
        return replace(base, **changes)
