"""``drillriser replay IN.mcap --out OUT.mcap``: drive the twin through a recording's inputs.

    drillriser replay IN.mcap --out OUT.mcap [--case CASE.yaml] [--set KEY=VALUE ...]
    drillriser replay A.mcap B.mcap FOLDER/ --out OUT_DIR [--scheduler ADDRESS] [--resume]

Reads ``vessel/offset``, ``sea_state/wave``, ``sea_state/current``,
``sea_state/current_profile`` and ``sea_state/wind`` from any ros2-profile MCAP (ours or
``ros2 bag record``'s), steps the engine through them at their recorded times and writes the
live node's outputs to OUT (see :mod:`drillriser_ros.replay`). The case is ``--case``, else the
case stored in IN, else the paper's 2000 m case; ``--set`` changes it (what-if). ``--publish``
instead plays IN's inputs onto live ROS topics with their recorded QoS. Several recordings (or
a folder of them) are a campaign: replayed on Dask into ``--out DIR``, one output each and a
table of the fatigue damage and the first alarms (:mod:`.replay_campaign`).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

from ..errors import UserError
from ..io.progress import ProgressBar
from . import common
from .replay_campaign import resolve_case

NAME = "replay"
HELP = "replay a recording (MCAP) through the twin offline, or onto live topics (--publish)"
ORDER = 60
#: Off a terminal, one progress line on stderr every this many seconds [s].
PROGRESS_LOG_INTERVAL = 10.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``drillriser replay``."""
    parser.add_argument("input", metavar="IN.mcap", nargs="+",
                        help="recording to replay; several, or a folder of them (every "
                             "*.mcap in it), are a campaign replayed on Dask into --out DIR")
    parser.add_argument("--out", metavar="OUT.mcap",
                        help="output recording (required unless --publish); for a campaign "
                             "the output folder (OUT/<name>.mcap, campaign.csv and .json)")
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
    parser.add_argument("--scheduler", metavar="ADDRESS", default=None,
                        help="campaign: tcp://HOST:PORT of a running Dask scheduler (its "
                             "workers must import drillriser_ros and see the files); default: "
                             "a LocalCluster on 127.0.0.1")
    parser.add_argument("--workers", type=int, default=None, metavar="N",
                        help="campaign: worker processes of the local cluster (default one "
                             "per core, at most one per recording; 0: one by one in this "
                             "process)")
    parser.add_argument("--resume", action="store_true",
                        help="campaign: skip recordings whose output and row in OUT are "
                             "complete")


def _case(args: argparse.Namespace, stored_yaml: str | None):
    return resolve_case(args.case, args.overrides, stored_yaml, args.input)


def _settings(args: argparse.Namespace):
    from ..replay import ReplaySettings  # lazy: see run()

    return ReplaySettings(rate=args.rate, publish_rate=args.publish_rate,
                          markers=not args.no_markers, duration=args.duration,
                          compression=args.compression,
                          engine_process=False if args.in_process else None)


def _campaign(args: argparse.Namespace) -> int:
    # Dask and the campaign's readers only when several recordings are given
    from .replay_campaign import recordings, run_campaign

    if not args.out:
        raise UserError("--out DIR is required for several recordings")
    if args.rate > 0:
        raise UserError("--rate paces one replay; a campaign runs as fast as possible")
    if args.workers is not None and args.workers < 0:
        raise UserError("--workers must be >= 0")
    paths = recordings(args.input)
    missing = [str(p) for p in paths if not p.is_file()]
    if missing:
        raise FileNotFoundError(2, "no such file", missing[0])
    if not paths:
        raise UserError(f"no *.mcap recordings in {' '.join(args.input)}")
    out = Path(args.out)
    if out.suffix == ".mcap":
        raise UserError(f"--out {out}: a campaign writes a folder, not one .mcap file")
    common.checked_overrides(args.overrides)  # fail early with a clear message
    if args.case is not None and not Path(args.case).is_file():
        raise FileNotFoundError(2, "no such file", args.case)
    settings = _settings(args)
    if args.workers != 0:  # Dask's workers are daemons: they may not start engine processes
        settings = dataclasses.replace(settings, engine_process=False)
    print(f"replay: campaign of {len(paths)} recordings into {out}", file=sys.stderr)
    run = run_campaign(paths, out, case_file=args.case, overrides=args.overrides,
                       settings=settings, scheduler=args.scheduler, workers=args.workers,
                       resume=args.resume)
    t = run.total
    damage = "n/a" if t["fatigue_damage_max"] is None else f"{t['fatigue_damage_max']:.3g}"
    warn = "none" if t["first_warn_s"] is None else \
        f"{t['first_warn_s']:.1f} s into {t['first_warn']}"
    print(f"replay: {len(run.rows) - run.failed - run.skipped} replayed, {run.failed} failed, "
          f"{run.skipped} skipped (resume) of {len(run.rows)} on {run.scheduler}; total model "
          f"time {t['model_time_s']:.1f} s, largest fatigue damage {damage}, first warning "
          f"{warn}; table {', '.join(str(p) for p in run.tables)}")
    return 1 if run.failed or any(r["status"] != "ok" for r in run.rows) else 0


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
    from ..replay import load_recording, replay

    if args.rate < 0:
        raise UserError("--rate must be >= 0")
    if len(args.input) > 1 or Path(args.input[0]).is_dir():
        if args.publish:
            raise UserError("--publish plays one recording")
        return _campaign(args)
    args.input = args.input[0]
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
    settings = _settings(args)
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
