"""``drillriser feed``: publish a synthetic rig feed (vessel drift, sea state, current, wind).

    drillriser feed [--duration S] [--water-depth M]
                    [--case FILE [--set KEY=VALUE ...]] [--drift-direction DEG --drift-speed M/S]
                    [--heading DEG] [--nmea-udp HOST:PORT [--nmea-rate HZ]]
                    [--wits-serve HOST:PORT] [--true-current SPEED,DIR [--measured-noise DEG]]
                    [--wait-for-twin] [--ros-args ...]

Run it next to ``drillriser node`` to see the twin follow a drifting vessel in a changing sea.
``--case`` takes the water depth, the sea state, the well and the operating point from a case
file; ``--nmea-udp`` sends the vessel position as a GNSS receiver and a gyro compass would
(NMEA 0183 GGA + HDT + VTG over UDP, for ``drillriser nmea-bridge``) instead of publishing
``vessel/offset``; ``--wits-serve`` serves the drilling values as WITS 0 frames over TCP (for
``drillriser wits-bridge --tcp``); ``--true-current`` publishes the flex-joint angles the
riser would show under a hidden surface current on ``riser/measured/joint_states`` (for the
twin's current estimate, docs/assimilation.md). The sea state stays on its ROS topics.
"""

from __future__ import annotations

import argparse
import math

from ..errors import UserError
from ..io import links
from . import common
from .node import init_ros, stop_on_sigterm

