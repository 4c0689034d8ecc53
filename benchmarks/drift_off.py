"""Speed of the drift-off circles (prints figures; asserts nothing).

Drift-off (and, with ``--mode drive``, drive-off) from the well centre along 36 headings on
the operational 2000 m case, its 10 m mesh, one core (BLAS threads pinned to 1 and the
process pinned to one CPU where the OS allows): the static grid along each heading (the
riser's force on the vessel and every check, computed once) and the RK4 integration of
all headings at once. Reports the median of ``--runs`` with wall and CPU time, static
solves and Newton iterations. Target: <= 10 s.
Run: ``.venv/bin/python benchmarks/drift_off.py [--runs 3] [--mode drift|drive]``.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

from drillriser_ros.assessments import operability as op  # noqa: E402
from drillriser_ros.assessments import vessel_drift as vd  # noqa: E402
from drillriser_ros.assessments.limits import Limits  # noqa: E402
from drillriser_ros.engine.twin import Twin  # noqa: E402
from drillriser_ros.io.case_file import load_case  # noqa: E402

CASE = Path(__file__).resolve().parents[1] / "config" / "cases" / \
    "deepwater_2000m_operational.yaml"
#: Target wall time of the 36-heading circles on one core [s].
TARGET = 10.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--runs", type=int, default=3, help="circles (median reported)")
    ap.add_argument("--headings", type=int, default=36)
    ap.add_argument("--mode", choices=vd.MODES, default="drift")
    args = ap.parse_args()
    if hasattr(os, "sched_setaffinity"):
        try:
            os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
        except OSError:
            pass
    case = load_case(CASE)
    settings = op.Operability(headings=args.headings)
    t0 = time.perf_counter()
    twin = Twin(case)
    build = time.perf_counter() - t0
    vd.drift_circle(twin, Limits(), op.Operability(headings=4), mode=args.mode)  # warm-up
    walls, cpus = [], []
    circle = None
    for _ in range(args.runs):
        w0, c0 = time.perf_counter(), time.process_time()
        circle = vd.drift_circle(twin, Limits(), settings, mode=args.mode)
        walls.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
    assert circle is not None
    wall = statistics.median(walls)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"drift-off circles ({args.mode}), {args.headings} headings, operational case "
          f"({twin.structure.nodes} node levels), one core, load average {load:.1f}:")
    print(f"  wall {wall:.2f} s (median of {args.runs}: "
          f"{', '.join(f'{w:.2f}' for w in walls)}), CPU {statistics.median(cpus):.2f} s; "
          f"target <= {TARGET:g} s: {'met' if wall <= TARGET else 'NOT met'}")
    print(f"  static grid {circle.grid_seconds:.2f} s ({circle.solves} solves, "
          f"{circle.iterations / max(circle.solves, 1):.1f} Newton iterations each), "
          f"integration {circle.integration_seconds:.2f} s "
          f"({circle.runs[0].time.size} steps of {circle.time_step:g} s at most); "
          f"twin build {build:.2f} s (not counted)")
    worst = circle.worst()
    print(f"  earliest POD {worst.pod_time:.1f} s at {worst.pod_offset:.1f} m "
          f"({worst.governing}, heading {worst.heading * 180 / 3.141592653589793:.0f} deg)")


if __name__ == "__main__":
    main()
