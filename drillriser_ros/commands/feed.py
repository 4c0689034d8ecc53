"""``drillriser feed``: publish a synthetic rig feed (vessel drift, sea state, current, wind).

    drillriser feed [--duration S] [--water-depth M] [--ros-args ...]

Run it next to ``drillriser node`` to see the twin follow a drifting vessel in a changing sea.
"""

from __future__ import annotations

import argparse
import math

from ..errors import UserError
from .node import init_ros, stop_on_sigterm

NAME = "feed"
HELP = "publish a synthetic rig feed for the live twin (demo)"
ORDER = 41


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``drillriser feed``."""
    parser.add_argument("--duration", type=float, default=None, metavar="S",
                        help="stop after S wall-clock seconds (default: until Ctrl-C)")
    parser.add_argument("--water-depth", type=float, default=2000.0, metavar="M",
                        help="water depth the offsets are scaled to [m] (default 2000)")


def run(args: argparse.Namespace) -> int:
    """Publish until Ctrl-C, shutdown or ``--duration``."""
    for name in ("duration", "water_depth"):
        v = getattr(args, name)
        if v is not None and not (v > 0 and math.isfinite(v)):
            raise UserError(f"--{name.replace('_', '-')} must be a positive number, got {v}")
    context = init_ros(list(args.ros_args or []))
    stop_on_sigterm()
    # rclpy and the ROS feed node: ~0.15 s to import, so only when the feed runs
    import rclpy
    from rclpy.executors import ExternalShutdownException

    from ..ros.feed import FeedNode, FeedScenario
    from ..ros.node import spin

    node = None
    try:
        node = FeedNode(FeedScenario(water_depth=args.water_depth), context=context)
        print(f"drillriser feed: publishing vessel/offset, sea_state/wave, sea_state/current, "
              f"sea_state/wind (domain {context.get_domain_id()})", flush=True)
        try:
            spin(node, args.duration)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        print(f"drillriser feed: {node.published} messages published")
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
    return 0