NAME = "feed"
HELP = "publish a synthetic rig feed for the live twin (demo)"
ORDER = 41


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``drillriser feed``."""
    parser.add_argument("--duration", type=float, default=None, metavar="S",
                        help="stop after S wall-clock seconds (default: until Ctrl-C)")
    parser.add_argument("--water-depth", type=float, default=None, metavar="M",
                        help="water depth the offsets are scaled to [m] (default 2000, or "
                             "the case's)")
    parser.add_argument("--case", metavar="FILE", default=None,
                        help="take the water depth, sea state, well position, lever arm and "
                             "drilling values from this case file")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE",
                        help="override one value of --case, e.g. --set well.latitude=27.2")
    parser.add_argument("--drift-direction", type=float, default=0.0, metavar="DEG",
                        help="direction of a steady drift [deg counter-clockwise from east] "
                             "(with --case and --drift-speed)")
    parser.add_argument("--drift-speed", type=float, default=0.0, metavar="M/S",
                        help="speed of a steady drift from the case's mean offset [m/s] "
                             "(with --case; default 0: no drift)")
    parser.add_argument("--heading", type=float, default=270.0, metavar="DEG",
                        help="vessel true heading [deg clockwise from north] of the NMEA "
                             "sentences (default 270)")
    parser.add_argument("--nmea-udp", metavar="HOST:PORT", default=None,
                        help="send the vessel position as NMEA 0183 (GGA, HDT, VTG) datagrams "
                             "here, e.g. 127.0.0.1:10110, instead of publishing vessel/offset "
                             "(needs --case with well.latitude and well.longitude)")
    parser.add_argument("--nmea-rate", type=float, default=5.0, metavar="HZ",
                        help="NMEA epochs per second, 1-10 (default 5)")
    parser.add_argument("--wits-serve", metavar="HOST:PORT", default=None,
                        help="serve WITS 0 frames (hook load, weight on bit, rotary speed, "
                             "mud density, tensioner load; config/wits.yaml) once a second "
                             "to TCP clients here, e.g. 127.0.0.1:4000 (needs --case)")
    parser.add_argument("--true-current", metavar="SPEED,DIR", default=None,
                        help="publish riser/measured/joint_states at 1 Hz: the static "
                             "flex-joint angles at this hidden surface current [m/s, deg "
                             "counter-clockwise from east, towards], e.g. 0.9,45 (needs "
                             "--case)")
    parser.add_argument("--measured-noise", type=float, default=0.0, metavar="DEG",
                        help="standard deviation of the noise on each measured angle [deg] "
                             "(default 0)")
    parser.add_argument("--wait-for-twin", action="store_true",
                        help="start the scenario's clock only once the twin subscribes to "
                             "sea_state/wave (a slow-starting node sees the scenario from t = 0)")


def _check(args: argparse.Namespace) -> None:
    for name in ("duration", "water_depth"):
        v = getattr(args, name)
        if v is not None and not (v > 0 and math.isfinite(v)):
            raise UserError(f"--{name.replace('_', '-')} must be a positive number, got {v}")
    if not (args.drift_speed >= 0 and math.isfinite(args.drift_speed)):
        raise UserError(f"--drift-speed must be a speed >= 0 [m/s], got {args.drift_speed}")
    for name in ("drift_direction", "heading"):
        v = getattr(args, name)
        if not math.isfinite(v):
            raise UserError(f"--{name.replace('_', '-')} must be an angle [deg], got {v}")
    if not 1.0 <= args.nmea_rate <= 10.0:
        raise UserError(f"--nmea-rate must be 1-10 Hz, got {args.nmea_rate}")
    if not (0.0 <= args.measured_noise <= 5.0):
        raise UserError(f"--measured-noise must be 0-5 deg, got {args.measured_noise}")
    if args.case is None:
        for flag, given in (("--set", args.overrides), ("--drift-speed", args.drift_speed),
                            ("--nmea-udp", args.nmea_udp), ("--wits-serve", args.wits_serve),
                            ("--true-current", args.true_current)):
            if given:
                raise UserError(f"{flag} needs --case (the well, the sea state and the "
                                f"operating point come from it)")
    elif args.water_depth is not None:
        raise UserError("--water-depth and --case: the case gives the water depth")


def true_current(text: str) -> tuple[float, float]:
    """``--true-current SPEED,DIR``: (east, north) [m/s] of SPEED [m/s] towards DIR [deg
    counter-clockwise from east]."""
    parts = text.split(",")
    try:
        speed, direction = (float(p) for p in parts)
    except ValueError:
        raise UserError(f"--true-current {text!r}: expected SPEED,DIR, e.g. 0.9,45") from None
    if not (0.0 <= speed <= 5.0 and math.isfinite(direction)):
        raise UserError(f"--true-current {text!r}: the speed must be 0-5 m/s and the "
                        f"direction finite [deg]")
    r = math.radians(direction)
    return speed * math.cos(r), speed * math.sin(r)


def _endpoint(flag: str, text: str) -> tuple[str, int]:
    try:
        return links.parse_endpoint(text)
    except ValueError as exc:  # the message quotes the address
        raise UserError(f"{flag} {exc}") from None


def run(args: argparse.Namespace) -> int:
    """Publish until Ctrl-C, shutdown or ``--duration``."""
    _check(args)
    case = None
    if args.case is not None:
        case = common.load(argparse.Namespace(case=args.case, overrides=args.overrides))
        if args.nmea_udp and not case.well.is_set:
            raise UserError("--nmea-udp: the case has no well position; give --set "
                            "well.latitude=DEG --set well.longitude=DEG (as to the node)")
    truth = true_current(args.true_current) if args.true_current else None
    nmea_at = _endpoint("--nmea-udp", args.nmea_udp) if args.nmea_udp else None
    wits_at = _endpoint("--wits-serve", args.wits_serve) if args.wits_serve else None
    context = init_ros(list(args.ros_args or []))
    stop_on_sigterm()
    # rclpy and the ROS feed node: ~0.15 s to import, so only when the feed runs
    import rclpy
    from rclpy.executors import ExternalShutdownException

    from ..ros.feed import (
        FeedNode,
        FeedScenario,
        MeasuredAngles,
        NmeaUdpSender,
        RigSetting,
        WitsTcpServer,
    )
    from ..ros.node import spin

    if case is None:
        scenario = FeedScenario(water_depth=args.water_depth or 2000.0)
        rig = None
    else:
        scenario = FeedScenario.for_case(case, args.drift_direction, args.drift_speed,
                                         args.heading)
        rig = RigSetting.for_case(case)
    node = nmea = wits = None
    try:
        nmea = NmeaUdpSender(*nmea_at) if nmea_at else None
        if wits_at:
            try:
                wits = WitsTcpServer(*wits_at)
            except OSError as exc:  # the bind
                raise UserError(f"--wits-serve {args.wits_serve}: {exc}") from None
        measured = (None if truth is None or case is None
                    else MeasuredAngles(case, truth, args.measured_noise))
        node = FeedNode(scenario, rig=rig, nmea=nmea, wits=wits, context=context,
                        wait_for_subscriber=args.wait_for_twin, measured=measured)
        nmea = wits = None  # the node closes them
        topics = ["sea_state/wave", "sea_state/current", "sea_state/wind"]
        if node.nmea is None:
            topics.insert(0, "vessel/offset")
        if measured is not None:
            topics.append(f"riser/measured/joint_states (hidden current {math.hypot(*truth):.2f} "
                          f"m/s towards {math.degrees(math.atan2(truth[1], truth[0])):.0f} deg)")
        print(f"drillriser feed: publishing {', '.join(topics)} (domain "
              f"{context.get_domain_id()})", flush=True)
        if node.nmea is not None:
            print(f"drillriser feed: NMEA GGA, HDT, VTG to {node.nmea.describe()}", flush=True)
        if node.wits is not None:
            print(f"drillriser feed: WITS frames from {node.wits.describe()}", flush=True)
        try:
            spin(node, args.duration)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        print(f"drillriser feed: {node.published} messages published" + _sent(node))
    finally:
        for link in (nmea, wits):
            if link is not None:
                link.close()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
    return 0


def _sent(node: object) -> str:
    parts = []
    nmea, wits = getattr(node, "nmea", None), getattr(node, "wits", None)
    if nmea is not None:
        parts.append(f"{nmea.sent} NMEA epochs sent")
    if wits is not None:
        parts.append(f"{wits.frames} WITS frames served ({wits.connects} client "
                     f"connection(s))")
    return "".join(f", {p}" for p in parts)
