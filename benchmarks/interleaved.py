"""One engine switch on and off, measured side by side in one process (prints figures;
asserts nothing).

On a shared or virtual machine the speed of one process against the next moves by more than
a few per cent from minute to minute, so two runs in turn cannot resolve a change of that
size. This builds two twins of the same code in one process that differ in one switch of the
whole structure's integrator or of the twin, takes both through the same real-sea cell of
``envelope.py`` from a resync (the paper 2000 m case unless ``--case``), and steps them in
alternate chunks of ``--chunk`` seconds of model time (the order of the pair swapped every
chunk), summing each twin's thread CPU time. The two then meet the same phases of the
machine, and the ratio of their times is the switch's effect. The counts of each (substeps
and Newton iterations a step, CPU time a substep, dofs redone per partial factorisation) say
whether the two integrate the same steps or merely nearby ones: a rattle meets a different
round-off, and over a minute its substeps can differ by several per cent, so the CPU time a
substep is the steadier comparison there, and a longer run (``--seconds 300``) the fairer one.

Switches (``--switch``): ``twisted_order`` (the pair's and the drillstring's twisted dof
orders), ``split_factors`` (the pipe-by-pipe factors of the whole structure),
``partial_refactor`` (refactorising only the stretch a contact change reaches),
``multirate`` (multi-rate steps) and ``contraction_stop`` (the Newton iteration's stop after
one correction on the contraction of the step before, in every integrator). Run:
``.venv/bin/python benchmarks/interleaved.py [--switch twisted_order]
[--case config/cases/paper_2000m.yaml] [--current 0.5] [--angle 0] [--seconds 300]
[--chunk 2]``.
"""

from __future__ import annotations

import argparse
import time

from envelope import add_real_sea_arguments, real_sea

from drillriser_ros.engine.twin import Twin, warm_up_kernels
from drillriser_ros.io.case_file import load_case

#: Where each switch lives: on the whole structure's integrator or on the twin itself.
#: ``integrators``: on every integrator of the twin (the whole structure's and the multi-rate
#: steps' coarse step and fine regions).
SWITCHES = {"twisted_order": "integrator", "split_factors": "integrator",
            "partial_refactor": "integrator", "multirate": "twin",
            "contraction_stop": "integrators"}


def _twin(case, sea, switch: str, on: bool) -> Twin:
    twin = Twin(case)
    where = SWITCHES[switch]
    owners = {"integrator": [twin.integrator], "twin": [twin],
              "integrators": twin._dynamics.integrators()}[where]
    for owner in owners:
        setattr(owner, switch, on)
    sea.resync(twin)
    twin.prepare_steps()
    return twin


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--switch", choices=sorted(SWITCHES), default="twisted_order")
    add_real_sea_arguments(ap)
    ap.add_argument("--seconds", type=float, default=60.0,
                    help="model time each twin steps [s] (the envelope's cells: 300)")
    ap.add_argument("--chunk", type=float, default=2.0,
                    help="model time of each turn [s]")
    args = ap.parse_args()
    if args.seconds <= 0 or args.chunk <= 0:
        ap.error("--seconds and --chunk must be positive")
    case = load_case(args.case)
    dt = case.time.step
    warm_up_kernels(case)
    sea = real_sea(case.water_depth, args.surge, args.period, args.current, args.angle)
    runs = []
    for on in (True, False):
        twin = _twin(case, sea, args.switch, on)
        runs.append({"name": f"{args.switch} {'on' if on else 'off'}", "twin": twin,
                     "start": twin.time, "cpu": 0.0, "sub": 0, "its": 0})
    steps = int(round(args.seconds / dt))
    per = max(1, int(round(args.chunk / dt)))
    done = 0
    turn = 0
    while done < steps:
        k = min(per, steps - done)
        for run in runs if turn % 2 == 0 else runs[::-1]:
            twin, t0 = run["twin"], run["start"]
            c0 = time.thread_time()
            for _ in range(k):
                twin.set_inputs(vessel_offset=sea.target(twin.time - t0))
                twin.step()
                run["sub"] += twin.last_substeps
                run["its"] += twin.last_iterations
            run["cpu"] += time.thread_time() - c0
        done += k
        turn += 1
    model = steps * dt
    print(f"{args.case} ({case.water_depth:g} m), surge {args.surge:g} m / {args.period:g} s, "
          f"current {args.current:g} m/s at {args.angle:g} deg, {model:g} s from a resync in "
          f"turns of {per * dt:g} s")
    for run in runs:
        count, dofs = run["twin"].integrator.partial_factorizations
        print(f"  {run['name']:22s} {model / run['cpu']:7.1f}x per CPU second   substeps "
              f"{run['sub'] / steps:5.2f}  iterations {run['its'] / steps:5.2f}  "
              f"{run['cpu'] / max(run['sub'], 1) * 1e6:5.0f} us a substep  "
              f"dofs per partial LU {dofs / max(count, 1):5.0f}")
    print(f"  off / on CPU time: {runs[1]['cpu'] / runs[0]['cpu']:.3f}")


if __name__ == "__main__":
    main()
