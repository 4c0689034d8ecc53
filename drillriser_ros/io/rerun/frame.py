"""What one frame of the twin draws in Rerun (:class:`FrameLogger`), and its inputs.

    sink = RerunSink("out/run.rrd", case)          # or "serve", "serve:9877",
    sink.submit(twin.snapshot(), FrameExtras(rtf=3.2, alarms=[(1, "lower flex joint 3.1 deg")]))
    sink.close(timeout_s=5.0)                       # bounded, also with no viewer

``submit`` only enqueues: a bounded queue (oldest frames dropped when full) is drained by the
sink's own thread at its own rate, so visualisation never slows the physics. What is logged
(entity paths in :mod:`drillriser_ros.io.rerun.blueprint`):

* 3D, frame ``well`` (x east, y north, z up from the mudline, metres): riser and drillstring
  centre lines with the lateral position multiplied by ``lateral_exaggeration`` (default 10,
  as in the paper's figures) and the height at true scale, each element coloured by von Mises
  utilisation (see :func:`utilisation_colors`); the true-scale lines under
  ``well/true_scale``; contact points (radius proportional to the contact force); the vessel
  and the BOP as boxes; current arrows; the wave direction; sea-surface and mudline squares.
* Depth profiles of deflection, bending moment and von Mises stress (2D views, depth down).
* Time series: flex-joint angles with their 60 s mean (drawn once 60 s have passed) and the
  API RP 16Q drilling limits, maximum utilisation, top tensions, the largest contact force per
  length with the contact alarm's limit, real-time factor.
* Alarms and input problems as text log entries with levels.

``rerun`` is imported lazily (:func:`require_rerun`) so the package works without it.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ...assessments.limits import CONTACT_FORCE_PER_LENGTH
from ...engine.environment import SeaField
from . import blueprint as paths
from .spec import RerunSettings, require_rerun

if TYPE_CHECKING:  # pragma: no cover - typing only
    import rerun as rr

    from ...case.schema import Case
    from ...engine.postpro import Snapshot
    from ...engine.twin import Twin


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
#: Flex-joint series: upper blue, lower green (neither the limits' orange nor red).
UPPER_JOINT_COLOR = (31, 119, 180)
UPPER_MEAN_COLOR = (140, 190, 235)
LOWER_JOINT_COLOR = (44, 160, 44)
LOWER_MEAN_COLOR = (160, 225, 140)
CONTACT_COLOR = (230, 60, 230)
CURRENT_COLOR = (90, 160, 255)
WAVE_COLOR = (20, 130, 160)
SEA_COLOR = (40, 120, 220)
MUDLINE_COLOR = (150, 110, 60)
AXES_COLOR = (110, 110, 110)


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
            settings.drillstring_allowable_fraction * case.drillstring.yield_strength
        self.contact_limit = CONTACT_FORCE_PER_LENGTH
        self.profile_width = PROFILE_WIDTH_FRACTION * self.L
        self.scales = {name: _ProfileScale() for name in paths.PROFILE_TITLES}
        self._joints: deque[tuple[float, float, float]] = deque()
        self._first_t: float | None = None
        self._trib: tuple[NDArray, NDArray] | None = None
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
            f"{paths.FLEX_JOINT}/upper": ("upper", UPPER_JOINT_COLOR, 2.0),
            f"{paths.FLEX_JOINT}/lower": ("lower", LOWER_JOINT_COLOR, 2.0),
            f"{paths.FLEX_JOINT}/upper_mean": (f"upper {s.mean_window_s:g} s mean",
                                               UPPER_MEAN_COLOR, 1.0),
            f"{paths.FLEX_JOINT}/lower_mean": (f"lower {s.mean_window_s:g} s mean",
                                               LOWER_MEAN_COLOR, 1.0),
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
            f"{paths.CONTACT_MAX}/drillstring_riser": ("max contact force per length",
                                                       CONTACT_COLOR, 2.0),
            f"{paths.CONTACT_MAX}/limit": ("limit (project default)", LIMIT_COLOR, 1.5),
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
            self._case_current = (z.size, np.array(SeaField(self.case, z).current, float))
        return self._case_current[1]

    def _log_vessel_and_sea(self, snap: Snapshot, z: NDArray, extras: FrameExtras) -> None:
        rr, rec, L = self.rr, self.rec, self.L
        top = self.display(snap.riser.position[-1:], z[-1:])[0]
        rec.log(paths.VESSEL, rr.Boxes3D(
            centers=[(top[0], top[1], L + 0.006 * L)], half_sizes=[(0.05 * L, 0.018 * L,
                                                                     0.006 * L)],
            colors=[(170, 170, 170)], fill_mode="solid",
            labels=[f"vessel {np.hypot(*snap.vessel_offset):.1f} m"]))
        cur = self._current(snap, z, extras)
        idx = np.unique(np.linspace(0, z.size - 1, CURRENT_ARROWS).round().astype(int))
        mast = np.array(CURRENT_MAST_FRACTION) * L
        k = self.settings.current_arrow_fraction * L
        origins = np.c_[np.tile(mast, (idx.size, 1)), z[idx]]
        vectors = np.c_[k * cur[idx], np.zeros(idx.size)]
        speed = np.hypot(cur[idx, 0], cur[idx, 1])
        labels = [""] * idx.size
        # on an arrow below the surface: the wave's label sits on the surface
        labels[-min(3, idx.size)] = f"current {speed[-1]:.2f} m/s at the surface"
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
            # inside the frame, one above the other (the lines may be close)
            pos.append((0.5 * W, (0.375 + 0.25 * i) * L))  # between the depth grid lines
            labels.append(f"{pipe} allowable {allow / 1e6:.0f} MPa")
        colors = [LIMIT_COLOR, (150, 20, 20)]
        self.rec.log(paths.profile_path("von_mises", "allowable"),
                     rr.LineStrips2D(strips, colors=colors, radii=rr.Radius.ui_points(1.0)))
        self.rec.log(paths.profile_path("von_mises", "allowable_labels"),
                     rr.Points2D(pos, labels=labels, show_labels=True, colors=colors,
                                 radii=rr.Radius.ui_points(2.0)))

    def _log_axes(self, name: str, full: float) -> None:
        rr, rec, L, W = self.rr, self.rec, self.L, self.profile_width
        frame = [[(0, 0), (W, 0), (W, L), (0, L), (0, 0)]]
        dstep = nice_ceil(L / 5)
        depths = np.arange(dstep, L, dstep)
        grid = [[(0, d), (W, d)] for d in depths] + [[(x, 0), (x, L)] for x in (W / 2,)]
        rec.log(paths.profile_path(name, "axes"),
                rr.LineStrips2D(frame + grid, colors=[AXES_COLOR],
                                radii=rr.Radius.ui_points(0.5), draw_order=-1.0))
        # depth ticks left of the frame, value ticks above it; the title and unit are the
        # view's name (a title here would sit on the tick labels)
        pos = [(-0.02 * W, d) for d in depths] + [(-0.02 * W, L)]
        lab = [f"{d:g} m" for d in depths] + [f"{L:g} m"]
        for frac in (0.0, 0.5, 1.0):
            pos.append((frac * W, -0.03 * L))
            lab.append(f"{frac * full:g}")
        rec.log(paths.profile_path(name, "ticks"),
                rr.Points2D(pos, labels=lab, show_labels=True, colors=[AXES_COLOR],
                            radii=rr.Radius.ui_points(1.0)))
        if name == "von_mises":
            legend = [("von Mises, colour: utilisation", (200, 200, 200))]
        else:
            legend = [("riser", RISER_COLOR), ("drillstring", DRILLSTRING_COLOR)]
        xs = [0.5] if len(legend) == 1 else [0.15 + 0.55 * i for i in range(len(legend))]
        rec.log(paths.profile_path(name, "legend"),
                rr.Points2D([(x * W, 1.09 * L) for x in xs],
                            labels=[t for t, _ in legend], colors=[c for _, c in legend],
                            show_labels=True, radii=rr.Radius.ui_points(3.0)))

    def _tributary(self, z: NDArray) -> NDArray:
        """Length per node [m] of the mesh at heights ``z`` (half of each neighbouring
        element, as the structure's), kept for the next frame on the same mesh."""
        if self._trib is None or self._trib[0] is not z:
            d = np.diff(np.asarray(z, float))
            self._trib = (z, np.r_[d[0] / 2, (d[:-1] + d[1:]) / 2, d[-1] / 2])
        return self._trib[1]

    def _log_series(self, snap: Snapshot, umax: Mapping[str, float],
                    rtf: float | None) -> None:
        rr, rec, s = self.rr, self.rec, self.settings
        up = math.degrees(snap.upper_joint_angle)
        lo = math.degrees(snap.lower_joint_angle)
        if self._first_t is None:
            self._first_t = float(snap.t)
        self._joints.append((float(snap.t), up, lo))
        while self._joints and self._joints[0][0] < snap.t - s.mean_window_s:
            self._joints.popleft()
        values = {
            f"{paths.FLEX_JOINT}/upper": up,
            f"{paths.FLEX_JOINT}/lower": lo,
        }
        # a "60 s mean" only once 60 s have been seen (before, it would be a shorter one)
        if snap.t - self._first_t >= s.mean_window_s - 1e-9:
            arr = np.array(self._joints)
            values[f"{paths.FLEX_JOINT}/upper_mean"] = float(arr[:, 1].mean())
            values[f"{paths.FLEX_JOINT}/lower_mean"] = float(arr[:, 2].mean())
        tributary = self._tributary(snap.z)
        values.update({
            f"{paths.FLEX_JOINT}/mean_limit": s.flex_joint_mean_limit_deg,
            f"{paths.FLEX_JOINT}/max_limit": s.flex_joint_max_limit_deg,
            f"{paths.UTILISATION}/riser": umax["riser"],
            f"{paths.UTILISATION}/limit": 1.0,
            f"{paths.TENSION}/riser": float(snap.riser.effective_tension[-1]) / 1e3,
            f"{paths.CONTACT_MAX}/drillstring_riser":
                float(np.max(snap.contact_force / tributary, initial=0.0)) / 1e3,
            f"{paths.CONTACT_MAX}/limit": self.contact_limit / 1e3,
        })
        if snap.drillstring is not None:
            values[f"{paths.UTILISATION}/drillstring"] = umax["drillstring"]
            values[f"{paths.TENSION}/drillstring"] = \
                float(snap.drillstring.effective_tension[-1]) / 1e3
        if rtf is not None and math.isfinite(rtf):
            values[f"{paths.PERFORMANCE}/rtf"] = float(rtf)
        for path, v in values.items():
            rec.log(path, rr.Scalars(v))
