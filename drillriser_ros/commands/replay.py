"""``drillriser replay IN.mcap --out OUT.mcap``: drive the twin through a recording's inputs.

Reads ``vessel/offset``, ``sea_state/wave``, ``sea_state/current``,
``sea_state/current_profile`` and ``sea_state/wind`` from any ros2-profile MCAP (ours or
``ros2 bag record``'s), steps the engine through them at their recorded times and writes the
live node's outputs to OUT (see :mod:`drillriser_ros.replay`). The case is ``--case``, else the
case stored in IN, else the paper's 2000 m case; ``--set`` changes it (what-if). ``--publish``
instead plays IN's inputs onto live ROS topics with their recorded QoS.
"""

from __future__ import annotations

import argparse
import sys
import time

from ..case.checks import case_from_dict
from ..case.schema import ConfigError, set_dotted
from ..errors import UserError
from ..io import safe_yaml
from ..io.case_file import load_case
from ..io.progress import ProgressBar
from . import common

NAME = "replay"
HELP = "replay a recording (MCAP) through the twin offline, or onto live topics (--publish)"
ORDER = 60
#: Off a terminal, one progress line on stderr every this many seconds [s].
PROGRESS_LOG_INTERVAL = 10.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``drillriser replay``."""
    parser.add_argument("input", metavar="IN.mcap", help="recording to replay")
    parser.add_argument("--out", metavar="OUT.mcap",
                        help="output recording (required unless --publish)")
    parser.add_argument("--rate", type=float, default=0.0, metavar="R",
                        help="model seconds per wall second: 0 = as fast as possible "
                             "(default), 1 = real time")
    parser.add_argument("--case", metavar="CASE.yaml",
                        help="case file (default: the case stored in IN, else the paper's "
                             "2000 m case)")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE",
                        help="override one case value (what-if), e.g. "
                             "--set riser.top_tension_ratio=1.4 (repeatable)")
    parser.add_argument("--duration", type=float, metavar="S",
                        help="replay only the first S seconds of the recording")
    parser.add_argument("--publish-rate", type=float, default=10.0, metavar="HZ",
                        help="output rate of the node's topics [Hz] (default 10, as the node)")
    parser.add_argument("--no-markers", action="store_true",
                        help="leave out riser/markers (the most expensive output)")
    parser.add_argument("--compression", choices=("zstd", "lz4", "none"), default="zstd",
                        help="chunk compression of OUT (default zstd)")
    parser.add_argument("--in-process", action="store_true",
                        help="step the twin in this process (default: a second process for "
                             "replays of 3000 steps or more on two or more cores; same "
                             "output)")
    parser.add_argument("--publish", action="store_true",
                        help="play IN onto live ROS topics at the recorded rate instead "
                             "(like ros2 bag play; --rate scales the speed)")
    parser.add_argument("--wait-subscribers", type=float, default=0.0, metavar="S",
                        help="with --publish: wait up to S seconds for a subscriber on every "
                             "topic before playing")
    parser.add_argument("--all-topics", action="store_true",
                        help="with --publish: play every topic, not only the inputs")


def _case(args: argparse.Namespace, stored_yaml: str | None):
    overrides = common.checked_overrides(args.overrides)
    if args.case is not None or stored_yaml is None:
        return load_case(args.case, overrides), (args.case or "paper_2000m (default)")
    data = safe_yaml.loads(stored_yaml, f"case stored in {args.input}") or {}
    if not isinstance(data, dict):
        raise ConfigError(f"case stored in {args.input}: not a mapping of keys")
    for key, value in overrides.items():
        set_dotted(data, key, value)
    try:
        return case_from_dict(data), "the case stored in the recording"
    except ConfigError as exc:
        raise ConfigError(f"case stored in {args.input}: {exc}") from None


def _publish(args: argparse.Namespace) -> int:
    # rclpy and the ROS playback: ~0.15 s to import, so only with --publish
    import rclpy

    from ..ros.playback import publish

    rate = args.rate if args.rate > 0 else 1.0
    rclpy.init(args=list(args.ros_args) or None)
    try:
        start = time.perf_counter()
        counts = publish(args.input, rate=rate, all_topics=args.all_topics,
                         wait_subscribers=args.wait_subscribers)
    except KeyboardInterrupt:
        print("replay --publish: interrupted", file=sys.stderr)
        return 130
    finally:
        rclpy.try_shutdown()
    total = sum(counts.values())
    print(f"replay --publish: {total} messages on {len(counts)} topics in "
          f"{time.perf_counter() - start:.1f} s: "
          + ", ".join(f"{t} {n}" for t, n in sorted(counts.items())))
    return 0


def run(args: argparse.Namespace) -> int:
    """Replay IN through the twin into OUT (or onto live topics with --publish)."""
    # the MCAP reader and the replay: ~0.07 s to import, so only when a recording is replayed
    from ..io.mcap.read import McapReadError
    from ..replay import ReplaySettings, load_recording, replay

    if args.rate < 0:
        raise UserError("--rate must be >= 0")
    if args.publish:
        return _publish(args)
    if not args.out:
        raise UserError("--out OUT.mcap is required (or use --publish)")
    try:
        rec = load_recording(args.input)
    except McapReadError as exc:
        raise UserError(str(exc)) from None
    case, source = _case(args, rec.case_yaml)
    if not rec.complete:
        print(f"replay: {args.input} is incomplete: {rec.loss_report}; replaying the "
              f"{rec.duration:.1f} s that could be read", file=sys.stderr)
    for topic, why in sorted(rec.ignored.items()):
        if why != "not an input topic":
            print(f"replay: ignoring {topic}: {why}", file=sys.stderr)
    counts = rec.counts()
    print(f"replay: {args.input}: {rec.duration:.1f} s, inputs "
          + ", ".join(f"{n} {c}" for n, c in counts.items()) + f"; case {case.name} from "
          f"{source}", file=sys.stderr)
    if not rec.events:
        print("replay: warning: no input messages; the case values are held throughout",
              file=sys.stderr)
    settings = ReplaySettings(rate=args.rate, publish_rate=args.publish_rate,
                              markers=not args.no_markers, duration=args.duration,
                              compression=args.compression,
                              engine_process=False if args.in_process else None)
    bar = ProgressBar(case.time.step, label=NAME, log_interval=PROGRESS_LOG_INTERVAL)
    try:
        result = replay(rec, case, args.out, settings, progress=bar)
    except common.ENGINE_FAILURES as exc:  # e.g. no static equilibrium at the start
        return common.engine_failure(NAME, exc)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    finally:
        bar.close()
    outs = ", ".join(f"{t} {n}" for t, n in sorted(result.written.items()))
    print(f"replay: {result.steps} steps, {result.model_time:.1f} s of model time in "
          f"{result.wall_time:.1f} s ({result.speedup:.1f}x real time); inputs applied "
          f"{result.inputs_applied}, rejected {result.inputs_rejected}; step failures "
          f"{result.failures}; wrote {args.out}: {outs}")
    print(f"replay: CPU time {result.cpu_time:.1f} s: {result.breakdown()}", file=sys.stderr)
    if result.loss_report:
        print(f"replay: lost from the input: {result.loss_report}", file=sys.stderr)
    return 1 if result.failures else 0
