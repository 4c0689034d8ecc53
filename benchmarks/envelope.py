"""Speed of the engine across the operating envelope: hard cases, real seas (prints only).

Every cell drives the public ``Twin`` API as the node does: ``Twin(case)`` from the case's
static start, then ``set_inputs(...)`` with a new vessel-offset sample every step where the
cell moves the vessel, and ``step()`` at the case's time step (paper 2000 m case, default step
and mesh, unless said otherwise).

Classic cells (``--only classic``), from the case's static start:

* the three paper cases (200, 1000, 2000 m) from their static start, inputs held;
* a static start at an offset of 5 % of the depth;
* step changes of the offset target of 1, 5, 7.5 and 10 % of the depth (the bounded follower
  turns them into drives at ``vessel.max_speed`` / ``max_acceleration``);
* drift-offs with the target ramped at 1 and 2 m/s to 10 % of the depth;
* a live-like feed: slow drift of +/-25 % around 1 % of the depth at a 100 s period plus
  +/-1 m surge at the wave period, sampled at 10 Hz;
* currents of 0.5 and 2 m/s, wave heights of 3 and 12 m, element lengths of 10, 20 and 25 m,
  each with the 5 % offset step.

Real-sea cells (``--only real-seas``, or one of its groups ``surge``, ``current``,
``depths``), 300 s of model time each: ``set_inputs(vessel_offset=(0.5 %, 0.1 %) of the depth,
current_velocity=(U cos theta, U sin theta), wave=(3 m, T, 0 deg))``, then ``Twin.resync()``
(static equilibrium there, waves ramping up again over ``environment.wave.ramp_time``), then
every step a new offset sample: x drifts from 0.5 % to 1.25 % of the depth over 300 s (10 ->
25 m at 2000 m: 0.05 m/s, 2.5 mm/s per 100 m of depth; a shorter ``--duration`` keeps the
rate) plus a surge A sin(2 pi t / T) along x, y held. The waves travel along x with the
surge's period T; theta is the current's angle to the surge; the case's wind (5 m/s east,
its drift current of 0.03 x wind near the surface) stays.

* ``surge``: A = 1, 1.5 and 3 m at T = 8, 9, 12 and 14 s, current 1.2 m/s at 0 deg (12 cells);
* ``current``: U = 0.5, 1.2 and 2 m/s at theta = 0, 30 and 90 deg, surge 1.5 m at 9 s (9
  cells; 1.2 m/s at 0 deg is the ``surge`` cell 1.5 m / 9 s, run once when both are chosen);
* ``depths``: the paper 1000 m and 200 m cases (their own step and mesh), surge 1.5 m at 9 s,
  current 1.2 m/s at 0 deg, the offsets scaled with the depth as above (5 -> 12.5 m, y 1 m;
  1 -> 2.5 m, y 0.2 m).

Per cell: real-time factor (simulated / wall seconds, and simulated / CPU seconds of this
process, which a loaded machine disturbs less; each the median over ``--runs`` runs of the
cell), substeps per step (mean and largest), Newton iterations and LU factorisations per step
(summed over substeps), how many of those were partial ("part") and the mean fraction of the
whole structure's matrix a partial one redid ("share"), the fraction of the steps that were
multi-rate ("mr": the whole structure at once, its top in substeps; the substeps are then the
fine region's, the iterations and LU both steps'). Classic cells then give the instantaneous
peak contact force and the flex-joint angles at the end; real-sea cells the largest flex-joint
angles over the run (upper and lower, read from the riser's slope dofs after every step, the
value ``Twin.snapshot()`` gives, checked against it at the start and the end) and the largest
step-averaged contact force (``Twin.step_contact_force``, per contact unit, over units and
steps). These readings are inside the timed loop and cost microseconds a step. The counts do
not depend on the machine's load (they are printed once, and marked ``!`` if a run differed);
compare those when the real-time factors are noisy. Then the minimum and the median real-time
factor of the classic and of the real-sea cells, and the first-call compile time of the kernels
with an empty numba cache (a fresh subprocess). Progress goes to stderr. Run:

    .venv/bin/python benchmarks/envelope.py                      # everything, 3 runs a cell
    .venv/bin/python benchmarks/envelope.py --only real-seas     # the 22 real-sea cells
    .venv/bin/python benchmarks/envelope.py --only classic --quick
    .venv/bin/python benchmarks/envelope.py --only surge --duration 15 --runs 1 --no-compile

``--quick``: 60 s instead of 120 s per moving classic cell; ``--duration S``: every chosen cell
S seconds of model time (smoke runs); ``--runs N``: runs per cell (default 3); ``--whole``: no
multi-rate steps (``Twin.multirate = False``), to compare.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from drillriser_ros.engine import Twin
from drillriser_ros.engine.twin import warm_up_kernels
from drillriser_ros.io.case_file import load_case
from drillriser_ros.io.progress import ProgressBar

CASES = "config/cases"

#: Model time of a real-sea cell [s].
REAL_SEA_DURATION = 300.0
#: Real-sea offsets as fractions of the water depth: start (x, y) and x after
#: :data:`REAL_SEA_DURATION` (10, 2 and 25 m at 2000 m).
REAL_SEA_START = (0.005, 0.001)
REAL_SEA_END_X = 0.0125
#: Wave height of the real-sea cells [m].
REAL_SEA_WAVE_HEIGHT = 3.0
#: The groups of real-sea cells (``--only real-seas`` selects them all).
REAL_SEA_GROUPS = ("surge", "current", "depths")
GROUPS = ("classic", *REAL_SEA_GROUPS)


@dataclass(frozen=True)
class RealSea:
    """The inputs of a real-sea cell: a drifting, surging vessel in waves and a current."""

    #: Offset at the resync (east, north) [m].
    start: tuple[float, float]
    #: Drift of the offset target along x [m/s].
    drift_speed: float
    #: Surge amplitude along x [m] and its period, also the wave period [s].
    surge_amplitude: float
    surge_period: float
    #: Current speed [m/s] and its angle to the surge (x) [deg].
    current_speed: float
    current_angle: float
    #: Wave height [m]; the waves travel along x.
    wave_height: float = REAL_SEA_WAVE_HEIGHT

    def target(self, t: float) -> tuple[float, float]:
        """Offset target (east, north) [m] at ``t`` [s] after the resync."""
        surge = self.surge_amplitude * math.sin(2 * math.pi * t / self.surge_period)
        return (self.start[0] + self.drift_speed * t + surge, self.start[1])

    def resync(self, twin: Twin) -> float:
        """Set the cell's sea, current and first offset on ``twin`` and resync there (static
        equilibrium); returns the model time of the resync [s], from which :meth:`target`
        counts."""
        twin.set_inputs(vessel_offset=self.start, current_velocity=self.current, wave=self.wave)
        twin.resync()
        return twin.time

    @property
    def current(self) -> tuple[float, float]:
        """Surface current (east, north) [m/s]."""
        a = math.radians(self.current_angle)
        return (self.current_speed * math.cos(a), self.current_speed * math.sin(a))

    @property
    def wave(self) -> tuple[float, float, float]:
        """(height [m], period [s], direction of travel [deg])."""
        return (self.wave_height, self.surge_period, 0.0)


@dataclass
class Cell:
    """One envelope cell: a case, overrides, and the offset target as a function of time."""

    name: str
    case: str
    overrides: dict
    duration: float
    #: Offset target (east, north) [m] at model time t [s]; None: inputs held.
    target: Callable[[float], tuple[float, float]] | None = None
    #: Real-sea inputs (set, then ``Twin.resync()``, then ``sea.target`` every step); None:
    #: a classic cell from the case's static start.
    sea: RealSea | None = None
    #: The groups the cell belongs to (:data:`GROUPS`).
    groups: frozenset[str] = field(default_factory=lambda: frozenset({"classic"}))


def step_to(x: float) -> Callable[[float], tuple[float, float]]:
    return lambda t: (x, 0.0)


def ramp_to(x: float, speed: float) -> Callable[[float], tuple[float, float]]:
    return lambda t: (min(speed * t, x), 0.0)


def live_feed(depth: float, wave_period: float) -> Callable[[float], tuple[float, float]]:
    mean = 0.01 * depth

    def f(t: float) -> tuple[float, float]:
        slow = mean * (1.0 + 0.25 * math.sin(2 * math.pi * t / 100.0))
        return (slow + 1.0 * math.sin(2 * math.pi * t / wave_period), 0.0)
    return f


def cells(quick: bool) -> list[Cell]:
    """The classic cells (``--quick``: 60 s instead of 120 s per moving cell)."""
    d = 2000.0
    p2000 = f"{CASES}/paper_2000m.yaml"
    dur = 60.0 if quick else 120.0
    out = [
        Cell("paper 200 m, static start", f"{CASES}/paper_200m.yaml", {}, 30.0),
        Cell("paper 1000 m, static start", f"{CASES}/paper_1000m.yaml", {}, 30.0),
        Cell("paper 2000 m, static start", p2000, {}, 60.0),
        Cell("2000 m, static start at 5 % offset", p2000, {"vessel.offset_x": 0.05 * d}, 60.0),
    ]
    for frac in (0.01, 0.05, 0.075, 0.10):
        out.append(Cell(f"2000 m, offset step 0 -> {100 * frac:g} %", p2000, {}, dur,
                        step_to(frac * d)))
    for speed in (1.0, 2.0):
        out.append(Cell(f"2000 m, drift-off {speed:g} m/s to 10 %", p2000, {}, dur,
                        ramp_to(0.1 * d, speed)))
    out.append(Cell("2000 m, live-like feed", p2000, {}, dur, live_feed(d, 9.0)))
    five = step_to(0.05 * d)
    for cur in (0.5, 2.0):
        out.append(Cell(f"2000 m, current {cur:g} m/s + 5 % step", p2000,
                        {"environment.current.surface_speed": cur,
                         "environment.current.wind_factor": 0.0}, dur, five))
    for h in (3.0, 12.0):
        out.append(Cell(f"2000 m, wave H {h:g} m + 5 % step", p2000,
                        {"environment.wave.height": h}, dur, five))
    for el in (10.0, 20.0, 25.0):
        out.append(Cell(f"2000 m, elements {el:g} m + 5 % step", p2000,
                        {"mesh.element_length": el}, dur, five))
    return out


def real_sea(depth: float, surge_m: float, period_s: float, current_m_s: float,
             angle_deg: float) -> RealSea:
    """The real-sea inputs at ``depth`` [m]: offsets scaled with the depth
    (:data:`REAL_SEA_START`, :data:`REAL_SEA_END_X`), surge [m] at ``period_s`` [s] (also the
    wave period), current [m/s] at ``angle_deg`` [deg] to the surge."""
    x0, y0 = REAL_SEA_START[0] * depth, REAL_SEA_START[1] * depth
    drift = (REAL_SEA_END_X - REAL_SEA_START[0]) * depth / REAL_SEA_DURATION
    return RealSea((x0, y0), drift, surge_m, period_s, current_m_s, angle_deg)


def add_real_sea_arguments(ap: argparse.ArgumentParser, current: bool = True) -> None:
    """The options of one real-sea cell for the benchmarks that take one: ``--case`` (the
    offsets scale with its water depth), ``--surge`` [m], ``--period`` [s] and, with
    ``current``, ``--current`` [m/s] and ``--angle`` [deg to the surge]."""
    ap.add_argument("--case", default=f"{CASES}/paper_2000m.yaml",
                    help="case file (the offsets scale with its water depth, as the "
                         "envelope's; default: the paper 2000 m case)")
    if current:
        ap.add_argument("--current", type=float, default=0.5, help="surface current [m/s]")
        ap.add_argument("--angle", type=float, default=0.0,
                        help="current's angle to the surge [deg]")
    ap.add_argument("--surge", type=float, default=1.5, help="surge amplitude [m]")
    ap.add_argument("--period", type=float, default=9.0, help="surge and wave period [s]")


def real_sea_cells() -> list[Cell]:
    """The real-sea cells of every group, each once (a cell in two groups carries both)."""
    by_key: dict[tuple, Cell] = {}

    def add(group: str, label: str, path: str, depth: float, *key: float) -> None:
        k = (path, *key)
        if k in by_key:
            by_key[k].groups = by_key[k].groups | {group}
            return
        surge, period, cur, ang = key
        name = (f"{label}surge {surge:g} m / {period:g} s, current {cur:g} m/s at "
                f"{ang:g} deg")
        by_key[k] = Cell(name, path, {}, REAL_SEA_DURATION,
                         sea=real_sea(depth, surge, period, cur, ang),
                         groups=frozenset({group}))

    p2000 = f"{CASES}/paper_2000m.yaml"
    for surge in (1.0, 1.5, 3.0):
        for period in (8.0, 9.0, 12.0, 14.0):
            add("surge", "", p2000, 2000.0, surge, period, 1.2, 0.0)
    for cur in (0.5, 1.2, 2.0):
        for ang in (0.0, 30.0, 90.0):
            add("current", "", p2000, 2000.0, 1.5, 9.0, cur, ang)
    for depth in (1000.0, 200.0):
        add("depths", f"{depth:g} m: ", f"{CASES}/paper_{depth:g}m.yaml", depth,
            1.5, 9.0, 1.2, 0.0)
    return list(by_key.values())


def selected(only: list[str] | None, quick: bool, duration: float | None) -> list[Cell]:
    """The cells of the groups ``only`` (None: all), each once, with ``duration`` [s] (None:
    their own)."""
    want: set[str] = set()
    for g in only or ["classic", "real-seas"]:
        want |= set(REAL_SEA_GROUPS) if g == "real-seas" else {g}
    out = [c for c in cells(quick) + real_sea_cells() if c.groups & want]
    if duration is not None:
        for c in out:
            c.duration = duration
    return out


class JointAngles:
    """Flex-joint angles [rad] after each step: atan of the riser's slope magnitude at the
    upper and lower flex joint, read from the displacement vector (what ``Twin.snapshot()``
    gives, checked against it by :meth:`check`); ``snapshot()`` itself if the twin's layout
    cannot be read or does not give the snapshot's values."""

    def __init__(self, twin: Twin) -> None:
        self.twin = twin
        self.index: tuple[int, int, int, int] | None = None
        try:
            from drillriser_ros.engine.assembly import RISER, SLOPE, X, Y

            s = twin.structure
            span = s.riser_span
            lo, hi = span.start, span.stop - 1
            sx, sy = s.dof(RISER, X, SLOPE), s.dof(RISER, Y, SLOPE)
            self.index = (int(sx[hi]), int(sy[hi]), int(sx[lo]), int(sy[lo]))
            self.check()
        except (ImportError, AttributeError, IndexError, RuntimeError) as e:
            print(f"flex-joint angles from Twin.snapshot() every step ({e})", file=sys.stderr)
            self.index = None

    def read(self) -> tuple[float, float]:
        """(upper, lower) flex-joint angle now [rad]."""
        if self.index is None:
            snap = self.twin.snapshot()
            return snap.upper_joint_angle, snap.lower_joint_angle
        u = self.twin.state.u
        a, b, c, d = self.index
        return math.atan(math.hypot(u[a], u[b])), math.atan(math.hypot(u[c], u[d]))

    def check(self) -> None:
        """Raise RuntimeError unless :meth:`read` gives ``Twin.snapshot()``'s angles now."""
        snap = self.twin.snapshot()
        got = self.read()
        want = (snap.upper_joint_angle, snap.lower_joint_angle)
        if any(abs(g - w) > 1e-12 * max(abs(w), 1e-6) for g, w in zip(got, want, strict=True)):
            raise RuntimeError(f"flex-joint angles read as {got} rad, snapshot {want} rad")


