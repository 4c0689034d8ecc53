"""Replay speed-up of a one-hour synthetic rig feed on the paper's 2000 m case.

    .venv/bin/python benchmarks/replay_speed.py                         # 60 minutes of feed
    .venv/bin/python benchmarks/replay_speed.py --minutes 5             # shorter
    .venv/bin/python benchmarks/replay_speed.py --real-sea              # a real sea, an hour
    .venv/bin/python benchmarks/replay_speed.py --real-sea --minutes 5

The feed is written with ``mcap_ros2.writer.Writer`` (another writer, as ``ros2 bag record``
would): vessel offset at 1 Hz, wave / current / wind (and, with ``--with-current-profile``, a
measured current profile) every 60 s. With ``--real-sea`` it is a real sea instead
(:data:`REAL_SEA`): the vessel offset at 10 Hz, the slow drift plus a surge of 1.5 m at 9 s
along east, the sea state every second with 3 m waves at 9 s travelling east and a current of
1.2 m/s at 30 deg to the surge (the wind as in the default feed, building over the hour,
so every sea state differs a little from the one before, as measured ones do). It is then
replayed as fast as possible (``--rate 0``) through the twin with the node's outputs at 10 Hz,
and the speed-up (model seconds per wall-clock second, and per CPU second of this process, which
is what an idle core would give on a shared machine) is printed, with markers and, with
``--no-markers-run``, without them, with the share of the CPU time spent in the engine
(``Twin.step``), in the model's post-processing (``Twin.snapshot`` and the safety monitor) and
in the output path (inputs, messages, CDR, MCAP). Each replay also gives its wall-clock
speed-up with start-up included: from before ``load_recording`` (reading the feed) through the
replay's set-up (its engine process, the twin's static start) to the last output written,
with the time until the first step was done (this process's interpreter start and imports
are not in it). Progress is shown on stderr (on a terminal).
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

#: The ``--real-sea`` feed: ``write_synthetic_recording`` options (offset at 10 Hz [Hz], sea
#: state every 1 s [s], surge [m] at [s] along east, waves [m], [s], [deg], current [m/s] at
#: [deg] from east, the surge's direction).
REAL_SEA = {"offset_rate": 10.0, "sea_state_every": 1.0, "surge_amplitude": 1.5,
            "surge_period": 9.0, "wave_height": 3.0, "wave_period": 9.0, "wave_direction": 0.0,
            "current_speed": 1.2, "current_direction": 30.0}
#: The default feed: offset at 1 Hz, sea state every 60 s (building and easing).
DEFAULT_FEED = {"offset_rate": 1.0, "sea_state_every": 60.0}


class FirstCall:
    """Progress callback that passes ``(done, total)`` on to ``bar`` and keeps the
    ``time.perf_counter()`` [s] of its first call (the first step done)."""

    def __init__(self, bar: ProgressBar) -> None:
        self.bar = bar
        self.first: float | None = None

    def __call__(self, done: int, total: int) -> None:
        if self.first is None:
            self.first = time.perf_counter()
        self.bar(done, total)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=60.0,
                    help="length of the synthetic recording [min] (default 60)")
    ap.add_argument("--no-markers-run", action="store_true",
                    help="also replay without riser/markers and print both figures")
    ap.add_argument("--with-current-profile", action="store_true",
                    help="also send sea_state/current_profile with each sea state (the "
                         "engine then takes more substeps; see docs/mcap.md)")
    ap.add_argument("--real-sea", action="store_true",
                    help="a real-sea feed: offset at 10 Hz with drift and a 1.5 m surge at "
                         "9 s, sea state at 1 Hz with 3 m waves at 9 s and a current of "
                         "1.2 m/s at 30 deg to the surge")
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
        feed_kw = REAL_SEA if args.real_sea else DEFAULT_FEED
        n = write_synthetic_recording(feed, duration, water_depth=case.water_depth,
                                      profile=args.with_current_profile, **feed_kw)
        kind = "real sea" if args.real_sea else "building sea"
        print(f"feed ({kind}): {n} messages over {duration:.0f} s written in "
              f"{time.perf_counter() - t:.2f} s ({feed.stat().st_size} bytes; offset at "
              f"{feed_kw['offset_rate']:g} Hz, sea state every {feed_kw['sea_state_every']:g} s)")
        if args.engine_alone:
            _engine_alone(load_recording(feed), case)
        runs = [("with markers", True)]
        if args.no_markers_run:
            runs.append(("without markers", False))
        for label, markers in runs:
            out = Path(tmp) / f"out_{markers}.mcap"
            start = time.perf_counter()  # start-up included from here
            rec = load_recording(feed)
            loaded = time.perf_counter()
            bar = ProgressBar(case.time.step, label=f"replay ({label})")
            first = FirstCall(bar)
            cpu0 = time.process_time()
            try:
                r = replay(rec, case, out, ReplaySettings(rate=0.0, markers=markers),
                           progress=first)
            finally:
                bar.close()
            end = time.perf_counter()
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
            whole = end - start
            first_step = (first.first - start) if first.first is not None else float("nan")
            print(f"  start-up included: {r.model_time:.0f} s of model time in {whole:.1f} s "
                  f"wall clock from before load_recording to the end -> speed-up "
                  f"{r.model_time / whole:.2f}x real time (load_recording {loaded - start:.2f} "
                  f"s, first step done {first_step:.2f} s after the start)")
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
