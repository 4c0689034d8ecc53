"""``drillriser sweep SWEEP.yaml --out DIR``: a load-case sweep on Dask distributed.

Expands the sweep file (see :mod:`drillriser_ros.sweep.spec` and docs/sweeps.md) into cases,
runs each on the same engine as ``static`` / ``simulate`` / ``modes``, on a loopback
LocalCluster (default: one worker process per core) or on ``--scheduler tcp://HOST:PORT``,
and writes per-case files in ``DIR/cases/`` and the tables ``DIR/results``, ``DIR/summary``
and ``DIR/series`` (Parquet, or CSV without pyarrow). ``--resume`` skips finished cases.
Exit code 0 when every case succeeded, 1 when some failed, 2 for bad input.
"""

from __future__ import annotations

import argparse
from typing import Any

from ..errors import UserError
from ..io.case_file import parse_overrides
from . import common

NAME = "sweep"
HELP = "run a load-case sweep (parameter study) on Dask distributed"
ORDER = 40


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``drillriser sweep``."""
    parser.add_argument("sweep", metavar="SWEEP.yaml",
                        help="sweep file, e.g. config/sweeps/sea_depth.yaml")
    parser.add_argument("--out", required=True, metavar="DIR",
                        help="output directory (created if missing)")
    parser.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                        help="address of a running Dask scheduler (default: start a "
                             "LocalCluster on 127.0.0.1)")
    parser.add_argument("--workers", type=int, metavar="N",
                        help="worker processes of the local cluster (default: one per core, "
                             "at most one per case; 0: run in this process without Dask)")
    parser.add_argument("--resume", action="store_true",
                        help="skip cases whose results in DIR/cases/ are complete")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE",
                        help="override one case value in every case (joins the sweep file's "
                             "set:), e.g. --set mesh.element_length=20 (repeatable)")
    parser.add_argument("--analysis", choices=("static", "simulate", "modes"),
                        help="run this analysis instead of the sweep file's")
    parser.add_argument("--duration-periods", type=float, metavar="N",
                        help="simulate: simulated duration in wave periods (overrides the "
                             "sweep file's analysis.duration_periods)")
    parser.add_argument("--window-periods", type=float, metavar="N",
                        help="simulate: analysis window in wave periods")
    parser.add_argument("--dry-run", action="store_true",
                        help="list the cases and their ids, run nothing")


def run(args: argparse.Namespace) -> int:
    """Plan the sweep, run it and print a one-line summary."""
    # the sweep package: ~0.03 s to import, so only when a sweep is planned
    from ..sweep.plan import plan_sweep

    if args.workers is not None and args.workers < 0:
        raise UserError(f"--workers must be >= 0, got {args.workers}")
    if args.scheduler is not None:
        if not args.scheduler.startswith("tcp://"):
            raise UserError(f"--scheduler expects tcp://HOST:PORT, got {args.scheduler!r}")
        if args.workers is not None:
            raise UserError("--workers applies to the local cluster; not with --scheduler")
    analysis: dict[str, Any] = {}
    if args.analysis:
        analysis["type"] = args.analysis
    for key in ("duration_periods", "window_periods"):
        if getattr(args, key) is not None:
            analysis[key] = getattr(args, key)
    plan = plan_sweep(args.sweep, parse_overrides(args.overrides), analysis)
    if args.dry_run:
        for e in plan.entries:
            params = ", ".join(f"{k}={v}" for k, v in e["parameters"].items())
            print(f"{e['index']:4d}  {e['case_id']}  {e['label']}  ({params})")
        print(f"sweep {plan.spec.name}: {len(plan.entries)} cases, analysis "
              f"{plan.spec.analysis.type}")
        return 0
    try:
        # the sweep runner: ~0.04 s to import, so only when the cases run
        from ..sweep.runner import run_plan
    except ImportError as exc:  # pandas missing
        raise UserError(f"sweeps need pandas and dask[distributed] ({exc})") from None
    out = common.prepare_out(args.out)
    try:
        result = run_plan(plan, out, scheduler=args.scheduler, workers=args.workers,
                          resume=args.resume)
    except OSError as exc:
        if args.scheduler:
            raise UserError(f"--scheduler {args.scheduler}: cannot connect ({exc})") from None
        raise
    except RuntimeError as exc:
        raise UserError(str(exc)) from None
    tables = ", ".join(p.name for p in result.tables.values())
    print(f"sweep {plan.spec.name}: {result.total} cases, {result.computed - result.failed} "
          f"computed ok, {result.failed} failed, {result.skipped} skipped; "
          f"{result.workers} workers ({result.scheduler}); {result.wall_time_s:.1f} s; "
          f"wrote {tables} to {out}")
    for index, cid, label, error in result.failures:
        print(f"  failed case {index} {cid} ({label}): {error}")
    return 1 if result.failed else 0
