"""``drillriser node``: run the live twin (ROS 2 node ``drillriser``) until stopped.

    drillriser node [--case FILE] [--set KEY=VALUE ...] [--duration S] [--summary FILE]
                    [--mcap FILE.mcap [--mcap-profile inputs|compact|full]]
                    [--ros-args --params-file config/drillriser.yaml ...]

With no arguments it runs the paper's 2000 m case with the drillstring in. ``--case`` and
``--set`` win over ``case_file`` / ``case_overrides`` from a params file. DDS discovery is
kept on this host unless ROS_AUTOMATIC_DISCOVERY_RANGE says otherwise.
"""

from __future__ import annotations

import argparse
import errno
import json
import math
import os
import signal
import sys
from pathlib import Path
from typing import Any

from ..errors import UserError
from ..io.case_file import dump_case
from ..io.safe_yaml import check_params_files
from . import common

#: ``--mcap-profile`` choices and default, as in io/mcap/log.py (RECORD_PROFILES), which is
#: not imported before --mcap asks for it (a test holds the two equal).
RECORD_PROFILE_NAMES = ("inputs", "compact", "full")
DEFAULT_RECORD_PROFILE = "compact"

NAME = "node"
HELP = "run the live twin as a ROS 2 node (real time, safety alarms on /diagnostics)"
ORDER = 40


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``drillriser node``."""
    parser.add_argument("--case", metavar="FILE", default=None,
                        help="case file (YAML); default: config/cases/paper_2000m.yaml")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE",
                        help="override one case value, e.g. --set mesh.element_length=20")
    parser.add_argument("--duration", type=float, default=None, metavar="S",
                        help="stop by itself after S wall-clock seconds (default: run until "
                             "Ctrl-C)")
    parser.add_argument("--summary", metavar="FILE", default=None,
                        help="write final alarm levels and performance figures as JSON")
    parser.add_argument("--mcap", metavar="FILE.mcap", default=None,
                        help="record the inputs, /diagnostics and the outputs that "
                             "--mcap-profile keeps to this MCAP file (ros2 profile, zstd "
                             "chunks of <= 1 s)")
    parser.add_argument("--mcap-max-size", type=float, default=0.0, metavar="MB",
                        help="start a new MCAP file after this many MB (0: never)")
    parser.add_argument("--mcap-max-duration", type=float, default=0.0, metavar="S",
                        help="start a new MCAP file after this many seconds (0: never)")
    parser.add_argument("--mcap-profile", choices=RECORD_PROFILE_NAMES,
                        default=DEFAULT_RECORD_PROFILE,
                        help="what --mcap records of the state outputs: inputs (none: the "
                             "inputs, /diagnostics and the case, from which drillriser replay "
                             "regenerates every output), compact (those and each state output "
                             "at 1 Hz), full (every topic at its rate); default "
                             f"{DEFAULT_RECORD_PROFILE} (docs/mcap.md)")
    parser.add_argument("--rerun", metavar="SPEC", default=None,
                        help="stream to Rerun: FILE.rrd, serve[:HOST:PORT], "
                             "rerun+http://HOST:PORT/proxy or spawn (docs/rerun.md)")
    parser.epilog = ("ROS arguments go after --ros-args, e.g. --ros-args --params-file "
                     "config/drillriser.yaml -p alarms.mode:=connected_non_drilling")


def ros_environment() -> None:
    """Keep DDS on this host unless the caller chose otherwise; quiet rcl's log dir."""
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)


def init_ros(ros_args: list[str]) -> Any:
    """rclpy.init with the ``--ros-args ...`` part of the command line; returns the context."""
    ros_environment()
    try:
        # rclpy (the ros extra): ~0.1 s to import, so only when a node starts
        import rclpy
        from rclpy.context import Context
    except ImportError as exc:  # pragma: no cover - the ros extra is missing
        raise UserError(f"rclpy is not installed ({exc}); pip install '.[ros]'") from None
    check_params_files(ros_args)  # params files read strictly first
    context = Context()
    try:
        rclpy.init(args=["drillriser", *ros_args], context=context)
    except Exception as exc:  # noqa: BLE001 - rcl argument errors have many types
        raise UserError(f"bad ROS arguments {' '.join(ros_args)!r}: {exc}") from None
    return context


def stop_on_sigterm() -> None:
    """Treat SIGTERM like Ctrl-C so the run ends with its summary, and make Ctrl-C (SIGINT)
    end it too when the process started with SIGINT ignored (a shell's background job, a
    parent that ignores it): Python then installs no handler of its own, and the run
    ignored SIGINT until a SIGTERM came."""

    def _handler(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, _handler)
    signal.signal(signal.SIGINT, signal.default_int_handler)


