"""Rerun visualisation of the twin: a non-blocking sink fed with engine snapshots.

    sink = RerunSink("out/run.rrd", case)          # or "serve", "serve:9877",
    sink.submit(twin.snapshot(), FrameExtras(rtf=3.2, alarms=[(1, "lower flex joint 3.1 deg")]))
    sink.close(timeout_s=5.0)                       # bounded, also with no viewer

``submit`` only enqueues: a bounded queue (oldest frames dropped when full) is drained by the
sink's own thread at its own rate, so visualisation never slows the physics. What is logged
(entity paths in :mod:`drillriser_ros.io.rerun_blueprint`):

* 3D, frame ``well`` (x east, y north, z up from the mudline, metres): riser and drillstring
  centre lines with the lateral position multiplied by ``lateral_exaggeration`` (default 10,
  as in the paper's figures) and the height at true scale, each element coloured by von Mises
  utilisation (see :func:`utilisation_colors`); the true-scale lines under
  ``well/true_scale``; contact points (radius proportional to the contact force); the vessel
  and the BOP as boxes; current arrows; the wave direction; sea-surface and mudline squares.
* Depth profiles of deflection, bending moment and von Mises stress (2D views, depth down).
* Time series: flex-joint angles with their running mean and the API RP 16Q drilling limits,
  maximum utilisation, top tensions, maximum contact force, real-time factor.
* Alarms and input problems as text log entries with levels.

``rerun`` is imported lazily (:func:`require_rerun`) so the package works without it.
"""

from __future__ import annotations

import logging
import math
import os
import socket
import threading
import time
from collections import deque
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any
from urllib.parse import urlparse

import numpy as np
from numpy.typing import NDArray

from . import rerun_blueprint as paths

if TYPE_CHECKING:  # pragma: no cover - typing only
    import rerun as rr

    from ..model.analysis import SimulationResult
    from ..model.config import Case
    from ..model.postpro import Snapshot
    from ..model.twin import Twin

logger = logging.getLogger(__name__)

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
#: Allowable von Mises stress as a fraction of yield [-]: API RP 16Q (1993) extreme /
#: connected non-drilling value 0.67 (unconfirmed; 0.4 while drilling).
ALLOWABLE_FRACTION = 0.67
#: Window of the running mean flex-joint angle [s] (several wave periods).
MEAN_WINDOW_S = 60.0

# ---------------------------------------------------------------- display geometry
#: Width of a depth-profile panel as a fraction of the water depth (2D views keep a 1:1
#: aspect ratio, so the value axis is scaled to this width) [-].
PROFILE_WIDTH_FRACTION = 0.5
#: Number of current arrows over the water column [-].
CURRENT_ARROWS = 12
#: Half-width of the sea-surface / mudline squares as a fraction of the water depth [-].
REFERENCE_HALF_WIDTH_FRACTION = 0.35
#: Position (east, north) of the current-arrow mast as a fraction of the water depth [-].
CURRENT_MAST_FRACTION = (-0.3, 0.0)

#: Utilisation colour scale: (utilisation [-], RGB). Blue (low) - green - yellow - orange -
#: red at the limit (u = 1); anything above the limit stays red.
UTILISATION_STOPS: tuple[tuple[float, tuple[int, int, int]], ...] = (
    (0.0, (49, 130, 189)),
    (0.4, (116, 196, 118)),
    (0.7, (254, 217, 118)),
    (0.85, (253, 141, 60)),
    (1.0, (215, 25, 28)),
)
RISER_COLOR = (215, 215, 215)
DRILLSTRING_COLOR = (80, 200, 220)
LIMIT_COLOR = (215, 25, 28)
MEAN_LIMIT_COLOR = (253, 141, 60)
CONTACT_COLOR = (230, 60, 230)
CURRENT_COLOR = (90, 160, 255)
WAVE_COLOR = (255, 255, 255)
SEA_COLOR = (40, 120, 220)
MUDLINE_COLOR = (150, 110, 60)
AXES_COLOR = (110, 110, 110)


class RerunUnavailable(RuntimeError):
    """rerun-sdk is missing, or the requested sink cannot work here (e.g. no display)."""


def require_rerun() -> Any:
    """Import and return ``rerun``, or raise :class:`RerunUnavailable` with the fix."""
    try:
        import rerun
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
    #: Allowable von Mises stress as a fraction of the pipe's yield strength [-].
    allowable_fraction: float = ALLOWABLE_FRACTION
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


#: An alarm or input problem: (level, text); level is a diagnostic level 0..3
#: (OK/WARN/ERROR/STALE) or a Rerun level name ("INFO", "WARN", "ERROR", ...).
Message = tuple[int | str, str]


@dataclass(frozen=True)
class FrameExtras:
    """What a snapshot does not carry: live inputs, performance and messages."""

    #: Real-time factor (model seconds per wall second) [-]; None: estimated by the sink.
    rtf: float | None = None
    #: New alarms (transitions), logged to ``log/alarms``.
    alarms: tuple[Message, ...] = ()
    #: Input problems (rejected or clipped inputs), logged to ``log/inputs``.
    notes: tuple[Message, ...] = ()
    #: Current velocity (east, north) at the snapshot's node heights [m/s] [n, 2];
    #: None: the case's current law.
    current: NDArray | None = None
    #: Wave (height [m], period [s], direction of travel [deg]); None: the case's wave.
    wave: tuple[float, float, float] | None = None

    @classmethod
    def coerce(cls, extras: FrameExtras | Mapping[str, Any] | None) -> FrameExtras:
        """Accept a FrameExtras, a mapping of its fields, or None."""
        if extras is None:
            return cls()
        if isinstance(extras, FrameExtras):
            return extras
        known = {"rtf", "alarms", "notes", "current", "wave"}
        unknown = set(extras) - known
        if unknown:
            raise ValueError(f"unknown frame extras {sorted(unknown)}; known: {sorted(known)}")
        d = dict(extras)
        for k in ("alarms", "notes"):
            if k in d:
                d[k] = tuple((lvl, str(txt)) for lvl, txt in d[k])
        return cls(**d)


