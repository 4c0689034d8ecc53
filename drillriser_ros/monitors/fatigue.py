"""Live fatigue and VIV monitors for the node and for replay (no rclpy imports at module
level; messages are built lazily through :mod:`drillriser_ros.messages.conversions`).

* :class:`FatigueMonitor` counts the hot-spot stresses of the published snapshots block by
  block (:class:`~drillriser_ros.assessments.fatigue.DamageCounter`, bounded memory), keeps the
  damage rate over ``fatigue.rate_window``, persists the accumulated damage and the
  unclosed residue to a state file (:mod:`drillriser_ros.io.fatigue_state`) after every
  block and at close, and gives the ``fatigue`` status: OK with "damage rate not yet
  established" (no rate, no life) until the counted blocks cover the window, then WARN when
  the present damage rate means a life below ``fatigue.design_life`` x
  ``fatigue.safety_factor``; ERROR when the accumulated damage times the safety factor
  reaches 1.
* :class:`VivMonitor` screens the present current profile against the modes
  (:mod:`drillriser_ros.assessments.viv`) and gives the ``viv`` status: WARN naming the best-ranked
  likely excited mode and the current speed over its power-in region (and, instead of a damage
  rate, "outside the screening method" when an excited mode is).
* :mod:`drillriser_ros.ros.hooks` wires both into the live node and into replay, and
  publishes ``riser/fatigue`` (PointCloud2, see :data:`FATIGUE_FIELDS`).
"""

from __future__ import annotations

import math
import queue
import threading
from collections import deque
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..assessments.fatigue import DamageCounter, LevelTable, hot_spots, level_table
from ..assessments.limits import ERROR, OK, WARN
from ..assessments.viv import VivScreening, frequency_needed, screen, screening_modes
from ..case.schema import Case
from ..engine.assembly import Structure
from ..engine.modal import Modes
from ..engine.postpro import Snapshot
from ..io.fatigue_state import CorruptStateFile, keep_aside, load_state, save_state
from .diagnostics import fmt

#: Topic of the damage-rate profile.
FATIGUE_TOPIC = "riser/fatigue"
#: FLOAT32 fields of ``riser/fatigue``, one point per node level and hot-spot group:
#: ``z`` [m], ``pipe`` (0 riser, 1 wellhead, 2 drillstring), ``damage_rate`` [1/year] (worst
#: point, from the counted stresses over the rate window; NaN until the counted blocks cover
#: the window), ``damage`` [-] (accumulated), ``life`` [years] (1 / damage_rate, NaN until
#: the window is covered, inf for no damage), ``viv_damage_rate``
#: [1/year] (VIV screening at that level, 0 off the riser, NaN when an excited mode is outside
#: the screening method).
FATIGUE_FIELDS = ("z", "pipe", "damage_rate", "damage", "life", "viv_damage_rate")
#: Largest finite FLOAT32 value.
FLOAT32_MAX = float(np.finfo(np.float32).max)
PIPE_CODES = {"riser": 0.0, "wellhead": 1.0, "drillstring": 2.0}
#: Layout keys a state file must match to be adopted.
STATE_FORMAT = "fatigue-monitor"


