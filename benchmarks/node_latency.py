"""Live-twin latency at the default rate on the paper's 2000 m case (drillstring in).

Runs the ``drillriser`` node, the synthetic feed and a probe subscriber in one process on a
private rclpy Context (loopback, ROS_DOMAIN_ID from the environment) for ``--duration``
wall-clock seconds and prints step and publish latency percentiles, the real-time factor,
and the transport delay of riser/joint_states (header stamp to probe receipt).

    python benchmarks/node_latency.py [--duration 20] [--case FILE]

Figures only: nothing here asserts on time.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=20.0, help="wall seconds [s]")
    parser.add_argument("--case", default="", help="case file (default: paper 2000 m)")
    args = parser.parse_args(argv)
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)

    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from sensor_msgs.msg import JointState

    from drillriser_ros.ros.feed import FeedNode
    from drillriser_ros.ros.node import STATE_QOS, TwinNode

    context = Context()
    rclpy.init(context=context, domain_id=int(os.environ.get("ROS_DOMAIN_ID", "42")))
    node = TwinNode(context=context,
                    parameter_overrides=[Parameter("case_file", value=args.case)])
    feed = FeedNode(context=context)
    probe = rclpy.create_node("drillriser_latency_probe", context=context)
    delays: list[float] = []

    def on_joints(msg: JointState) -> None:
        now = probe.get_clock().now().nanoseconds
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        delays.append((now - stamp) * 1e-9)

    probe.create_subscription(JointState, "riser/joint_states", on_joints, STATE_QOS)
    executor = SingleThreadedExecutor(context=context)
    for n in (node, feed, probe):
        executor.add_node(n)
    print(f"node_latency: case '{node.case.name}', {node.twin.structure.nodes} node levels, "
          f"step {node.dt:g} s, publish rate "
          f"{node.get_parameter('publish_rate').value:g} Hz, {args.duration:g} s wall")
    t_end = time.monotonic() + args.duration
    try:
        while time.monotonic() < t_end:
            executor.spin_once(timeout_sec=0.05)
        s = node.summary()
    finally:
        executor.shutdown()
        for n in (probe, feed, node):
            n.destroy_node()
        rclpy.shutdown(context=context)

    def pct(v: np.ndarray, unit: float = 1e3) -> str:
        if v.size == 0:
            return "n/a"
        p = np.percentile(v, [50, 90, 99]) * unit
        return (f"p50 {p[0]:.2f} / p90 {p[1]:.2f} / p99 {p[2]:.2f} / max {v.max() * unit:.2f}"
                f" ms (n = {v.size})")

    print(f"  model step            {pct(node.step_latency.values())}")
    print(f"  publish tick          {pct(node.publish_latency.values())}")
    print(f"  joint_states delay    {pct(np.asarray(delays))}")
    print(f"  real-time factor      {s['real_time_factor']:.4f} (model s per clock s)")
    print(f"  compute speed         {s['compute_speed']:.1f} x real time "
          f"(model s per wall s spent stepping)")
    print(f"  model time            {s['model_time_s']:.1f} s in {s['steps']} steps, overruns "
          f"{s['overruns']}, shed level {node.shed_level}, failures {s['failures']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