def warm_up(chosen: list[Cell]) -> None:
    """Load, before any timing, every kernel a timed cell may call, for each mesh among the
    chosen cells (numba compiles per half bandwidth): :func:`warm_up_kernels`, the compiled
    substep loop and the Python loop's Newton kernel, which a step takes over after a failed
    fast Newton and the multi-rate steps' coarse step calls (left to a timed run, its first
    call compiled inside it: one cell read 1x real time)."""
    seen = set()
    for cell in chosen:
        case = load_case(cell.case, cell.overrides)
        key = (cell.case, case.mesh.element_length)
        if key in seen:
            continue
        seen.add(key)
        warm_up_kernels(case)


#: Whether the twins take multi-rate steps (``--whole``: never).
MULTIRATE = [True]


def run(cell: Cell, label: str = "") -> dict:
    """One run of ``cell``: timing, counts and the largest loads (see the module docstring);
    progress on stderr under ``label``."""
    case = load_case(cell.case, cell.overrides)
    twin = Twin(case)
    twin.multirate = MULTIRATE[0]
    dt = case.time.step
    n = int(round(cell.duration / dt))
    target = cell.target
    sea = cell.sea
    if sea is not None:
        t0 = sea.resync(twin)

        def target(t: float) -> tuple[float, float]:
            return sea.target(t - t0)
    angles = JointAngles(twin) if sea is not None else None
    subs, its = [], []
    peak = up = lo = step_force = 0.0
    f0 = twin.factorizations
    p0, d0 = twin.partial_factorizations
    multirate = 0
    bar = ProgressBar(dt, label=label)
    every = max(n // 200, 1)
    c0, w0 = time.process_time(), time.perf_counter()
    try:
        for i in range(n):
            if target is not None:
                twin.set_inputs(vessel_offset=target(twin.time))
            twin.step()
            subs.append(twin.last_substeps)
            its.append(twin.last_iterations)
            multirate += twin.last_multirate
            forces = twin.last_forces
            if forces is not None and forces.contact is not None:
                peak = max(peak, float(forces.contact.normal.max()))
            if angles is not None:
                a_up, a_lo = angles.read()
                up, lo = max(up, a_up), max(lo, a_lo)
                f = twin.step_contact_force
                if f is not None and f.size:
                    step_force = max(step_force, float(f.max()))
            if (i + 1) % every == 0 or i + 1 == n:
                bar(i + 1, n)
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    except BaseException:
        bar.close(summary=False)
        raise
    bar.close()
    p1, d1 = twin.partial_factorizations
    if angles is not None:
        angles.check()
    else:
        snap = twin.snapshot()
        up, lo = snap.upper_joint_angle, snap.lower_joint_angle
    return {"rtf": n * dt / wall, "rtf_cpu": n * dt / cpu, "sub": float(np.mean(subs)),
            "sub_max": int(max(subs)), "its": float(np.mean(its)),
            "lu": (twin.factorizations - f0) / n, "partial": (p1 - p0) / n,
            "multirate": multirate / n,
            "partial_share": (d1 - d0) / max(p1 - p0, 1) / twin.structure.ndof,
            "peak_kN": peak / 1e3, "step_force_kN": step_force / 1e3,
            "upper_deg": math.degrees(up), "lower_deg": math.degrees(lo),
            "offset_m": float(twin.applied_offset[0])}


#: The figures of a run that do not depend on the machine (compared between runs).
COUNTS = ("sub", "sub_max", "its", "lu", "partial", "partial_share", "multirate", "peak_kN",
          "step_force_kN", "upper_deg", "lower_deg", "offset_m")


def run_cell(cell: Cell, runs: int, label: str) -> dict:
    """``cell`` run ``runs`` times: the first run's counts, the median real-time factors,
    and ``"same"``: whether every run gave the same counts."""
    results = [run(cell, f"{label} run {k + 1}/{runs}" if runs > 1 else label)
               for k in range(runs)]
    out = dict(results[0])
    out["rtf"] = statistics.median(r["rtf"] for r in results)
    out["rtf_cpu"] = statistics.median(r["rtf_cpu"] for r in results)
    out["same"] = all(r[k] == results[0][k] for r in results for k in COUNTS)
    return out


def compile_time() -> tuple[float, float]:
    """Seconds for import + Twin + first step with an empty numba cache, then with that cache
    warm (fresh processes)."""
    code = ("import time; t0 = time.perf_counter()\n"
            "from drillriser_ros.io.case_file import load_case\n"
            "from drillriser_ros.engine import Twin\n"
            "tw = Twin(load_case('config/cases/paper_2000m.yaml', {'mesh.element_length': 50}))\n"
            "tw.step(); print(time.perf_counter() - t0)\n")
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        cold = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                              text=True, check=True)
        warm = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                              text=True, check=True)
    return float(cold.stdout.strip()), float(warm.stdout.strip())