def extras_from_twin(twin: Twin, rtf: float | None = None,
                     alarms: Iterable[Message] = (), notes: Iterable[Message] = ()
                     ) -> FrameExtras:
    """FrameExtras with the twin's live current profile and wave (copies, cheap)."""
    inp = twin.inputs
    return FrameExtras(rtf=rtf, alarms=tuple(alarms), notes=tuple(notes),
                       current=np.array(twin.sea.current, float, copy=True),
                       wave=(float(inp.wave_height), float(inp.wave_period),
                             float(inp.wave_direction)))


# ---------------------------------------------------------------- pure helpers
def utilisation(von_mises: NDArray, allowable: float) -> NDArray:
    """Von Mises utilisation = von_mises [Pa] / allowable [Pa] [-]."""
    return np.asarray(von_mises, float) / float(allowable)


def utilisation_colors(u: NDArray) -> NDArray:
    """RGB colours [n, 3] uint8 of utilisations ``u`` [-] on :data:`UTILISATION_STOPS`."""
    u = np.clip(np.nan_to_num(np.asarray(u, float), nan=0.0), 0.0, 1.0)
    xs = np.array([s[0] for s in UTILISATION_STOPS])
    rgb = np.array([s[1] for s in UTILISATION_STOPS], float)
    out = np.stack([np.interp(u, xs, rgb[:, k]) for k in range(3)], axis=-1)
    return np.round(out).astype(np.uint8)


def nice_ceil(x: float) -> float:
    """Smallest of 1, 2, 2.5, 5 times a power of ten that is >= x (x > 0), else 1."""
    if not (math.isfinite(x) and x > 0):
        return 1.0
    p = 10.0 ** math.floor(math.log10(x))
    for m in (1.0, 2.0, 2.5, 5.0, 10.0):
        if m * p >= x * (1 - 1e-12):
            return m * p
    return 10.0 * p  # pragma: no cover


def segments(points: NDArray) -> NDArray:
    """Consecutive point pairs [n-1, 2, d] of a polyline [n, d] (one strip per element)."""
    p = np.asarray(points, float)
    return np.stack([p[:-1], p[1:]], axis=1)


def text_level(level: int | str) -> str:
    """A Rerun text-log level name for a diagnostic level 0..3 or a level name."""
    if isinstance(level, str):
        name = level.strip().upper()
        name = {"WARNING": "WARN", "FATAL": "CRITICAL", "OK": "INFO", "STALE": "WARN"}.get(
            name, name)
        return name if name in ("TRACE", "DEBUG", "INFO", "WARN", "ERROR", "CRITICAL") \
            else "INFO"
    return {0: "INFO", 1: "WARN", 2: "ERROR", 3: "WARN"}.get(int(level), "ERROR")


# ---------------------------------------------------------------- what one frame logs
@dataclass
class _ProfileScale:
    """Full-scale value of a depth-profile panel; only grows, to a nice number."""

    full: float = 0.0
    drawn: float = -1.0


@dataclass
class _Queued:
    snapshot: Snapshot
    extras: FrameExtras
    rtf: float | None


