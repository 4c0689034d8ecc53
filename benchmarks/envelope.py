"""Speed of the engine across the operating envelope, hard cases included (prints; asserts nothing).

Every cell drives the public ``Twin`` API as the node does: ``Twin(case)`` from the case's
static start, then ``set_inputs(...)`` with a new vessel-offset sample every step where the
cell moves the vessel, and ``step()`` at the case's time step. Cells:

* the three paper cases (200, 1000, 2000 m) from their static start, inputs held;
* a static start at an offset of 5 % of the depth;
* step changes of the offset target of 1, 5, 7.5 and 10 % of the depth (the bounded follower
  turns them into drives at ``vessel.max_speed`` / ``max_acceleration``);
* drift-offs with the target ramped at 1 and 2 m/s to 10 % of the depth;
* a live-like feed: slow drift of +/-25 % around 1 % of the depth at a 100 s period plus
  +/-1 m surge at the wave period, sampled at 10 Hz;
* currents of 0.5 and 2 m/s, wave heights of 3 and 12 m, element lengths of 10, 20 and 25 m,
  each with the 5 % offset step.

Per cell: real-time factor (simulated / wall seconds, and simulated / CPU seconds of this
process, which a loaded machine disturbs less), substeps per step, Newton iterations and LU
factorisations per step (summed over substeps), how many of those were partial ("part") and
the mean fraction of the matrix a partial one redid ("share"), the instantaneous peak contact
force and the flex-joint angles at the end. The counts do not depend on the machine's load;
compare those when the real-time factors are noisy. Then the minimum and the median
real-time factor, and the first-call compile time of the kernels with an empty numba cache
(a fresh subprocess). Run:
``.venv/bin/python benchmarks/envelope.py [--quick]``.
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
from dataclasses import dataclass

import numpy as np

from drillriser_ros.engine import Twin
from drillriser_ros.io.case_file import load_case

CASES = "config/cases"


@dataclass
class Cell:
    """One envelope cell: a case, overrides, and the offset target as a function of time."""

    name: str
    case: str
    overrides: dict
    duration: float
    #: Offset target (east, north) [m] at model time t [s]; None: inputs held.
    target: Callable[[float], tuple[float, float]] | None = None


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


def run(cell: Cell) -> dict:
    case = load_case(cell.case, cell.overrides)
    twin = Twin(case)
    dt = case.time.step
    n = int(round(cell.duration / dt))
    subs, its = [], []
    peak = up = lo = 0.0
    f0 = twin.integrator.factorizations
    p0, d0 = twin.integrator.partial_factorizations
    c0, w0 = time.process_time(), time.perf_counter()
    for _ in range(n):
        if cell.target is not None:
            twin.set_inputs(vessel_offset=cell.target(twin.time))
        twin.step()
        subs.append(twin.last_substeps)
        its.append(twin.last_iterations)
        forces = twin.last_forces
        if forces is not None and forces.contact is not None:
            peak = max(peak, float(forces.contact.normal.max()))
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    p1, d1 = twin.integrator.partial_factorizations
    snap = twin.snapshot()
    up, lo = math.degrees(snap.upper_joint_angle), math.degrees(snap.lower_joint_angle)
    return {"rtf": n * dt / wall, "rtf_cpu": n * dt / cpu, "sub": float(np.mean(subs)),
            "sub_max": int(max(subs)), "its": float(np.mean(its)),
            "lu": (twin.integrator.factorizations - f0) / n, "partial": (p1 - p0) / n,
            "partial_share": (d1 - d0) / max(p1 - p0, 1) / twin.structure.ndof,
            "peak_kN": peak / 1e3,
            "upper_deg": up, "lower_deg": lo, "offset_m": float(twin.applied_offset[0])}


def compile_time() -> float:
    """Seconds for import + Twin + first step with an empty numba cache (fresh process)."""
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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="60 s instead of 120 s per moving cell")
    ap.add_argument("--no-compile", action="store_true", help="skip the compile-time probe")
    args = ap.parse_args()
    if not args.no_compile:
        cold, warm = compile_time()
        print(f"first Twin + step in a fresh process: {cold:.1f} s with an empty numba cache "
              f"(compiles the kernels), {warm:.1f} s with the cache warm")
    Twin(load_case(f"{CASES}/paper_200m.yaml", {})).step()  # kernels loaded before timing
    head = (f"{'cell':44s} {'RTF':>6s} {'RTFcpu':>7s} {'sub':>5s} {'max':>4s} {'its':>5s} "
            f"{'LU':>5s} {'part':>5s} {'share':>5s} {'peak kN':>8s} {'upper':>6s} "
            f"{'lower':>6s}")
    print(head)
    print("-" * len(head))
    rtf, rtf_cpu = [], []
    for cell in cells(args.quick):
        r = run(cell)
        rtf.append(r["rtf"])
        rtf_cpu.append(r["rtf_cpu"])
        print(f"{cell.name:44s} {r['rtf']:6.0f} {r['rtf_cpu']:7.0f} {r['sub']:5.2f} "
              f"{r['sub_max']:4d} {r['its']:5.2f} {r['lu']:5.2f} {r['partial']:5.2f} "
              f"{r['partial_share']:5.2f} {r['peak_kN']:8.1f} "
              f"{r['upper_deg']:6.2f} {r['lower_deg']:6.2f}", flush=True)
    print(f"real-time factor over {len(rtf)} cells: minimum {min(rtf):.0f}, median "
          f"{statistics.median(rtf):.0f} (CPU-time based: minimum {min(rtf_cpu):.0f}, median "
          f"{statistics.median(rtf_cpu):.0f}); load average {os.getloadavg()[0]:.1f} on "
          f"{os.cpu_count()} cores")


if __name__ == "__main__":
    main()