def _jsonable(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    return value


def print_summary(summary: dict[str, Any], out: Any = sys.stdout) -> None:
    """A few lines an operator can read at the end of a run."""
    levels = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}
    print(f"drillriser node: model time {summary['model_time_s']:.1f} s in "
          f"{summary['steps']} steps, real-time factor {summary['real_time_factor']:.3f}, "
          f"compute speed {summary['compute_speed']:.1f}x real time, step latency p50 "
          f"{summary['step_latency_p50_ms']:.2f} ms / p99 {summary['step_latency_p99_ms']:.2f} ms",
          file=out)
    if "lag_s" in summary:
        resyncs = ", ".join(f"{k} {v}" for k, v in summary.get("resyncs", {}).items() if v)
        print(f"  lag {summary['lag_s']:.2f} s behind the clock, dropped model time "
              f"{summary.get('dropped_model_time_s', 0.0):.1f} s, resyncs: {resyncs or 'none'}",
              file=out)
    for name, d in summary["diagnostics"].items():
        print(f"  {levels.get(d['level'], d['level']):5s} {name}: {d['message']}", file=out)


def output_sinks(args: argparse.Namespace, node: Any) -> list[Any]:
    """The recorders asked for on the command line (MCAP logger, Rerun stream)."""
    sinks: list[Any] = []
    if args.mcap:
        # the MCAP logger: ~0.03 s to import, so only when --mcap asks for it
        from ..io.mcap.log import Rotation, twin_logger

        if args.mcap_max_size < 0 or args.mcap_max_duration < 0:
            raise UserError("--mcap-max-size and --mcap-max-duration must be >= 0")
        sinks.append(twin_logger(args.mcap, dump_case(node.case), namespace=node.get_namespace(),
                                 profile=args.mcap_profile,
                                 rotation=Rotation(int(args.mcap_max_size * 1e6),
                                                   float(args.mcap_max_duration))))
        print(f"drillriser node: recording to {args.mcap} (profile {args.mcap_profile})",
              flush=True)
    if args.rerun:
        # the Rerun sink: ~0.03 s to import, so only when --rerun asks for it
        from ..io.rerun import NodeRerunSink

        try:
            sinks.append(NodeRerunSink(node, args.rerun))
        except (ValueError, OSError, RuntimeError) as exc:
            raise UserError(f"--rerun {args.rerun}: {exc}") from None
        print(f"drillriser node: streaming to Rerun ({args.rerun})", flush=True)
    return sinks


def run(args: argparse.Namespace) -> int:
    """Run the node until Ctrl-C, shutdown or ``--duration``."""
    if args.duration is not None and not (args.duration > 0 and math.isfinite(args.duration)):
        raise UserError(f"--duration must be a positive number of seconds, got {args.duration}")
    common.checked_overrides(args.overrides)  # fail early with a clear message
    if args.case is not None and not Path(args.case).is_file():
        raise FileNotFoundError(errno.ENOENT, "no such file", args.case)
    context = init_ros(list(args.ros_args or []))
    stop_on_sigterm()
    # rclpy and the ROS node: ~0.25 s to import, so only when the node runs
    import rclpy
    from rclpy.exceptions import ParameterException
    from rclpy.executors import ExternalShutdownException
    from rclpy.parameter import Parameter

    from ..ros.node import TwinNode, spin

    overrides = []
    if args.case is not None:
        overrides.append(Parameter("case_file", value=str(args.case)))
    if args.overrides:
        overrides.append(Parameter("case_overrides", value=list(args.overrides)))
    node = None
    try:
        try:
            node = TwinNode(context=context, parameter_overrides=overrides)
        except (ValueError, TypeError, ParameterException) as exc:
            raise UserError(str(exc).splitlines()[0]) from None
        for sink in output_sinks(args, node):
            node.add_sink(sink)
        print(f"drillriser node: live twin of '{node.case.name}' running (domain "
              f"{context.get_domain_id()}); publishing {', '.join(node.published_topics())}",
              flush=True)
        try:
            spin(node, args.duration)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        summary = node.summary()
        print_summary(summary)
        if args.summary:
            path = Path(args.summary)
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps(_jsonable(summary), indent=2) + "\n")
            print(f"drillriser node: summary written to {path}")
        log_dir = os.environ.get("ROS_LOG_DIR", "~/.ros/log")
        print(f"drillriser node: ROS log files in {log_dir}")
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
    return 0