class FrameLogger:
    """Logs snapshots of one case to a RecordingStream (no threads; see :class:`RerunSink`).

    Display coordinates of the 3D view: ``(E x, E y, z)`` with E = ``lateral_exaggeration``,
    x, y the lateral position [m] and z the height above the mudline [m] (true scale).
    Depth-profile panels are ``profile_width`` = 0.5 L wide; the value axis of each is scaled
    so its full-scale value (a nice number that only grows) spans that width.
    """

    def __init__(self, rec: rr.RecordingStream, case: Case, settings: RerunSettings) -> None:
        self.rr = require_rerun()
        self.rec = rec
        self.case = case
        self.settings = settings
        self.L = float(case.water_depth)
        #: Lateral exaggeration in use [-]; fixed by the first frame (see :meth:`prepare`).
        self.E = float(settings.lateral_exaggeration)
        self.prepared = False
        self._eye: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None
        f = settings.allowable_fraction
        self.riser_allowable = settings.riser_allowable or f * case.riser.yield_strength
        self.drillstring_allowable = settings.drillstring_allowable or \
            f * case.drillstring.yield_strength
        self.profile_width = PROFILE_WIDTH_FRACTION * self.L
        self.scales = {name: _ProfileScale() for name in paths.PROFILE_TITLES}
        self._joints: deque[tuple[float, float, float]] = deque()
        self._case_current: tuple[int, NDArray] | None = None
        self.frames = 0

    # ------------------------------------------------------------ static content
    def blueprint(self) -> Any:
        """The default layout for this case (exaggeration and camera set by :meth:`prepare`)."""
        return paths.default_blueprint(self.L, self.E, self.profile_width, self._eye)

    def prepare(self, snap: Snapshot) -> None:
        """Fix the lateral exaggeration and the 3D camera from the first snapshot."""
        L, s = self.L, self.settings
        pipes = [snap.riser] + ([snap.drillstring] if snap.drillstring is not None else [])
        d = max(float(np.max(p.deflection)) for p in pipes)
        want = float(s.lateral_exaggeration)
        choices = [want] + [c for c in (5.0, 2.0, 1.0) if c < want]
        self.E = next((c for c in choices if c * d <= s.max_lateral_fraction * L), choices[-1])
        pts = np.vstack([self.display(p.position, snap.z) for p in pipes])
        h = REFERENCE_HALF_WIDTH_FRACTION * L
        mast = np.array(CURRENT_MAST_FRACTION) * L
        lo = np.minimum(pts[:, :2].min(axis=0), np.minimum(mast, -h))
        hi = np.maximum(pts[:, :2].max(axis=0), h)
        cx, cy = (lo + hi) / 2
        extent = max(L, float(np.max(hi - lo)))
        target = (float(cx), float(cy), 0.5 * L)
        view = np.array([0.55, -1.0, 0.3])
        pos = np.array(target) + 1.5 * extent * view / np.linalg.norm(view)
        self._eye = (tuple(float(v) for v in pos), target)  # type: ignore[assignment]
        self.prepared = True

    def log_static(self) -> None:
        """Frame, references, BOP and series styles (logged once per connection)."""
        rr, rec, L = self.rr, self.rec, self.L
        rec.log(paths.WELL, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        h = REFERENCE_HALF_WIDTH_FRACTION * L
        square = np.array([[-h, -h], [h, -h], [h, h], [-h, h], [-h, -h]])
        for path, z, color, label in ((paths.SEA_SURFACE, L, SEA_COLOR, None),
                                      (paths.MUDLINE, 0.0, MUDLINE_COLOR, ["mudline"])):
            rec.log(path, rr.LineStrips3D([np.c_[square, np.full(5, z)]], colors=[color],
                                          radii=rr.Radius.ui_points(1.0), labels=label),
                    static=True)
        b = 0.008 * L
        rec.log(paths.BOP, rr.Boxes3D(centers=[(0.0, 0.0, b)], half_sizes=[(b, b, b)],
                                      colors=[(200, 170, 40)], labels=["BOP"],
                                      fill_mode="solid"), static=True)
        s = self.settings
        styles = {
            f"{paths.FLEX_JOINT}/upper": ("upper", (31, 119, 180), 2.0),
            f"{paths.FLEX_JOINT}/lower": ("lower", (255, 127, 14), 2.0),
            f"{paths.FLEX_JOINT}/upper_mean": (f"upper {s.mean_window_s:g} s mean",
                                               (120, 170, 220), 1.0),
            f"{paths.FLEX_JOINT}/lower_mean": (f"lower {s.mean_window_s:g} s mean",
                                               (255, 190, 120), 1.0),
            f"{paths.FLEX_JOINT}/mean_limit": (
                f"mean limit {s.flex_joint_mean_limit_deg:g} deg (API RP 16Q)",
                MEAN_LIMIT_COLOR, 1.5),
            f"{paths.FLEX_JOINT}/max_limit": (
                f"max limit {s.flex_joint_max_limit_deg:g} deg (API RP 16Q)",
                LIMIT_COLOR, 1.5),
            f"{paths.UTILISATION}/riser": ("riser", RISER_COLOR, 2.0),
            f"{paths.UTILISATION}/drillstring": ("drillstring", DRILLSTRING_COLOR, 2.0),
            f"{paths.UTILISATION}/limit": ("allowable", LIMIT_COLOR, 1.5),
            f"{paths.TENSION}/riser": ("riser top", RISER_COLOR, 2.0),
            f"{paths.TENSION}/drillstring": ("drillstring top", DRILLSTRING_COLOR, 2.0),
            f"{paths.CONTACT_MAX}/drillstring_riser": ("max nodal contact force",
                                                       CONTACT_COLOR, 2.0),
            f"{paths.PERFORMANCE}/rtf": ("model s per wall s", (180, 180, 180), 2.0),
        }
        for path, (name, color, width) in styles.items():
            rec.log(path, rr.SeriesLines(names=name, colors=[color], widths=width),
                    static=True)
        self._log_vm_limits()
        for sc in self.scales.values():
            sc.drawn = -1.0  # redraw the axes on this connection

    # ------------------------------------------------------------ one frame
    def display(self, position: NDArray, z: NDArray) -> NDArray:
        """3D display points [n, 3] of lateral positions [n, 2] m at heights z [m]."""
        return np.c_[self.E * np.asarray(position, float), np.asarray(z, float)]

    def log_frame(self, snap: Snapshot, extras: FrameExtras | None = None,
                  rtf: float | None = None) -> None:
        """Log one snapshot at its model time on the ``sim_time`` timeline."""
        rr, rec = self.rr, self.rec
        extras = extras or FrameExtras()
        if not self.prepared:
            self.prepare(snap)
            rec.send_blueprint(self.blueprint(), make_active=True, make_default=True)
            if self.E != self.settings.lateral_exaggeration:
                rec.set_time(paths.TIMELINE, duration=float(snap.t))
                rec.log(paths.SINK_LOG, rr.TextLog(
                    f"lateral exaggeration x{self.E:g} instead of "
                    f"x{self.settings.lateral_exaggeration:g}: the deflection "
                    f"({max(np.max(snap.riser.deflection), 0.0):.1f} m) would leave the view",
                    level="INFO"))
        rec.set_time(paths.TIMELINE, duration=float(snap.t))
        z = np.asarray(snap.z, float)
        radius = {"riser": rr.Radius.ui_points(4.0), "drillstring": rr.Radius.ui_points(2.0)}
        pipes = [("riser", snap.riser, self.riser_allowable, paths.RISER, paths.TRUE_RISER,
                  RISER_COLOR)]
        if snap.drillstring is not None:
            pipes.append(("drillstring", snap.drillstring, self.drillstring_allowable,
                          paths.DRILLSTRING, paths.TRUE_DRILLSTRING, DRILLSTRING_COLOR))
        umax: dict[str, float] = {}
        for name, pipe, allow, path, true_path, color in pipes:
            u = utilisation(pipe.von_mises, allow)
            umax[name] = float(np.max(u))
            seg_u = np.maximum(u[:-1], u[1:])
            rec.log(path, rr.LineStrips3D(segments(self.display(pipe.position, z)),
                                          colors=utilisation_colors(seg_u),
                                          radii=radius[name]))
            rec.log(true_path, rr.LineStrips3D([np.c_[pipe.position, z]], colors=[color],
                                               radii=radius[name], labels=[name]))
        self._log_contacts(snap, z)
        self._log_vessel_and_sea(snap, z, extras)
        self._log_profiles(snap, z)
        self._log_series(snap, umax, rtf if extras.rtf is None else extras.rtf)
        self.frames += 1

    def log_messages(self, t: float, path: str, messages: Iterable[Message]) -> None:
        """Text-log entries at model time t [s]."""
        rec = self.rec
        for level, text in messages:
            rec.set_time(paths.TIMELINE, duration=float(t))
            rec.log(path, self.rr.TextLog(str(text), level=text_level(level)))

    # ------------------------------------------------------------ parts of a frame
    def _log_contacts(self, snap: Snapshot, z: NDArray) -> None:
        rr, s = self.rr, self.settings
        cf = np.asarray(snap.contact_force, float)
        where = cf > s.contact_threshold
        pos = snap.drillstring.position if snap.drillstring is not None else snap.riser.position
        pts = self.display(pos[where], z[where])
        radii = np.minimum(s.contact_radius_per_newton * cf[where],
                           s.contact_radius_max_fraction * self.L)
        self.rec.log(paths.CONTACT, rr.Points3D(pts.reshape(-1, 3), radii=radii,
                                                colors=[CONTACT_COLOR]))

    def _current(self, snap: Snapshot, z: NDArray, extras: FrameExtras) -> NDArray:
        if extras.current is not None:
            cur = np.asarray(extras.current, float)
            if cur.shape == (z.size, 2):
                return cur
        if self._case_current is None or self._case_current[0] != z.size:
            from ..model.environment import SeaField

            self._case_current = (z.size, np.array(SeaField(self.case, z).current, float))
        return self._case_current[1]

    def _log_vessel_and_sea(self, snap: Snapshot, z: NDArray, extras: FrameExtras) -> None:
        rr, rec, L = self.rr, self.rec, self.L
        top = self.display(snap.riser.position[-1:], z[-1:])[0]
        rec.log(paths.VESSEL, rr.Boxes3D(
            centers=[(top[0], top[1], L + 0.006 * L)], half_sizes=[(0.05 * L, 0.018 * L,
                                                                     0.006 * L)],
            colors=[(170, 170, 170)], fill_mode="solid",
            labels=[f"vessel offset {np.hypot(*snap.vessel_offset):.1f} m"]))
        cur = self._current(snap, z, extras)
        idx = np.unique(np.linspace(0, z.size - 1, CURRENT_ARROWS).round().astype(int))
        mast = np.array(CURRENT_MAST_FRACTION) * L
        k = self.settings.current_arrow_fraction * L
        origins = np.c_[np.tile(mast, (idx.size, 1)), z[idx]]
        vectors = np.c_[k * cur[idx], np.zeros(idx.size)]
        speed = np.hypot(cur[idx, 0], cur[idx, 1])
        labels = [""] * idx.size
        labels[-1] = f"current {speed[-1]:.2f} m/s"
        rec.log(paths.CURRENT, rr.Arrows3D(origins=origins, vectors=vectors,
                                           colors=[CURRENT_COLOR], labels=labels,
                                           radii=rr.Radius.ui_points(1.5)))
        wv = self.case.environment.wave
        h, period, direction = extras.wave or (wv.height, wv.period, wv.direction)
        d = math.radians(direction)
        length = 0.15 * L
        corner = 0.7 * REFERENCE_HALF_WIDTH_FRACTION * L  # on the sea surface, off the riser
        rec.log(paths.WAVE, rr.Arrows3D(
            origins=[(-corner - 0.5 * length * math.cos(d), corner - 0.5 * length * math.sin(d),
                      L)],
            vectors=[(length * math.cos(d), length * math.sin(d), 0.0)],
            colors=[WAVE_COLOR], radii=rr.Radius.ui_points(2.0),
            labels=[f"wave {h:.1f} m / {period:.1f} s"]))

    def _profile_values(self, snap: Snapshot) -> dict[str, list[tuple[str, NDArray]]]:
        pipes = [("riser", snap.riser)]
        if snap.drillstring is not None:
            pipes.append(("drillstring", snap.drillstring))
        return {
            "deflection": [(n, p.deflection) for n, p in pipes],
            "moment": [(n, p.moment_magnitude / 1e3) for n, p in pipes],
            "von_mises": [(n, p.von_mises / 1e6) for n, p in pipes],
        }

    def _log_profiles(self, snap: Snapshot, z: NDArray) -> None:
        rr, rec, L, W = self.rr, self.rec, self.L, self.profile_width
        depth = L - z
        allow = {"riser": self.riser_allowable, "drillstring": self.drillstring_allowable}
        for name, series in self._profile_values(snap).items():
            sc = self.scales[name]
            peak = max(float(np.max(v)) for _, v in series)
            if name == "von_mises":
                peak = max(peak, max(allow.values()) / 1e6)
            sc.full = max(sc.full, nice_ceil(1.05 * peak))
            if sc.full != sc.drawn:
                self._log_axes(name, sc.full)
                sc.drawn = sc.full
            for pipe, v in series:
                pts = np.c_[np.asarray(v, float) / sc.full * W, depth]
                r = rr.Radius.ui_points(2.5 if pipe == "riser" else 1.5)
                if name == "von_mises":
                    u = np.asarray(v, float) * 1e6 / allow[pipe]
                    colors = utilisation_colors(np.maximum(u[:-1], u[1:]))
                    rec.log(paths.profile_path(name, pipe),
                            rr.LineStrips2D(segments(pts), colors=colors, radii=r))
                else:
                    color = RISER_COLOR if pipe == "riser" else DRILLSTRING_COLOR
                    rec.log(paths.profile_path(name, pipe),
                            rr.LineStrips2D([pts], colors=[color], radii=r))
        if self.scales["von_mises"].drawn > 0:
            self._log_vm_limits()

    def _log_vm_limits(self) -> None:
        full = self.scales["von_mises"].full
        if full <= 0:
            return
        rr, L, W = self.rr, self.L, self.profile_width
        strips, pos, labels = [], [], []
        for i, (pipe, allow) in enumerate((("riser", self.riser_allowable),
                                           ("drillstring", self.drillstring_allowable))):
            x = allow / 1e6 / full * W
            strips.append([(x, 0.0), (x, L)])
            pos.append((x + 0.3 * W, (0.3 + 0.07 * i) * L))
            labels.append(f"{pipe} allowable {allow / 1e6:.0f} MPa")
        colors = [LIMIT_COLOR, (150, 20, 20)]
        self.rec.log(paths.profile_path("von_mises", "allowable"),
                     rr.LineStrips2D(strips, colors=colors, radii=rr.Radius.ui_points(1.0)))
        self.rec.log(paths.profile_path("von_mises", "allowable_labels"),
                     rr.Points2D(pos, labels=labels, show_labels=True, colors=colors,
                                 radii=rr.Radius.ui_points(2.0)))

    def _log_axes(self, name: str, full: float) -> None:
        rr, rec, L, W = self.rr, self.rec, self.L, self.profile_width
        title, unit = paths.PROFILE_TITLES[name]
        frame = [[(0, 0), (W, 0), (W, L), (0, L), (0, 0)]]
        dstep = nice_ceil(L / 5)
        depths = np.arange(dstep, L, dstep)
        grid = [[(0, d), (W, d)] for d in depths] + [[(x, 0), (x, L)] for x in (W / 2,)]
        rec.log(paths.profile_path(name, "axes"),
                rr.LineStrips2D(frame + grid, colors=[AXES_COLOR],
                                radii=rr.Radius.ui_points(0.5), draw_order=-1.0))
        pos = [(-0.02 * W, 0.0)] + [(-0.02 * W, d) for d in depths] + [(-0.02 * W, L)]
        lab = ["0 m"] + [f"{d:g} m" for d in depths] + [f"{L:g} m"]
        for frac in (0.0, 0.5, 1.0):
            pos.append((frac * W, -0.02 * L))
            lab.append(f"{frac * full:g}")
        pos.append((0.5 * W, -0.065 * L))
        lab.append(f"{title} [{unit}]")
        rec.log(paths.profile_path(name, "ticks"),
                rr.Points2D(pos, labels=lab, show_labels=True, colors=[AXES_COLOR],
                            radii=rr.Radius.ui_points(1.0)))
        if name == "von_mises":
            legend = [("colour: utilisation", (200, 200, 200))]
        else:
            legend = [("riser", RISER_COLOR), ("drillstring", DRILLSTRING_COLOR)]
        rec.log(paths.profile_path(name, "legend"),
                rr.Points2D([((0.15 + 0.55 * i) * W, 1.09 * L) for i in range(len(legend))],
                            labels=[t for t, _ in legend], colors=[c for _, c in legend],
                            show_labels=True, radii=rr.Radius.ui_points(3.0)))

    def _log_series(self, snap: Snapshot, umax: Mapping[str, float],
                    rtf: float | None) -> None:
        rr, rec, s = self.rr, self.rec, self.settings
        up = math.degrees(snap.upper_joint_angle)
        lo = math.degrees(snap.lower_joint_angle)
        self._joints.append((float(snap.t), up, lo))
        while self._joints and self._joints[0][0] < snap.t - s.mean_window_s:
            self._joints.popleft()
        arr = np.array(self._joints)
        values = {
            f"{paths.FLEX_JOINT}/upper": up,
            f"{paths.FLEX_JOINT}/lower": lo,
            f"{paths.FLEX_JOINT}/upper_mean": float(arr[:, 1].mean()),
            f"{paths.FLEX_JOINT}/lower_mean": float(arr[:, 2].mean()),
            f"{paths.FLEX_JOINT}/mean_limit": s.flex_joint_mean_limit_deg,
            f"{paths.FLEX_JOINT}/max_limit": s.flex_joint_max_limit_deg,
            f"{paths.UTILISATION}/riser": umax["riser"],
            f"{paths.UTILISATION}/limit": 1.0,
            f"{paths.TENSION}/riser": float(snap.riser.effective_tension[-1]) / 1e3,
            f"{paths.CONTACT_MAX}/drillstring_riser":
                float(np.max(snap.contact_force, initial=0.0)) / 1e3,
        }
        if snap.drillstring is not None:
            values[f"{paths.UTILISATION}/drillstring"] = umax["drillstring"]
            values[f"{paths.TENSION}/drillstring"] = \
                float(snap.drillstring.effective_tension[-1]) / 1e3
        if rtf is not None and math.isfinite(rtf):
            values[f"{paths.PERFORMANCE}/rtf"] = float(rtf)
        for path, v in values.items():
            rec.log(path, rr.Scalars(v))


# ---------------------------------------------------------------- the threaded sink
def _free_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def _port_free(host: str, port: int) -> bool:
    """True when a TCP server could listen on host:port (nothing listens there now)."""
    with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((host, port))
        except OSError:
            return False
    return True


def _probe(url: str, timeout_s: float = 0.5) -> bool:
    """True when something accepts TCP connections at the host:port of ``url``."""
    u = urlparse(url)
    host = u.hostname or "127.0.0.1"
    port = u.port or 9876
    try:
        with socket.create_connection((host, port), timeout=timeout_s):
            return True
    except OSError:
        return False


@dataclass
class SinkStats:
    """Counters of a :class:`RerunSink` (frames)."""

    submitted: int = 0
    logged: int = 0
    #: Dropped because the queue was full (oldest first).
    dropped_full: int = 0
    #: Skipped because a newer frame was waiting (latest_only).
    dropped_stale: int = 0
    #: Dropped while no viewer was reachable (connect sinks).
    dropped_no_viewer: int = 0
    #: Exceptions raised while logging.
    errors: int = 0
    messages: int = field(default=0)


class RerunSink:
    """Streams snapshots of a twin to Rerun without ever blocking the caller.

    Parameters
    ----------
    spec
        Where to: a :class:`SinkSpec` or a string for :meth:`SinkSpec.parse`
        (``FILE.rrd``, ``serve[:[HOST:]PORT]``, ``rerun+http://HOST:PORT/proxy``, ``spawn``).
    case
        The case being run (water depth, yield strengths for the allowable stress, the
        default current and wave).
    settings
        Drawing and rate settings; default :meth:`RerunSettings.for_spec`.
    recording_id
        Rerun recording id (default: a fresh one).

    Raises
    ------
    RerunUnavailable
        rerun-sdk missing, or ``spawn`` without a display.
    """

    def __init__(self, spec: SinkSpec | str | os.PathLike[str], case: Case,
                 settings: RerunSettings | None = None, recording_id: str | None = None
                 ) -> None:
        rr = require_rerun()
        self.spec = SinkSpec.parse(spec)
        self.settings = settings or RerunSettings.for_spec(self.spec)
        self.case = case
        self.stats = SinkStats()
        self.rec = rr.RecordingStream(APP_ID, recording_id=recording_id)
        self.frame_logger = FrameLogger(self.rec, case, self.settings)
        self.uri: str | None = None
        self._connected = False
        self._warned: set[str] = set()
        self._queue: deque[_Queued] = deque(maxlen=int(self.settings.queue_size))
        self._messages: deque[tuple[float, str, Message]] = deque(maxlen=1000)
        self._last_msgs: dict[str, set[Message]] = {paths.ALARMS: set(), paths.INPUTS: set()}
        self._cond = threading.Condition()
        self._stop = threading.Event()
        self._closed = False
        self._last_t: float | None = None
        self._rtf_window: deque[tuple[float, float]] = deque(maxlen=20)
        self._open()
        self._thread = threading.Thread(target=self._run, name="rerun-sink", daemon=True)
        self._thread.start()

    # ------------------------------------------------------------ opening the sink
    def _open(self) -> None:
        rr, spec = require_rerun(), self.spec
        # the layout depends on the first frame (exaggeration, camera): FrameLogger sends it
        bp = None
        if spec.kind == "file":
            assert spec.path is not None
            spec.path.parent.mkdir(parents=True, exist_ok=True)
            self.rec.save(str(spec.path), default_blueprint=bp)
            self.uri = str(spec.path)
            self._on_connected()
        elif spec.kind == "serve":
            if not _port_free(spec.host, int(spec.port)):
                raise RerunUnavailable(
                    f"cannot serve Rerun on {spec.host}:{spec.port}: the port is in use "
                    "(another viewer or twin?); choose another with serve:HOST:PORT")
            server = rr.GrpcServerSink(bind_ip=spec.host, port=int(spec.port),
                                       server_memory_limit=spec.memory_limit)
            self.rec.set_sinks(server, default_blueprint=bp)
            self.uri = server.uri
            logger.info("Rerun: serving the twin at %s (memory limit %s); open it with "
                        "`rerun %s`", self.uri, spec.memory_limit, self.uri)
            self._on_connected()
        elif spec.kind == "spawn":
            if not _free_display():
                raise RerunUnavailable(
                    "cannot spawn a Rerun viewer: no display (DISPLAY / WAYLAND_DISPLAY unset). "
                    "Use a file (--rerun run.rrd, then `rerun run.rrd`) or serve "
                    "(serve:9876, then `rerun rerun+http://HOST:9876/proxy` elsewhere).")
            self.rec.spawn(port=int(spec.port), memory_limit=spec.memory_limit,
                           default_blueprint=bp)
            self._on_connected()
        # connect: done by the logging thread once a viewer answers (see _ensure_viewer)

    def _on_connected(self) -> None:
        self.frame_logger.log_static()
        self._connected = True

    def _ensure_viewer(self) -> bool:
        """Connect sinks: connect when the viewer's port answers; never buffer without one."""
        if self.spec.kind != "connect":
            return True
        now = time.monotonic()
        if now < getattr(self, "_next_probe", 0.0):
            return self._connected
        self._next_probe = now + self.settings.probe_interval_s
        url = self.spec.url
        assert url is not None
        up = _probe(url)
        if up and not self._connected:
            fl = self.frame_logger
            self.rec.connect_grpc(url, default_blueprint=fl.blueprint() if fl.prepared else None)
            self.uri = url
            self._on_connected()
            self._warned.discard("no-viewer")
            logger.info("Rerun: connected to the viewer at %s", url)
        elif not up and self._connected:
            # the viewer went away: drop the gRPC sink so nothing piles up in memory
            self.rec.set_sinks()
            self._connected = False
        if not up:
            self._warn_once("no-viewer",
                            "Rerun: no viewer listening at %s; frames are dropped until one "
                            "appears (checked every %g s)", url, self.settings.probe_interval_s)
        return self._connected

    def _warn_once(self, key: str, msg: str, *args: Any) -> None:
        if key not in self._warned:
            self._warned.add(key)
            logger.warning(msg, *args)

    # ------------------------------------------------------------ producer side
    def wants(self, t: float) -> bool:
        """Whether a frame at model time t [s] would be accepted (skip the snapshot if not)."""
        if self._closed:
            return False
        every = self.settings.every_s
        return self._last_t is None or every <= 0 or t >= self._last_t + every - 1e-9 \
            or t < self._last_t

    def submit(self, snapshot: Snapshot, extras: FrameExtras | Mapping[str, Any] | None = None
               ) -> bool:
        """Enqueue a snapshot (never blocks); returns False when the frame was not accepted.

        Alarms and notes are never dropped with stale frames: they are queued apart and
        logged at the model time they were submitted, each only when it was not in the
        previous submission (pass the active list or the transitions, either works).
        """
        ex = FrameExtras.coerce(extras)
        t = float(snapshot.t)
        wall = time.monotonic()
        with self._cond:
            self._queue_messages(t, ex.alarms, ex.notes)
            if not self.wants(t):
                if self._messages:
                    self._cond.notify()
                return False
            rtf = ex.rtf
            if rtf is None:
                self._rtf_window.append((t, wall))
                (t0, w0), (t1, w1) = self._rtf_window[0], self._rtf_window[-1]
                rtf = (t1 - t0) / (w1 - w0) if w1 > w0 and t1 > t0 else None
            if len(self._queue) == self._queue.maxlen:
                self.stats.dropped_full += 1
            self._queue.append(_Queued(snapshot, ex, rtf))
            self._last_t = t
            self.stats.submitted += 1
            self._cond.notify()
        return True

    def _queue_messages(self, t: float, alarms: Sequence[Message], notes: Sequence[Message]
                        ) -> None:
        for path, msgs in ((paths.ALARMS, alarms), (paths.INPUTS, notes)):
            for m in msgs:
                if m not in self._last_msgs[path]:
                    self._messages.append((t, path, m))
            self._last_msgs[path] = set(msgs)

    def post_messages(self, t: float, alarms: Iterable[Message] = (),
                      notes: Iterable[Message] = ()) -> None:
        """Queue alarms / input problems at model time t [s] without a frame (never blocks).

        As with :meth:`submit`, a message equal to one in the previous call is not repeated.
        """
        if self._closed:
            return
        with self._cond:
            self._queue_messages(float(t), tuple(alarms), tuple(notes))
            self._cond.notify()

    def submit_twin(self, twin: Twin, rtf: float | None = None,
                    alarms: Iterable[Message] = (), notes: Iterable[Message] = ()) -> bool:
        """Snapshot ``twin`` (only when a frame is wanted) and submit it with its inputs."""
        alarms, notes = tuple(alarms), tuple(notes)
        if not self.wants(twin.time) and not alarms and not notes:
            return False
        return self.submit(twin.snapshot(), extras_from_twin(twin, rtf, alarms, notes))

    # ------------------------------------------------------------ consumer side
    def _take(self) -> tuple[_Queued | None, list[tuple[float, str, Message]], bool]:
        with self._cond:
            while not self._queue and not self._messages and not self._stop.is_set():
                self._cond.wait(timeout=self.settings.probe_interval_s)
                if self.spec.kind == "connect" and not self._connected:
                    break
            msgs = list(self._messages)
            self._messages.clear()
            item = None
            if self._queue:
                if self.settings.latest_only:
                    item = self._queue.pop()
                    self.stats.dropped_stale += len(self._queue)
                    self._queue.clear()
                else:
                    item = self._queue.popleft()
            stop = self._stop.is_set() and not self._queue
            return item, msgs, stop

    def _run(self) -> None:
        period = 1.0 / self.settings.rate_hz if self.settings.rate_hz > 0 else 0.0
        while True:
            item, msgs, stop = self._take()
            try:
                ok = self._ensure_viewer()
            except Exception as exc:  # noqa: BLE001 - visualisation must never be fatal
                ok = False
                self._warn_once("connect", "Rerun: cannot connect (%s: %s)",
                                type(exc).__name__, exc)
            if item is not None or msgs:
                if ok:
                    self._log(item, msgs)
                elif item is not None:
                    self.stats.dropped_no_viewer += 1
            if stop:
                break
            if period and item is not None:
                self._stop.wait(period)
        self._finish()

    def _log(self, item: _Queued | None, msgs: Sequence[tuple[float, str, Message]]) -> None:
        fl = self.frame_logger
        try:
            for t, path, m in msgs:
                fl.log_messages(t, path, [m])
                self.stats.messages += 1
            if item is not None:
                fl.log_frame(item.snapshot, item.extras, item.rtf)
                self.stats.logged += 1
        except Exception as exc:  # noqa: BLE001 - visualisation must never be fatal
            self.stats.errors += 1
            self._warn_once(f"log-{type(exc).__name__}", "Rerun: logging failed (%s: %s); "
                            "further errors of this kind are not reported",
                            type(exc).__name__, exc)

    def _finish(self) -> None:
        s = self.stats
        if s.dropped_full or s.dropped_no_viewer:
            logger.info("Rerun: %d frames logged, %d dropped (queue full), %d dropped (no "
                        "viewer), %d stale skipped", s.logged, s.dropped_full,
                        s.dropped_no_viewer, s.dropped_stale)
        if not self._connected:
            return
        try:
            self.rec.flush(timeout_sec=self._flush_timeout)
        except Exception as exc:  # noqa: BLE001
            self._warn_once("flush", "Rerun: flush incomplete at close (%s)", exc)
        try:
            self.rec.disconnect()
        except Exception as exc:  # noqa: BLE001  # pragma: no cover
            self._warn_once("disconnect", "Rerun: disconnect failed (%s)", exc)

    # ------------------------------------------------------------ closing
    _flush_timeout = 2.0

    def close(self, timeout_s: float = 5.0) -> bool:
        """Stop logging and release the sink, waiting at most ``timeout_s`` [s].

        File sinks first log what is queued. Returns True when everything finished in time;
        otherwise the logging thread (a daemon) is abandoned and a warning is logged.
        """
        if not self._closed:
            self._closed = True
            self._flush_timeout = max(0.1, 0.4 * float(timeout_s))
            with self._cond:
                self._stop.set()
                self._cond.notify_all()
        self._thread.join(timeout=max(0.0, float(timeout_s)))
        if self._thread.is_alive():
            self._warn_once("close", "Rerun: sink did not finish within %.1f s; abandoning "
                            "it (queued frames are lost)", timeout_s)
            return False
        return True

    @property
    def connected(self) -> bool:
        """Whether frames currently reach a file, server or viewer."""
        return self._connected

    def __enter__(self) -> RerunSink:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# ---------------------------------------------------------------- integration helpers
class SimulateHook:
    """Per-step hook of ``drillriser simulate --rerun FILE.rrd``: ``hook(done, total)``.

    Logs ``twin`` every ``every_s`` of model time (default: 8 frames per wave period)
    with its live current and wave; ``close()`` finishes the file.
    """

    def __init__(self, spec: SinkSpec | str | os.PathLike[str], twin: Twin,
                 every_s: float | None = None) -> None:
        case = twin.case
        if every_s is None:
            every_s = max(case.time.step, case.environment.wave.period / 8.0)
        parsed = SinkSpec.parse(spec)
        self.twin = twin
        self.sink = RerunSink(parsed, case, RerunSettings.for_spec(parsed, every_s=every_s))
        self._wall0 = time.perf_counter()
        self._t0 = twin.time

    def __call__(self, done: int, total: int) -> None:
        tw = self.twin
        if self.sink.wants(tw.time):
            wall = time.perf_counter() - self._wall0
            rtf = (tw.time - self._t0) / wall if wall > 0 else None
            self.sink.submit(tw.snapshot(), extras_from_twin(tw, rtf))

    def close(self, timeout_s: float = 60.0) -> bool:
        """Finish the file (waits for the queued frames, at most ``timeout_s`` [s])."""
        return self.sink.close(timeout_s)


class NodeRerunSink:
    """Adapter for the live node's output-sink protocol (``on_inputs``, ``on_outputs``,
    ``close``; see :class:`drillriser_ros.ros.node.Sink`).

    Every published ``JointState`` (one per publish tick) submits the node's latest
    snapshot (``node.snapshot``, already computed: nothing extra runs on the executor
    thread but an enqueue) with the twin's live current and wave and
    ``node.real_time_factor()``. Every ``DiagnosticArray`` becomes text-log entries, one per
    status whose level changed (``...: inputs`` statuses go to ``log/inputs``, the others to
    ``log/alarms``; a return to OK is logged as INFO). Messages are recognised by type name,
    so this module needs no rclpy.

        node.add_sink(NodeRerunSink(node, "serve:0.0.0.0:9876"))   # rig network
    """

    def __init__(self, node: Any, spec: SinkSpec | str | os.PathLike[str],
                 settings: RerunSettings | None = None, close_timeout_s: float = 3.0) -> None:
        self.node = node
        self.sink = RerunSink(spec, node.case, settings)
        self.close_timeout_s = float(close_timeout_s)
        self._levels: dict[str, int] = {}

    def on_inputs(self, topic: str, msg: Any, stamp_ns: int) -> None:
        """Inputs are drawn through their effect on the twin (current, wave, offset)."""

    def on_outputs(self, topic: str, msg: Any, stamp_ns: int) -> None:
        """Submit a frame per JointState, text-log entries per DiagnosticArray."""
        kind = type(msg).__name__
        node = self.node
        if kind == "JointState":
            twin = node.twin
            if not self.sink.wants(twin.time):
                return
            rtf_fn = getattr(node, "real_time_factor", None)
            rtf = float(rtf_fn()) if callable(rtf_fn) else None
            self.sink.submit(node.snapshot, extras_from_twin(twin, rtf))
        elif kind == "MarkerArray" and topic.endswith("watch_circle"):  # issue 12
            from .rerun_watch_circle import log_to_sink

            log_to_sink(self.sink, node.twin.time, msg)
        elif kind == "DiagnosticArray":
            alarms, notes = [], []
            for st in msg.status:
                level = st.level if isinstance(st.level, int) else int.from_bytes(
                    bytes(st.level), "little")
                name = str(st.name)
                if self._levels.get(name, 0) == level:
                    continue
                self._levels[name] = level
                text = f"{name}: {st.message}" if level else f"{name}: OK ({st.message})"
                (notes if name.endswith(": inputs") else alarms).append((level, text))
            if alarms or notes:
                self.sink.post_messages(node.twin.time, alarms, notes)

    def close(self) -> None:
        """Close the Rerun sink (bounded by ``close_timeout_s``)."""
        self.sink.close(self.close_timeout_s)


def write_rrd(result_or_snapshots: SimulationResult | Iterable[Snapshot], path: str | Path,
              case: Case | None = None, settings: RerunSettings | None = None) -> Path:
    """Write snapshots to an .rrd file synchronously (every snapshot, in order).

    Parameters
    ----------
    result_or_snapshots
        A :class:`~drillriser_ros.model.analysis.SimulationResult` (its ``kept`` snapshots,
        or its ``final`` one when none were kept) or an iterable of snapshots.
    path
        Output file (parents created).
    case
        The case; required with plain snapshots (a result carries its own).
    """
    rr = require_rerun()
    snaps: list[Snapshot]
    if hasattr(result_or_snapshots, "final") and hasattr(result_or_snapshots, "case"):
        res = result_or_snapshots
        case = case or res.case  # type: ignore[union-attr]
        kept = list(getattr(res, "kept", None) or [])
        snaps = kept or [res.final]  # type: ignore[union-attr]
    else:
        snaps = list(result_or_snapshots)  # type: ignore[arg-type]
    if case is None:
        raise ValueError("write_rrd needs the case when given plain snapshots")
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    spec = SinkSpec("file", path=out)
    rec = rr.RecordingStream(APP_ID)
    fl = FrameLogger(rec, case, settings or RerunSettings.for_spec(spec))
    rec.save(str(out))
    try:
        fl.log_static()
        for snap in snaps:
            fl.log_frame(snap)
        rec.flush(timeout_sec=30.0)
    finally:
        rec.disconnect()
    return out