def summary(label: str, rtf: list[float], rtf_cpu: list[float]) -> str:
    """One line: minimum and median real-time factor (wall and CPU) over ``label`` cells."""
    return (f"real-time factor over {len(rtf)} {label} cells: minimum {min(rtf):.0f}, median "
            f"{statistics.median(rtf):.0f} (CPU-time based: minimum {min(rtf_cpu):.0f}, "
            f"median {statistics.median(rtf_cpu):.0f})")


def table(group: str, cells: list[Cell], runs: int, done: list[int], width: int,
          *extra: tuple[str, int, str, int]) -> None:
    """Run ``cells`` (``runs`` times each) and print one row per cell: speeds and counts,
    then the ``extra`` columns (heading, width, result key, decimals); then the group's
    minimum and median. ``done``: [cells run so far, cells in all] (for the progress label)."""
    width = max(width, *(len(c.name) for c in cells))
    head = (f"{'cell':{width}s} {'RTF':>6s} {'RTFcpu':>7s} {'sub':>5s} {'max':>4s} "
            f"{'its':>5s} {'LU':>5s} {'part':>5s} {'share':>5s} {'mr':>4s} "
            + " ".join(f"{name:>{w}s}" for name, w, _, _ in extra))
    print(head)
    print("-" * len(head))
    rtf, rtf_cpu = [], []
    for cell in cells:
        done[0] += 1
        r = run_cell(cell, runs, f"[{done[0]}/{done[1]}] {cell.name}")
        rtf.append(r["rtf"])
        rtf_cpu.append(r["rtf_cpu"])
        mark = " " if r["same"] else "!"
        cols = " ".join(f"{r[key]:{w}.{dec}f}" for _, w, key, dec in extra)
        print(f"{cell.name:{width}s} {r['rtf']:6.0f} {r['rtf_cpu']:7.0f} {r['sub']:5.2f} "
              f"{r['sub_max']:4d} {r['its']:5.2f} {r['lu']:5.2f} {r['partial']:5.2f} "
              f"{r['partial_share']:5.2f} {r['multirate']:4.2f} {cols}{mark}", flush=True)
    print(summary(group, rtf, rtf_cpu))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true",
                    help="60 s instead of 120 s per moving classic cell")
    ap.add_argument("--no-compile", action="store_true", help="skip the compile-time probe")
    ap.add_argument("--only", action="append", choices=("classic", "real-seas",
                                                        *REAL_SEA_GROUPS),
                    help="run only this group of cells (repeatable; default: all)")
    ap.add_argument("--duration", type=float, default=None, metavar="S",
                    help="model time of every chosen cell [s] (default: the cell's own; "
                         "short values for smoke runs)")
    ap.add_argument("--runs", type=int, default=3, metavar="N",
                    help="runs per cell; the median real-time factor is printed (default 3)")
    ap.add_argument("--whole", action="store_true",
                    help="the whole structure's substeps only, no multi-rate steps (to compare)")
    args = ap.parse_args()
    MULTIRATE[0] = not args.whole
    if args.runs < 1:
        ap.error("--runs must be at least 1")
    if args.duration is not None and not args.duration > 0:
        ap.error("--duration must be positive")
    chosen = selected(args.only, args.quick, args.duration)
    if not args.no_compile:
        cold, warm = compile_time()
        print(f"first Twin + step in a fresh process: {cold:.1f} s with an empty numba cache "
              f"(compiles the kernels), {warm:.1f} s with the cache warm")
    warm_up(chosen)
    print(f"{args.runs} run{'s' if args.runs > 1 else ''} per cell, median real-time factor; "
          f"counts of the first run ('!': a run differed)")
    classic = [c for c in chosen if c.sea is None]
    seas = [c for c in chosen if c.sea is not None]
    done = [0, len(chosen)]
    if classic:
        table("classic", classic, args.runs, done, 44, ("peak kN", 8, "peak_kN", 1),
              ("upper", 6, "upper_deg", 2), ("lower", 6, "lower_deg", 2))
    if seas:
        if classic:
            print()
        dur = {c.duration for c in seas}
        print(f"real seas: {'/'.join(f'{d:g}' for d in sorted(dur))} s of model time from a "
              "resync; largest flex-joint angles [deg] and step-averaged contact force "
              "[kN per unit] over the run")
        table("real-sea", seas, args.runs, done, 0, ("upper", 6, "upper_deg", 2),
              ("lower", 6, "lower_deg", 2), ("contact", 8, "step_force_kN", 2))
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
