"""Speed of the engine on the paper's coupled 2000 m case (prints figures; asserts nothing).

Real-time factor = simulated seconds per wall second of ``Twin.step`` at the default mesh and
time step, with waves, current, vessel offset and contact active (a static start at the
offset: the steady headline case; benchmarks/envelope.py measures the hard ones); plus the
time of one static solve and one 20-mode modal analysis, and the riser alone drifting to
7.5 % of the depth. ``--repeat N`` runs the timed part N times and prints the median. Run:
``.venv/bin/python benchmarks/step_rate.py --repeat 5``.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from drillriser_ros.engine import Twin
from drillriser_ros.engine.modal import modal_analysis
from drillriser_ros.io.case_file import load_case


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seconds", type=float, default=180.0, help="simulated time [s]")
    ap.add_argument("--offset", type=float, default=20.0, help="vessel offset east [m]")
    ap.add_argument("--repeat", type=int, default=1, help="timed runs (median printed)")
    args = ap.parse_args()
    case = load_case(None, {"vessel.offset_x": args.offset})
    n_el = int(case.water_depth / case.mesh.element_length)

    t0 = time.perf_counter()
    twin = Twin(case)
    t_static = time.perf_counter() - t0
    statics = []
    for _ in range(5):
        t0 = time.perf_counter()
        Twin(case)
        statics.append(time.perf_counter() - t0)

    dt = case.time.step
    ramp_steps = int(case.environment.wave.ramp_time / dt)
    for _ in range(ramp_steps):  # get the waves fully on before timing
        twin.step()
    steps = int(args.seconds / dt)
    iters = 0
    lat = []
    rtfs = []
    saved = twin.save_state()
    for _ in range(max(1, args.repeat)):
        twin.restore_state(saved)
        t_start = time.perf_counter()
        for _ in range(steps):
            t0 = time.perf_counter()
            iters += twin.step().iterations
            lat.append(time.perf_counter() - t0)
        wall = time.perf_counter() - t_start
        rtfs.append(steps * dt / wall)
    runs = max(1, args.repeat)
    snap = twin.snapshot()

    modal = []
    for _ in range(3):
        t0 = time.perf_counter()
        modal_analysis(case, 20)
        modal.append(time.perf_counter() - t0)

    lat.sort()
    print(f"case: {case.name}, {n_el} elements per pipe, {twin.structure.ndof} dofs, "
          f"dt = {dt} s, offset {args.offset} m, contact units closed: "
          f"{int((snap.contact_force > 0).sum())}")
    print(f"real-time factor: median {statistics.median(rtfs):.0f} of {runs} runs "
          f"({', '.join(f'{r:.0f}' for r in sorted(rtfs))}; {steps} steps each; "
          f"{iters / (steps * runs):.2f} Newton iterations/step, "
          f"{twin.integrator.factorizations} LU factorisations)")
    print(f"step latency: p50 {1e3 * lat[len(lat) // 2]:.2f} ms, "
          f"p99 {1e3 * lat[int(0.99 * len(lat))]:.2f} ms")
    print(f"static solve (Twin construction incl. assembly): median "
          f"{statistics.median(statics):.3f} s (first {t_static:.3f} s)")
    # the solve alone, from straight (what Twin construction does after assembling)
    presc = twin._prescribed0(twin.offset_target.copy())
    alone = []
    for _ in range(5):
        t0 = time.perf_counter()
        twin.integrator.static(np.zeros(twin.structure.ndof), presc, twin.sea.current)
        alone.append(time.perf_counter() - t0)
    print(f"static solve alone, from straight: median {1e3 * statistics.median(alone):.1f} ms")
    print(f"modal analysis, 20 modes (incl. static solve): median {statistics.median(modal):.3f} s")
    # warm-started static solves (what resync and the watch circle do)
    warm = []
    for k in range(5):
        twin.set_inputs(vessel_offset=(args.offset + 2.0 * (k + 1), 0.0))
        t0 = time.perf_counter()
        twin.resync()
        warm.append(time.perf_counter() - t0)
    print(f"static solve warm-started from the last state (Twin.resync, offset +2 m): median "
          f"{1e3 * statistics.median(warm):.1f} ms")
    riser = Twin(load_case(None, {"drillstring.enabled": False}))
    riser.step()  # the riser-only kernels' first call (compile or cache load) is not timed
    riser.resync()
    start = riser.save_state()
    n_r = int(120.0 / dt)
    rtf_r = []
    for _ in range(max(1, args.repeat)):
        riser.restore_state(start)
        riser.resync()
        riser.set_inputs(vessel_offset=(0.075 * case.water_depth, 0.0))
        t0 = time.perf_counter()
        for _ in range(n_r):
            riser.step()
        rtf_r.append(n_r * dt / (time.perf_counter() - t0))
        riser.set_inputs(vessel_offset=(0.0, 0.0))
    print(f"riser alone, offset step to 7.5 % of depth (drive through the follower), 120 s: "
          f"real-time factor median {statistics.median(rtf_r):.0f} of {len(rtf_r)} runs "
          f"({', '.join(f'{r:.0f}' for r in sorted(rtf_r))})")


if __name__ == "__main__":
    main()
