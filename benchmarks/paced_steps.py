"""The same engine steps back to back and paced at real time (prints figures; asserts nothing).

A live twin steps once per step of the clock (0.1 s for the paper case) and waits in
between; a replay or a benchmark steps back to back. This runs the node benchmark's demo
feed (``drillriser feed``'s synthetic vessel drift and sea state: paper 2000 m case, 10 Hz
offsets, 1 Hz sea state, from a resync) through the public ``Twin`` API both ways, the same
steps from the same start, and prints the thread CPU time of ``Twin.step`` per step:

* ``back to back``: one step after the other (what ``step_rate.py`` and the envelope see);
* ``paced, sleeping``: each step started on the real-time schedule, the thread asleep in
  between (what the node's engine thread does);
* ``paced, busy``: the same schedule spent in a pure-Python busy loop instead of asleep;
* ``paced, latency``: asleep, with a CPU wake-up latency request held for the run
  (``--cpu-latency US``, what the node's ``solver.cpu_latency_us`` makes; only with that
  option, and it needs write access to /dev/cpu_dma_latency).

The runs alternate, ``--rounds`` times, and each checks that its final state is the first
run's to the bit (the same steps, or the comparison would mean nothing). The ratio of paced
to back-to-back CPU is what pacing alone costs the engine on this machine, and so a ceiling
on the live node's compute speed (``node_latency.py``) that no per-step work of the node
sets. Run: ``.venv/bin/python benchmarks/paced_steps.py --seconds 30 --rounds 2
[--cpu-latency 0]``.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from drillriser_ros.engine.twin import Twin, warm_up_kernels
from drillriser_ros.io.case_file import load_case
from drillriser_ros.monitors.cpu_latency import CpuLatencyRequest
from drillriser_ros.ros.feed import FeedScenario

MODES = ("back to back", "paced, sleeping", "paced, busy", "paced, latency")


def _run(case, scenario: FeedScenario, steps: int, mode: str) -> tuple[float, np.ndarray]:
    """(thread CPU time of Twin.step per step [s], final displacement vector)."""
    dt = case.time.step
    twin = Twin(case)
    twin.set_inputs(vessel_offset=scenario.offset(0.0), wave=scenario.wave(0.0),
                    current_velocity=scenario.current(0.0), wind_velocity=scenario.wind(0.0))
    twin.resync()
    twin.prepare_steps()
    cpu = 0.0
    start = time.perf_counter()
    for k in range(steps):
        t = (k + 1) * dt
        kw = {"vessel_offset": scenario.offset(t)}
        if k % 10 == 0:  # the feed's 1 Hz sea state
            kw.update(wave=scenario.wave(t), current_velocity=scenario.current(t),
                      wind_velocity=scenario.wind(t))
        twin.set_inputs(**kw)
        c0 = time.thread_time()
        twin.step(dt)
        cpu += time.thread_time() - c0
        if mode != MODES[0]:
            due = start + (k + 1) * dt
            if mode in (MODES[1], MODES[3]):
                time.sleep(max(0.0, due - time.perf_counter()))
            else:
                while time.perf_counter() < due:
                    pass
    return cpu / steps, twin.state.u.copy()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=30.0, help="model time per run [s]")
    ap.add_argument("--rounds", type=int, default=2, help="alternated rounds of the modes")
    ap.add_argument("--cpu-latency", type=int, default=-1, metavar="US",
                    help="also run paced asleep while holding a CPU wake-up latency request "
                         "of US microseconds (-1, the default: not)")
    args = ap.parse_args()
    modes = MODES if args.cpu_latency >= 0 else MODES[:3]
    request = CpuLatencyRequest(args.cpu_latency)
    if request.asked:  # refused: say so before any run, not after them
        problem = request.open()
        request.close()
        if problem is not None:
            raise SystemExit(f"paced_steps: --cpu-latency {args.cpu_latency}: {problem}")
    case = load_case(None)
    scenario = FeedScenario()
    steps = int(round(args.seconds / case.time.step))
    print(f"paced_steps: case '{case.name}', demo feed, {steps} steps of {case.time.step:g} s "
          f"from a resync; kernels ready in {warm_up_kernels(case):.2f} s", flush=True)
    cpu: dict[str, list[float]] = {m: [] for m in modes}
    first = None
    for r in range(args.rounds):
        for mode in modes:
            if mode == MODES[3]:
                with request:
                    per_step, u = _run(case, scenario, steps, mode)
            else:
                per_step, u = _run(case, scenario, steps, mode)
            if first is None:
                first = u
            same = bool(np.array_equal(u, first))
            cpu[mode].append(per_step)
            print(f"  round {r + 1}, {mode:15s}: Twin.step CPU {1e3 * per_step:.3f} ms a step "
                  f"({case.time.step / per_step:.0f}x real time)"
                  + ("" if same else "  [final state differs from the first run]"),
                  flush=True)
    base = statistics.median(cpu[MODES[0]])
    for mode in modes:
        m = statistics.median(cpu[mode])
        print(f"{mode:15s}: median {1e3 * m:.3f} ms a step, {case.time.step / m:.0f}x, "
              f"{m / base:.2f} of back to back")


if __name__ == "__main__":
    main()