class FatigueMonitor:
    """Block-wise damage accumulation of one case's hot spots (thread-safe).

    Parameters
    ----------
    case, structure
        The case and the twin's structure (node levels and sections).
    state_path
        State file to continue from and save to (None: nothing persisted).
    threaded
        Count full blocks and save the state on a worker thread, so :meth:`observe` (called
        on the engine's step) only copies the stress components of the snapshot. Off for
        replay, where the counting must happen at the same step every run.
    """

    def __init__(self, case: Case, structure: Structure,
                 state_path: str | Path | None = None, threaded: bool = False) -> None:
        self.case = case
        self.spots = hot_spots(case, structure)
        self.counter = DamageCounter(self.spots)
        self.block_length = case.fatigue.block_length
        #: Time the damage rate is averaged over once established [s].
        self.window = float(case.fatigue.rate_window)
        #: The latest blocks (duration [s], damage added [H]): as many as cover the window.
        self._recent: deque[tuple[float, NDArray]] = deque()
        #: The block being filled: what each step's stresses are computed from
        #: (:meth:`.HotSpots.inputs`) and its length [s].
        self._buf: list[tuple[tuple, float]] = []
        self._buf_time = 0.0
        self._lock = threading.RLock()  # counter, recent blocks (re-entered by the readers)
        self._buf_lock = threading.Lock()  # the block being filled
        self._queue: queue.Queue[tuple | None] = queue.Queue()
        self._worker: threading.Thread | None = None
        self._closed = False
        self.blocks = 0
        #: Snapshots left out because a stress component was not finite.
        self.skipped = 0
        self.state_path = Path(state_path) if state_path else None
        #: What happened to the state file at start: "none", "new", "loaded", "corrupt",
        #: "mismatch", and a message for the status.
        self.state_event = "none"
        self.state_message = "no state file (damage not persisted)"
        self.save_errors = 0
        self.last_save_error = ""
        #: (counters, status) of the last :meth:`status`.
        self._status_cache: tuple | None = None
        if self.state_path is not None:
            self._load()
        if threaded:
            self._worker = threading.Thread(target=self._work, name="drillriser-fatigue",
                                            daemon=True)
            self._worker.start()

    # ------------------------------------------------------------------ state file
    def layout(self) -> dict[str, Any]:
        """What a state must match: hot spots, curves, SCFs and the mesh."""
        sp = self.spots
        return {"kind": STATE_FORMAT, "hot_spots": sp.count, "points": sp.points,
                "water_depth_m": self.case.water_depth,
                "z_m": [float(v) for v in np.unique(sp.z)],
                "curves": {g: c.label for g, c in sp.curves.items()},
                "scf": {g: float(sp.scf[g]) for g in sp.curves}}

    def _load(self) -> None:
        assert self.state_path is not None
        try:
            payload = load_state(self.state_path)
        except CorruptStateFile as exc:
            self.state_event = "corrupt"
            self.state_message = (f"state file was corrupt, {exc.kept_as or 'left in place'}"
                                  f" holds it; damage counted from zero since this start")
            return
        if payload is None:
            self.state_event = "new"
            self.state_message = f"new state file {self.state_path}"
            return
        if payload.get("layout") != self.layout():
            kept = keep_aside(self.state_path, "mismatch")
            self.state_event = "mismatch"
            self.state_message = (f"state file is of another case or hot-spot layout, kept "
                                  f"as {kept}; damage counted from zero since this start")
            return
        try:
            self.counter.restore(payload["counter"])
            self.blocks = int(payload.get("blocks", 0))
        except (KeyError, TypeError, ValueError) as exc:
            self.counter = DamageCounter(self.spots)
            kept = keep_aside(self.state_path)
            self.state_event = "corrupt"
            self.state_message = (f"state file content unusable ({exc}), kept as {kept}; "
                                  f"damage counted from zero since this start")
            return
        self.state_event = "loaded"
        self.state_message = (f"continued from {self.state_path} "
                              f"({self.counter.duration:.0f} s counted before)")

    def payload(self) -> dict[str, Any]:
        """The state to persist."""
        return {"layout": self.layout(), "counter": self.counter.state(),
                "blocks": self.blocks}

    def save(self) -> bool:
        """Write the state file now (False, counted and reported, when it fails)."""
        if self.state_path is None:
            return False
        with self._lock:
            payload = self.payload()
        try:
            save_state(self.state_path, payload)
        except (OSError, ValueError) as exc:
            self.save_errors += 1
            self.last_save_error = str(exc)
            return False
        return True

    # ------------------------------------------------------------------ counting
    def observe(self, snap: Snapshot, dt: float) -> bool:
        """Take one model step's snapshot lasting ``dt`` [s]; True when a block was full
        (counted now, or handed to the worker thread).

        Only the snapshot's arrays are kept here (a few microseconds of the engine's step); their
        stress components are computed with the block's counting, on the worker thread when
        there is one. A step whose components are not finite is left out then (counted in
        :attr:`skipped`, its time taken off the block's duration)."""
        with self._buf_lock:
            self._buf.append((self.spots.inputs(snap), float(dt)))
            self._buf_time += float(dt)
            if self._buf_time < self.block_length - 1e-9:
                return False
            block, duration = self._take()
        if self._worker is not None:
            self._queue.put((block, duration))
        else:
            self._count(block, duration)
            self.save()
        return True

    def discontinuity(self) -> None:
        """The model state jumped (a resync): count what was buffered and end the stress
        sequence there, so the jump is not counted as a stress range."""
        with self._buf_lock:
            block, duration = self._take()
        if self._worker is not None:
            self._queue.put((block, duration, True))
        else:
            self._count(block, duration, close=True)
            self.save()

    def _take(self) -> tuple[list[tuple[tuple, float]], float]:
        block, duration = self._buf, self._buf_time
        self._buf = []
        self._buf_time = 0.0
        return block, duration

    def _components(self, block: list[tuple[tuple, float]], duration: float
                    ) -> tuple[NDArray, float]:
        """The stress components of a block's steps [steps, nc] and its duration [s], the
        steps with a non-finite component left out (a bad state never poisons the
        history)."""
        rows = []
        for inputs, dt in block:
            comp = self.spots.components_of(inputs)
            if np.all(np.isfinite(comp)):
                rows.append(comp)
            else:
                self.skipped += 1
                duration -= dt
        return np.asarray(rows), duration

    def _count(self, block: list[tuple[tuple, float]], duration: float,
               close: bool = False) -> None:
        comps, duration = self._components(block, duration)
        if comps.shape[0] == 0:
            if close:
                with self._lock:
                    self.counter.close_sequence()
            return
        stresses = self.spots.stresses(comps)
        # count outside the lock (0.1-1 s of work): readers (the diagnostics on the executor)
        # only wait for the commit; the worker is the counter's only writer
        counted = self.counter.count_block(stresses)
        with self._lock:
            self.counter.commit(counted, duration)
            added = counted[0]
            if close:
                added = added + self.counter.close_sequence()
            self._recent.append((duration, added))
            # drop the oldest blocks while the others still cover the window (blocks cut
            # short by a flush or a resync are shorter than block_length)
            while len(self._recent) > 1 and \
                    sum(d for d, _ in self._recent) - self._recent[0][0] >= self.window - 1e-9:
                self._recent.popleft()
            self.blocks += 1

    def _work(self) -> None:
        while True:
            item = self._queue.get()
            try:
                if item is None:
                    return
                self._count(*item)
                self.save()
            finally:
                self._queue.task_done()

    @property
    def pending(self) -> int:
        """Full blocks waiting for the worker thread."""
        return self._queue.qsize()

    def flush(self) -> None:
        """Count every full block and the partial one now (e.g. before a shutdown); save."""
        if self._worker is not None:
            self._queue.join()
        with self._buf_lock:
            block, duration = self._take()
        self._count(block, duration)
        self.save()

    def close(self) -> None:
        """Flush, save and stop the worker thread (idempotent)."""
        if self._closed:
            return
        self.flush()
        self._closed = True
        if self._worker is not None:
            self._queue.put(None)
            self._worker.join(10.0)

    # ------------------------------------------------------------------ results
    def rate_window(self) -> float:
        """Time the present damage rate is averaged over [s]."""
        with self._lock:
            return float(sum(d for d, _ in self._recent))

    def established(self) -> bool:
        """The counted blocks cover ``fatigue.rate_window``: only then is a damage rate
        (and a life) reported."""
        return self.rate_window() >= self.window - 1e-9

    def rate_table(self) -> LevelTable:
        """Damage rate per level over the recent blocks (``damage_per_year``)."""
        with self._lock:
            dur = self.rate_window()
            added = sum((a for _, a in self._recent), np.zeros(self.spots.count))
        return level_table(self.spots, added, dur)

    def accumulated(self) -> LevelTable:
        """Accumulated damage per level (closed cycles) over all counted time."""
        with self._lock:
            return level_table(self.spots, self.counter.damage.copy(), self.counter.duration)

    def status(self) -> tuple[int, str, list[tuple[str, str]]]:
        """(level, message, key/values) of ``drillriser: fatigue`` (recomputed only when a
        block was counted or the bookkeeping changed: it is asked for at every publication)."""
        key = (self.blocks, self.pending, self.skipped, self.save_errors, self.state_event)
        cached = self._status_cache
        if cached is not None and cached[0] == key:
            return cached[1]
        out = self._status()
        self._status_cache = (key, out)
        return out

    def _status(self) -> tuple[int, str, list[tuple[str, str]]]:
        fat = self.case.fatigue
        required = fat.design_life * fat.safety_factor
        acc = self.accumulated()
        kv: list[tuple[str, str]] = [
            ("limit", fmt(required)), ("unit", "years"),
            ("design_life_years", fmt(fat.design_life)),
            ("safety_factor", fmt(fat.safety_factor)),
            ("counted_s", fmt(self.counter.duration)), ("blocks", str(self.blocks)),
            ("blocks_pending", str(self.pending)), ("skipped_steps", str(self.skipped)),
            ("state_file", str(self.state_path or "")), ("state", self.state_event)]
        if self.save_errors:
            kv += [("save_errors", str(self.save_errors)),
                   ("last_save_error", self.last_save_error)]
        i_acc = int(np.argmax(acc.damage))
        kv += [("accumulated_damage", fmt(float(acc.damage[i_acc]))),
               ("accumulated_z_m", fmt(float(acc.z[i_acc]))),
               ("accumulated_pipe", str(acc.pipe[i_acc]))]
        note = "" if self.state_event in ("none", "new", "loaded") else \
            f"; {self.state_message}"
        if self.save_errors:
            note += f"; state not saved ({self.last_save_error})"
        if float(acc.damage[i_acc]) * fat.safety_factor >= 1.0:  # counted, not extrapolated
            return ERROR, (f"accumulated damage {acc.damage[i_acc]:.3g} x safety factor "
                           f"{fat.safety_factor:g} >= 1 ({acc.pipe[i_acc]} at "
                           f"{self.case.water_depth - acc.z[i_acc]:.0f} m depth){note}"), kv
        span = self.rate_window()
        if not self.established():
            # a rate from less than the window is not extrapolated to a year (a 25 s sample
            # of a sea with 240 s drift cycles says nothing of the year)
            kv = [("rate_window_s", fmt(self.window)), ("window_counted_s", fmt(span))] + kv
            level = WARN if note else OK
            return level, (f"damage rate not yet established: {span:.0f} s of the "
                           f"{self.window:g} s window counted{note}"), kv
        rate = self.rate_table()
        i = int(np.argmax(rate.damage_per_year))
        per_year = float(rate.damage_per_year[i])
        life = 1.0 / per_year if per_year > 0 else math.inf
        depth = self.case.water_depth - float(rate.z[i])
        kv = [("value", fmt(life)), ("margin", fmt(life - required)),
              ("utilisation", fmt(required / life if life > 0 else math.inf)),
              ("z_m", fmt(float(rate.z[i]))), ("depth_m", fmt(depth)),
              ("pipe", str(rate.pipe[i])), ("curve", str(rate.curve[i])),
              ("damage_rate_per_year", fmt(per_year)),
              ("rate_window_s", fmt(span))] + kv
        where = f"{rate.pipe[i]} at {depth:.0f} m depth"
        if life < required:
            return WARN, (f"present damage rate {per_year:.3g}/year at {where}: life "
                          f"{life:.3g} years < {fat.design_life:g} x {fat.safety_factor:g}"
                          f"{note}"), kv
        level = WARN if note else OK
        return level, f"life {life:.3g} years at the present rate ({where}){note}", kv


