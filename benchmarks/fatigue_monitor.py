"""Cost of the live fatigue and VIV monitoring on the paper's 2000 m case (prints figures;
asserts nothing).

Per model step: the hot-spot stress components of one snapshot (what
``FatigueMonitor.observe`` adds to the step). Per block: counting one
``fatigue.block_length`` block of all hot spots (rainflow + Miner's sum) and saving the state
file. Once: the modal analysis of the VIV screening (on the node's background thread) and
one screening of the present current. Run: ``.venv/bin/python benchmarks/fatigue_monitor.py``.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from drillriser_ros.assessments.viv import screen, screening_modes
from drillriser_ros.engine import Twin
from drillriser_ros.io.case_file import load_case
from drillriser_ros.monitors.fatigue import FatigueMonitor


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--blocks", type=int, default=3, help="blocks to time")
    args = ap.parse_args()
    case = load_case(None, {"vessel.offset_x": 20.0})
    twin = Twin(case)
    dt = case.time.step
    for _ in range(int(case.environment.wave.ramp_time / dt)):
        twin.step()
    with tempfile.TemporaryDirectory() as d:
        mon = FatigueMonitor(case, twin.structure, Path(d) / "state.json")
        per_block = int(round(case.fatigue.block_length / dt))
        observe, counting = [], []
        for _ in range(args.blocks):
            for _k in range(per_block):
                twin.step()
                snap = twin.snapshot()
                t0 = time.perf_counter()
                counted = mon.observe(snap, dt)
                el = time.perf_counter() - t0
                if counted:
                    counting.append(el)
                else:
                    observe.append(el)
        size = (Path(d) / "state.json").stat().st_size
    print(f"hot spots: {mon.spots.count}; block {case.fatigue.block_length:g} s = "
          f"{per_block} steps of {dt:g} s")
    print(f"observe per step: median {1e6 * statistics.median(observe):.0f} us, "
          f"p99 {1e6 * float(np.percentile(observe, 99)):.0f} us")
    print(f"count + save per block (on the node's worker thread): median "
          f"{1e3 * statistics.median(counting):.0f} ms "
          f"(max {1e3 * max(counting):.0f} ms); state file {size / 1e3:.0f} kB")
    t0 = time.perf_counter()
    static = Twin(case, start_static=True)
    modes = screening_modes(case, static)
    t_modes = time.perf_counter() - t0
    t0 = time.perf_counter()
    s = screen(case, modes, static.sea.current)
    t_screen = time.perf_counter() - t0
    print(f"VIV modes: {modes.frequency.size} modes up to {modes.frequency[-1]:.3f} Hz in "
          f"{t_modes:.1f} s (static solve included); one screening {1e3 * t_screen:.0f} ms "
          f"({s.frequency.size} cross-flow modes)")


if __name__ == "__main__":
    main()
