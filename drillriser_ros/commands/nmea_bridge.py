"""``drillriser nmea-bridge``: NMEA 0183 from GNSS receivers and gyro compasses -> ROS 2.

    drillriser nmea-bridge [--udp HOST:PORT | --serial DEVICE [--baud N]] [--uere Q=M ...]
                           [--heading-sigma DEG] [--duration S] [--ros-args ...]

Reads GGA / GNS (position, fix quality, satellites, HDOP), HDT (true heading) and VTG
(course and speed), checksums required, and publishes ``vessel/fix`` (sensor_msgs/NavSatFix)
and ``vessel/imu`` (sensor_msgs/Imu, the heading as an ENU orientation); its input counts go
to ``/diagnostics`` as ``drillriser nmea-bridge: input``. UDP listens on 127.0.0.1:10110
unless told otherwise (docs/rig_integration.md).
"""

from __future__ import annotations

import argparse
import math

from ..errors import UserError
from ..io import links
from .node import init_ros, stop_on_sigterm

NAME = "nmea-bridge"
HELP = "bridge NMEA 0183 (GGA, GNS, HDT, VTG over UDP or serial) to vessel/fix and vessel/imu"
ORDER = 43

#: The usual NMEA-over-UDP port (IEC 61162-450 practice; OpenCPN, Signal K).
DEFAULT_UDP = "127.0.0.1:10110"
#: NMEA 0183 baud rate (IEC 61162-1: 4800 Bd; "high speed" 61162-2 devices use 38400).
DEFAULT_BAUD = 4800


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``drillriser nmea-bridge``."""
    src = parser.add_mutually_exclusive_group()
    src.add_argument("--udp", metavar="HOST:PORT", default=None,
                     help=f"listen for NMEA datagrams here (default {DEFAULT_UDP}; another "
                          f"address than 127.0.0.1 exposes the port to that network)")
    src.add_argument("--serial", metavar="DEVICE", default=None,
                     help="read a serial device (/dev/ttyUSB0) or a pyserial URL "
                          "(socket://HOST:PORT)")
    parser.add_argument("--baud", type=int, default=DEFAULT_BAUD, metavar="N",
                        help=f"serial baud rate (default {DEFAULT_BAUD})")
    parser.add_argument("--uere", action="append", default=[], metavar="Q=M",
                        help="user equivalent range error [m, 1 sigma] for fix quality Q "
                             "(defaults 1=4.0 2=0.1 4=0.02 5=4.0 9=3.0, nmea_navsat_driver's)")
    parser.add_argument("--heading-sigma", type=float, default=None, metavar="DEG",
                        help="heading accuracy, 1 sigma [deg] (default 0.75)")
    parser.add_argument("--duration", type=float, default=None, metavar="S",
                        help="stop after S wall-clock seconds (default: until Ctrl-C)")


def uere_table(items: list[str]) -> dict[int, float]:
    """The UERE table with ``Q=M`` overrides."""
    # the message conversions import the ROS message packages (the ros extra)
    from ..messages.rig import DEFAULT_UERE

    table = dict(DEFAULT_UERE)
    for item in items:
        q, sep, m = item.partition("=")
        try:
            quality, metres = int(q), float(m)
        except ValueError:
            raise UserError(f"--uere {item!r}: expected Q=M, e.g. --uere 1=2.5") from None
        if not sep or not 0 <= quality <= 9 or not (metres > 0 and math.isfinite(metres)):
            raise UserError(f"--uere {item!r}: fix quality 0-9 and a positive UERE [m]")
        table[quality] = metres
    return table


def run(args: argparse.Namespace) -> int:
    """Bridge until Ctrl-C, shutdown or ``--duration``."""
    if args.duration is not None and not (args.duration > 0 and math.isfinite(args.duration)):
        raise UserError(f"--duration must be a positive number of seconds, got {args.duration}")
    if args.heading_sigma is not None and not (args.heading_sigma > 0
                                               and math.isfinite(args.heading_sigma)):
        raise UserError(f"--heading-sigma must be a positive angle [deg], got "
                        f"{args.heading_sigma}")
    if args.baud <= 0:
        raise UserError(f"--baud must be positive, got {args.baud}")
    uere = uere_table(args.uere)
    if args.serial:
        source: links.Source = links.SerialSource(args.serial, args.baud)
    else:
        try:
            host, port = links.parse_endpoint(args.udp or DEFAULT_UDP)
            source = links.UdpSource(host, port)
        except ValueError as exc:  # the address: the message quotes it
            raise UserError(f"--udp {exc}") from None
        except OSError as exc:  # the bind
            raise UserError(f"--udp {args.udp or DEFAULT_UDP}: {exc}") from None
    context = init_ros(list(args.ros_args or []))
    stop_on_sigterm()
    import rclpy  # the ros extra (~0.2 s to import): only when the bridge's node starts
    from rclpy.executors import ExternalShutdownException

    from ..messages.rig import DEFAULT_HEADING_SIGMA_DEG
    from ..ros.bridges import NmeaBridgeNode
    from ..ros.node import spin

    node = None
    try:
        node = NmeaBridgeNode(source, uere=uere, context=context,
                              heading_sigma_deg=args.heading_sigma or DEFAULT_HEADING_SIGMA_DEG)
        node.start()
        print(f"drillriser nmea-bridge: reading {source.describe()}, publishing vessel/fix, "
              f"vessel/imu (domain {context.get_domain_id()})", flush=True)
        try:
            spin(node, args.duration)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        c = node.reader.counts
        print(f"drillriser nmea-bridge: {c.lines} lines, accepted "
              f"{dict(c.accepted) or 'none'}, unused {dict(c.unused) or 'none'}, rejected "
              f"{dict(c.rejected) or 'none'}, events {dict(c.events) or 'none'}; "
              f"{node.published} messages published")
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
    return 0