#: Change of the current at any node [m/s] below which :meth:`VivMonitor.update` keeps the
#: last screening (a tenth of a typical current meter's 0.05 m/s accuracy; the reduced
#: velocities it moves are below 0.3 % at 1 m/s).
VIV_RESCREEN_CHANGE = 0.005


class VivMonitor:
    """VIV screening of the present current (modes computed once, off the caller's thread
    when ``background``)."""

    def __init__(self, case: Case, background: bool = True,
                 current: NDArray | None = None) -> None:
        self.case = case
        self.modes: Modes | None = None
        self.error = ""
        self.screening: VivScreening | None = None
        self._current: NDArray | None = None
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None
        #: ((screening, modes, error), status) of the last :meth:`status`.
        self._status_cache: tuple | None = None
        #: (screening, NaN profile) of the last screening outside the method.
        self._unsupported: tuple | None = None
        if background:
            self._thread = threading.Thread(target=self._compute, args=(current,),
                                            name="drillriser-viv-modes", daemon=True)
            self._thread.start()
        else:
            self._compute(current)

    def _compute(self, current: NDArray | None) -> None:
        try:
            modes = screening_modes(self.case, current=current)
        except Exception as exc:  # noqa: BLE001 - reported in the status, never raised
            self.error = f"{type(exc).__name__}: {exc}"
            return
        with self._lock:
            self.modes = modes
            self._current = None  # screen again with the new modes

    def wait(self, timeout: float | None = None) -> bool:
        """Wait for the modes (True when they are there)."""
        if self._thread is not None:
            self._thread.join(timeout)
        return self.modes is not None

    def update(self, current: NDArray) -> VivScreening | None:
        """Screen ``current`` [n, 2] [m/s] again when it moved by more than
        :data:`VIV_RESCREEN_CHANGE` at any node from the current last screened (a screening
        costs ~12 ms; a sea-state feed at 1 Hz with a building wind changes the current every
        second by far less than a current meter resolves)."""
        with self._lock:
            modes = self.modes
            if modes is None:
                return None
            cur = np.asarray(current, float)
            if self._current is None or cur.shape != self._current.shape or \
                    not np.all(np.abs(cur - self._current) <= VIV_RESCREEN_CHANGE):
                self.screening = screen(self.case, modes, cur)
                self._current = cur.copy()
            return self.screening

    def damage_rate(self) -> NDArray | None:
        """VIV screening damage rate per riser node level [1/year] (None before modes; NaN
        where an excited mode is outside the screening method)."""
        s = self.screening
        if s is None:
            return None
        if s.within_method:
            return s.damage_rate
        cached = self._unsupported
        if cached is None or cached[0] is not s:  # one array per screening (callers cache
            cached = (s, np.full(s.damage_rate.shape, np.nan))  # on its identity)
            self._unsupported = cached
        return cached[1]

    def status(self, current: NDArray) -> tuple[int, str, list[tuple[str, str]]]:
        """(level, message, key/values) of ``drillriser: viv`` (rebuilt only when the
        screening changed: a new current gives a new screening)."""
        s = None if self.error else self.update(current)
        key = (s, self.modes, self.error)
        cached = self._status_cache
        if s is not None and cached is not None and all(
                a is b for a, b in zip(cached[0], key, strict=True)):
            return cached[1]
        out = self._status(current)
        self._status_cache = (key, out)
        return out

    def _status(self, current: NDArray) -> tuple[int, str, list[tuple[str, str]]]:
        if self.error:
            return WARN, f"modal analysis failed, no VIV screening: {self.error}", []
        s = self.update(current)
        if s is None:
            return OK, "computing the modes for VIV screening", []
        modes = self.modes
        assert modes is not None
        kv: list[tuple[str, str]] = [
            ("max_current_speed_m_s", fmt(float(s.speed.max()))),
            ("max_shedding_frequency_hz", fmt(float(s.shedding_frequency.max()))),
            ("modes_screened", str(s.frequency.size)),
            ("highest_mode_frequency_hz", fmt(float(modes.frequency[-1]))),
            ("strouhal", fmt(self.case.viv.strouhal)),
            ("lock_in_band", fmt(self.case.viv.lock_in_band))]
        need = frequency_needed(self.case, current, s.z)
        if need > modes.frequency[-1]:
            kv.append(("modes_short", f"modes reach {modes.frequency[-1]:.4g} Hz, shedding "
                                      f"needs {need:.4g} Hz"))
        order = s.excited_order
        if not order.size:
            return OK, (f"no mode likely excited (shedding up to "
                        f"{s.shedding_frequency.max():.3g} Hz)"), kv
        j = int(order[0])
        mode = int(s.mode_index[j]) + 1
        kv_rest = kv
        kv = [("value", fmt(float(s.power_in_fraction[j]))),
              ("limit", fmt(self.case.viv.min_power_in_fraction)), ("unit", "-"),
              ("mode", str(mode)), ("frequency_hz", fmt(float(s.frequency[j]))),
              ("power_in_length_m", fmt(float(s.power_in_length[j]))),
              ("power_in_speed_m_s", fmt(float(s.power_in_speed[j]))),
              ("excited_modes", str(order.size)),
              ("excited_list", ",".join(str(int(s.mode_index[k]) + 1) for k in order[:10]))]
        caveat = s.caveat()
        if caveat:  # no damage rate where the screening amplitude is not supported
            kv += [("damage_rate_per_year", "n/a"), ("screening_caveat", caveat),
                   ("outside_modes", ",".join(str(int(s.mode_index[k]) + 1)
                                              for k in s.outside_modes[:10]))]
        else:
            kv.append(("damage_rate_per_year", fmt(s.max_damage_rate)))
        return WARN, (f"mode {mode} ({s.frequency[j]:.3g} Hz) likely excited: power-in "
                      f"{100 * s.power_in_fraction[j]:.0f} % of the riser at "
                      f"{s.power_in_speed[j]:.2f} m/s (max current {s.speed.max():.2f} m/s); "
                      f"{order.size} modes in lock-in"
                      + (f"; damage rate {caveat}" if caveat else "")), kv + kv_rest


