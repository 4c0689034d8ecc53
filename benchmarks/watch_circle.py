"""Speed of one watch circle (prints figures; asserts nothing).

One full circle of 36 headings and both modes (drilling and connected non-drilling) plus
the tension advisory, on the operational 2000 m case, one core (BLAS threads pinned to 1
and the process pinned to one CPU where the OS allows), for the case's 10 m mesh and the
coarse-mesh option (``operability.element_length``). Reports the median of ``--runs``.
With ``--node SECONDS`` it also runs the live node (operational case, synthetic feed, wall
clock) twice, without and with the watch circle (recomputed every 10 s: thresholds 0),
and prints the step latency of both runs (the circle runs in its own niced process).
Run: ``.venv/bin/python benchmarks/watch_circle.py [--node 30]``.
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
from drillriser_ros.assessments import tension_advice as ta  # noqa: E402
from drillriser_ros.assessments.limits import Limits  # noqa: E402
from drillriser_ros.engine.twin import Twin  # noqa: E402
from drillriser_ros.io.case_file import load_case  # noqa: E402

CASE = Path(__file__).resolve().parents[1] / "config" / "cases" / \
    "deepwater_2000m_operational.yaml"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--runs", type=int, default=3, help="circles per mesh (median reported)")
    ap.add_argument("--headings", type=int, default=36)
    ap.add_argument("--coarse", type=float, default=20.0,
                    help="element length of the coarse option [m]")
    ap.add_argument("--node", type=float, default=0.0, metavar="SECONDS",
                    help="also run the live node this long without and with the circle")
    args = ap.parse_args()
    if args.node > 0:
        for enabled in (False, True):
            node_run(args.node, enabled)
    if hasattr(os, "sched_setaffinity"):
        try:
            os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
        except OSError:
            pass
    base = load_case(CASE)
    for label, el in (("case mesh", 0.0), ("coarse option", args.coarse)):
        settings = op.Operability(headings=args.headings, element_length=el)
        case = op.circle_case(base, settings)
        t0 = time.perf_counter()
        twin = Twin(case)
        t_build = time.perf_counter() - t0
        times, adv, cpu = [], [], []
        circle = None
        for _ in range(args.runs):
            c0 = time.process_time()
            circle = op.watch_circle(twin, Limits(), settings)
            cpu.append(time.process_time() - c0)
            times.append(circle.seconds)
            adv.append(ta.tension_advice(twin, Limits(), settings, (30.0, 0.0), 2.0).seconds)
        assert circle is not None
        med = statistics.median(times)
        print(f"{label}: {twin.structure.nodes} node levels, {args.headings} headings x 2 modes: "
              f"circle median {med:.2f} s wall (runs {', '.join(f'{t:.2f}' for t in times)}; "
              f"CPU median {statistics.median(cpu):.2f} s), "
              f"{circle.solves} static solves ({1e3 * med / circle.solves:.1f} ms each, "
              f"{circle.iterations / circle.solves:.1f} Newton iterations), twin build "
              f"{t_build:.2f} s, tension advisory median {statistics.median(adv):.2f} s; "
              f"yellow {circle.drilling.min():.2f}-{circle.drilling.max():.2f} m, red "
              f"{circle.red.min():.2f}-{circle.red.max():.2f} m")


def node_run(seconds: float, enabled: bool) -> None:
    """Run node + feed for ``seconds`` wall seconds; print step latency percentiles."""
    import sys

    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from drillriser_ros.ros.feed import FeedNode
    from drillriser_ros.ros.node import TwinNode

    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(os.environ.get("ROS_DOMAIN_ID", "42")))
    params = [Parameter("case_file", value=str(CASE)),
              Parameter("operability.enabled", value=enabled),
              Parameter("operability.update_period", value=10.0),
              Parameter("operability.current_speed_threshold", value=0.0),
              Parameter("operability.wave_height_threshold", value=0.0)]
    node = TwinNode(context=ctx, parameter_overrides=params)
    feed = FeedNode(context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    ex.add_node(feed)
    t_end = time.monotonic() + seconds
    try:
        while time.monotonic() < t_end:
            ex.spin_once(timeout_sec=0.05)
        s = node.summary()
        wc = node.watch_circle
        circles = wc.manager.circles if wc is not None else 0
        last = wc.manager.circle.seconds if wc is not None and wc.manager.circle else float("nan")
        print(f"node {seconds:g} s, watch circle {'on' if enabled else 'off'}: step p50 "
              f"{s['step_latency_p50_ms']:.1f} ms / p99 {s['step_latency_p99_ms']:.1f} ms, "
              f"real-time factor {s['real_time_factor']:.3f}, {s['overruns']} overruns, "
              f"circles computed {circles} (last {last:.1f} s in the worker)")
    finally:
        ex.shutdown()
        node.destroy_node()
        feed.destroy_node()
        rclpy.shutdown(context=ctx)


if __name__ == "__main__":
    main()
