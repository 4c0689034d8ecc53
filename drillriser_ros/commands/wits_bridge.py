"""``drillriser wits-bridge``: WITS level 0 from the rig's drilling data acquisition -> ROS 2.

    drillriser wits-bridge [--tcp HOST:PORT | --listen HOST:PORT | --serial DEVICE [--baud N]]
                           [--mapping config/wits.yaml] [--units metric|imperial]
                           [--duration S] [--ros-args ...]

Connects to a WITS server (``--tcp``, as rig data acquisition systems serve it), accepts one
sender (``--listen``) or reads a serial line, and publishes ``drilling/hook_load`` [N],
``drilling/weight_on_bit`` [N], ``drilling/rotary_speed`` [rev/min], ``drilling/mud_density``
[kg/m^3] and ``riser/tensioner_load`` [N] (std_msgs/Float64); its input counts go to
``/diagnostics`` as ``drillriser wits-bridge: input`` (docs/rig_integration.md).
"""

from __future__ import annotations

import argparse
import math

from ..errors import UserError
from ..io import links
from ..io.safe_yaml import load_file
from ..io.wits import mapping_from
from .node import init_ros, stop_on_sigterm

NAME = "wits-bridge"
HELP = "bridge WITS level 0 (TCP or serial) to drilling/* and riser/tensioner_load"
ORDER = 44

#: Where ``--tcp`` connects without an address (a WITS server on this host).
DEFAULT_TCP = "127.0.0.1:4000"
#: The usual WITS serial setting (9600 Bd, 8N1).
DEFAULT_BAUD = 9600


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``drillriser wits-bridge``."""
    src = parser.add_mutually_exclusive_group()
    src.add_argument("--tcp", metavar="HOST:PORT", default=None,
                     help=f"connect to a WITS server (default {DEFAULT_TCP})")
    src.add_argument("--listen", metavar="HOST:PORT", default=None,
                     help="accept one WITS sender here instead (bind 127.0.0.1 unless you "
                          "mean to expose the port)")
    src.add_argument("--serial", metavar="DEVICE", default=None,
                     help="read a serial device (/dev/ttyS0) or a pyserial URL")
    parser.add_argument("--baud", type=int, default=DEFAULT_BAUD, metavar="N",
                        help=f"serial baud rate (default {DEFAULT_BAUD})")
    parser.add_argument("--mapping", metavar="FILE", default=None,
                        help="WITS item mapping (default: the shipped config/wits.yaml)")
    parser.add_argument("--units", choices=("metric", "imperial"), default=None,
                        help="the rig's WITS unit setting (default: the mapping's, metric)")
    parser.add_argument("--duration", type=float, default=None, metavar="S",
                        help="stop after S wall-clock seconds (default: until Ctrl-C)")


def run(args: argparse.Namespace) -> int:
    """Bridge until Ctrl-C, shutdown or ``--duration``."""
    if args.duration is not None and not (args.duration > 0 and math.isfinite(args.duration)):
        raise UserError(f"--duration must be a positive number of seconds, got {args.duration}")
    if args.baud <= 0:
        raise UserError(f"--baud must be positive, got {args.baud}")
    data = load_file(args.mapping, "WITS mapping") if args.mapping else {}
    if args.units:
        data = {**(data or {}), "units": args.units}
    mapping = mapping_from(data, args.mapping or "--units")
    try:
        if args.serial:
            source: links.Source = links.SerialSource(args.serial, args.baud)
        elif args.listen:
            source = links.TcpListenSource(*links.parse_endpoint(args.listen))
        else:
            source = links.TcpClientSource(*links.parse_endpoint(args.tcp or DEFAULT_TCP))
    except ValueError as exc:  # the address: the message quotes it
        raise UserError(f"--{'listen' if args.listen else 'tcp'} {exc}") from None
    except OSError as exc:  # the listener's bind
        raise UserError(f"--listen {args.listen}: {exc}") from None
    context = init_ros(list(args.ros_args or []))
    stop_on_sigterm()
    import rclpy  # the ros extra (~0.2 s to import): only when the bridge's node starts
    from rclpy.executors import ExternalShutdownException

    from ..ros.bridges import WitsBridgeNode
    from ..ros.node import spin

    node = None
    try:
        node = WitsBridgeNode(source, mapping, context=context)
        node.start()
        items = ", ".join(f"{i.code} {i.name} [{i.unit}]" for i in mapping.items.values())
        print(f"drillriser wits-bridge: reading {source.describe()} ({mapping.units}: {items}) "
              f"(domain {context.get_domain_id()})", flush=True)
        try:
            spin(node, args.duration)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        c = node.reader.counts
        link = source.counts
        print(f"drillriser wits-bridge: {c.lines} lines, {c.frames} frames "
              f"({c.unterminated_frames} without end), values {dict(c.items) or 'none'}, "
              f"rejected {dict(c.rejected) or 'none'}; connects {link.connects}, "
              f"failures {link.failures}; {node.published} messages published")
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
    return 0