def fatigue_columns(monitor: FatigueMonitor, viv_rate: NDArray | None) -> dict[str, NDArray]:
    """Columns of ``riser/fatigue`` (see :data:`FATIGUE_FIELDS`)."""
    rate = monitor.rate_table()
    acc = monitor.accumulated()
    z = rate.z
    viv = np.zeros(z.size)
    if viv_rate is not None:
        riser = rate.pipe == "riser"
        nodes = monitor.spots.node[rate.worst]
        viv[riser] = np.asarray(viv_rate)[nodes[riser]]
    if not monitor.established():  # no rate, no life from less than the window
        per_year = np.full(z.size, np.nan)
        return {"z": z, "pipe": np.array([PIPE_CODES[str(p)] for p in rate.pipe]),
                "damage_rate": per_year, "damage": acc.damage, "life": per_year.copy(),
                "viv_damage_rate": viv}
    per_year = rate.damage_per_year
    with np.errstate(divide="ignore"):
        life = np.where(per_year > 0, 1.0 / np.where(per_year > 0, per_year, 1.0), np.inf)
    life = np.where(life > FLOAT32_MAX, np.inf, life)  # FLOAT32 field: inf, not an overflow
    return {"z": z, "pipe": np.array([PIPE_CODES[str(p)] for p in rate.pipe]),
            "damage_rate": per_year, "damage": acc.damage, "life": life,
            "viv_damage_rate": viv}


