"""Replay speed-up of a one-hour synthetic rig feed on the paper's 2000 m case.

    .venv/bin/python benchmarks/replay_speed.py              # 60 minutes of feed
    .venv/bin/python benchmarks/replay_speed.py --minutes 5  # shorter

The feed is written with ``mcap_ros2.writer.Writer`` (another writer, as ``ros2 bag record``
would): vessel offset at 1 Hz, wave / current / wind (and, with ``--with-current-profile``, a
measured current profile) every 60 s. It is then
replayed as fast as possible (``--rate 0``) through the twin with the node's outputs at 10 Hz,
and the speed-up (model seconds per wall-clock second, and per CPU second of this process, which
is what an idle core would give on a shared machine) is printed, with markers and, with
``--no-markers-run``, without them, with the share of the CPU time spent in the engine
(``Twin.step``), in the model's post-processing (``Twin.snapshot`` and the safety monitor) and
in the output path (inputs, messages, CDR, MCAP). Progress is shown on stderr (on a terminal).
With ``--engine-alone`` the engine process first steps the same feed with nothing else
running: the machine's speed at the time, to read the replay's figures against (a shared VM's
speed swings by more than a change of the code).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from drillriser_ros.io.case_file import load_case
from drillriser_ros.io.progress import ProgressBar
from drillriser_ros.replay import ReplaySettings, load_recording, replay, write_synthetic_recording


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=60.0,
                    help="length of the synthetic recording [min] (default 60)")
    ap.add_argument("--no-markers-run", action="store_true",
                    help="also replay without riser/markers and print both figures")
    ap.add_argument("--with-current-profile", action="store_true",
                    help="also send sea_state/current_profile with each sea state (the "
                         "engine then takes more substeps; see docs/mcap.md)")
    ap.add_argument("--engine-alone", action="store_true",
                    help="first step the feed in the engine process alone, its steps read "
                         "and dropped: the machine's speed at the time, as a reference for "
                         "the replay's figures (the replay cannot be faster than this)")
    ap.add_argument("--set", dest="overrides", action="append", default=[],
                    metavar="KEY=VALUE", help="case override (default: the paper case)")
    args = ap.parse_args(argv)
    from drillriser_ros.io.case_file import parse_overrides

    case = load_case(None, parse_overrides(args.overrides))
    duration = 60.0 * args.minutes
    with tempfile.TemporaryDirectory(prefix="drillriser-replay-bench-") as tmp:
        feed = Path(tmp) / "feed.mcap"
        t = time.perf_counter()
        n = write_synthetic_recording(feed, duration, offset_rate=1.0, sea_state_every=60.0,
                                      water_depth=case.water_depth,
                                      profile=args.with_current_profile)
        print(f"feed: {n} messages over {duration:.0f} s written in "
              f"{time.perf_counter() - t:.2f} s ({feed.stat().st_size} bytes)")
        rec = load_recording(feed)
        if args.engine_alone:
            _engine_alone(rec, case)
        runs = [("with markers", True)]
        if args.no_markers_run:
            runs.append(("without markers", False))
        for label, markers in runs:
            out = Path(tmp) / f"out_{markers}.mcap"
            bar = ProgressBar(case.time.step, label=f"replay ({label})")
            cpu0 = time.process_time()
            try:
                r = replay(rec, case, out, ReplaySettings(rate=0.0, markers=markers),
                           progress=bar)
            finally:
                bar.close()
            cpu = time.process_time() - cpu0 + (r.engine_time if r.engine_process else 0.0)
            size = out.stat().st_size
            print(f"replay {label}: case {case.name} ({case.water_depth:g} m, step "
                  f"{case.time.step:g} s), {r.steps} steps, {r.model_time:.0f} s of model "
                  f"time in {r.wall_time:.1f} s wall clock -> speed-up {r.speedup:.2f}x "
                  f"real time ({cpu:.1f} s CPU{' in two processes' if r.engine_process else ''}: "
                  f"{r.model_time / cpu:.2f}x per CPU second); {sum(r.written.values())} "
                  "messages, "
                  f"{size / 1e6:.1f} MB out")
            print(f"  CPU time by part (share; speed-up of that part alone per CPU second): "
                  f"{r.breakdown()}")
    return 0


def _engine_alone(rec: object, case: object) -> None:
    """The replay's engine process on ``rec``'s inputs with nothing else running: its CPU
    time and the wall-clock time until its last step was read."""
    import math

    from drillriser_ros.monitors import params as prm
    from drillriser_ros.replay.engine import EngineJob, process_engine

    dt = case.time.step
    total = int(math.ceil(rec.duration / dt - 1e-9))
    params = prm.defaults()
    args = (prm.bounds_from(params, case.water_depth, case.gravity),
            prm.timeouts_from(params), float(params["inputs.reject_hold"]))
    job = EngineJob(case, [(e.name, e.value, e.t) for e in rec.events],
                    [max(int(math.ceil(e.t / dt - 1e-9)), 0) for e in rec.events], total, True,
                    args)
    times = {"engine": 0.0}
    t0 = time.perf_counter()
    n = sum(1 for _ in process_engine(job, times))
    wall = time.perf_counter() - t0
    print(f"engine alone: {n - 1} steps, {total * dt:.0f} s of model time in {wall:.1f} s "
          f"wall clock ({total * dt / wall:.1f}x); engine process {times['engine']:.1f} s CPU "
          "(the reference for this machine's speed now)")


if __name__ == "__main__":
    sys.exit(main())
