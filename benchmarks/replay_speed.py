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


if __name__ == "__main__":
    sys.exit(main())
