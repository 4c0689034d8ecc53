"""Running a planned sweep on Dask distributed (or in this process), with resume and progress.

By default a :class:`distributed.LocalCluster` is started on this machine, on loopback only
(scheduler, workers, nannies and the scheduler's HTTP endpoint on 127.0.0.1; dashboards
off), with one single-threaded
worker process per core; ``scheduler="tcp://HOST:PORT"`` uses an existing cluster instead
(its workers must be able to import drillriser_ros). ``workers=0`` runs the cases one by one
in this process without Dask.

Each finished case is written by this process as it arrives (:func:`.tables.write_case`);
the sweep's tables are built at the end in sweep-file order, so the results do not depend
on the number of workers or on the order in which cases finish.
"""

from __future__ import annotations

import logging
import os
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from ..io.progress import format_duration
from .execute import CaseResult, Task, error_text, execute
from .plan import Plan
from .tables import collect, is_done, write_case, write_json_atomic

#: The only interface a local cluster binds to.
LOOPBACK = "127.0.0.1"
#: How long to wait for a remote scheduler to answer [s].
CONNECT_TIMEOUT_S = 30.0
#: Shortest interval between two redraws of the progress bar on a terminal [s].
MIN_REDRAW_INTERVAL_S = 0.2
#: Width of the bar [characters].
BAR_WIDTH = 20


def available_cores() -> int:
    """Cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def default_workers(cases: int) -> int:
    """One worker per available core, but no more than there are cases."""
    return max(1, min(available_cores(), cases))


@contextmanager
def dask_client(scheduler: str | None, workers: int) -> Iterator[Any]:
    """A :class:`distributed.Client` on a new loopback LocalCluster or on ``scheduler``.

    The cluster (when made here) and the client are closed on exit, also after an error.
    """
    try:
        from distributed import Client, LocalCluster  # Dask is optional (sweep extra)
    except ImportError:
        raise RuntimeError("sweeps need Dask distributed: pip install 'dask[distributed]'"
                           ) from None
    if scheduler:
        client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
        try:
            yield client
        finally:
            client.close()
        return
    # The scheduler always runs a small HTTP server (health, metrics): pin it to loopback on
    # a free port; the Bokeh dashboard itself stays off (scheduler and workers).
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           host=LOOPBACK, dashboard_address=f"{LOOPBACK}:0",
                           worker_dashboard_address=None, silence_logs=logging.ERROR,
                           scheduler_kwargs={"dashboard": False})
    try:
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()


class SweepProgress:
    """Cases done / failed / ETA on ``stream`` (stderr by default).

    On a terminal one line is redrawn in place; otherwise one line is printed per finished
    case. A failed case is always reported on its own line with its parameters and error.
    """

    def __init__(self, total: int, skipped: int = 0, stream: TextIO | None = None,
                 label: str = "sweep") -> None:
        self.stream = sys.stderr if stream is None else stream
        isatty = getattr(self.stream, "isatty", None)
        self.tty = bool(isatty()) if callable(isatty) else False
        self.total, self.skipped, self.label = total, skipped, label
        self.done = 0
        self.failed = 0
        self.start = time.perf_counter()
        self._last = -float("inf")
        self._width = 0

    @property
    def to_run(self) -> int:
        """Cases this run computes (total less those skipped by --resume)."""
        return self.total - self.skipped

    def eta(self) -> float:
        """Estimated remaining wall time [s] (inf before the first case finished)."""
        n = self.done + self.failed
        if n == 0:
            return float("inf")
        return (time.perf_counter() - self.start) * (self.to_run - n) / n

    def line(self) -> str:
        """The status text."""
        n = self.done + self.failed + self.skipped
        frac = n / self.total if self.total else 1.0
        filled = int(round(frac * BAR_WIDTH))
        skipped = f", {self.skipped} skipped" if self.skipped else ""
        return (f"{self.label} [{'#' * filled}{'-' * (BAR_WIDTH - filled)}] "
                f"{n}/{self.total} cases: {self.done} done, {self.failed} failed{skipped}  "
                f"ETA {format_duration(self.eta())}")

    def _write(self, text: str, newline: bool) -> None:
        if self.tty:
            pad = " " * max(0, self._width - len(text))
            self.stream.write("\r" + text + pad + ("\n" if newline else ""))
            self._width = 0 if newline else len(text)
        else:
            self.stream.write(text + "\n")
        self.stream.flush()

    def case_finished(self, res: CaseResult, params: dict[str, Any]) -> None:
        """Count a finished case and report it."""
        ptext = ", ".join(f"{k}={v}" for k, v in params.items())
        what = res.label if res.label == ptext or not ptext else f"{res.label}; {ptext}"
        if res.status == "ok":
            self.done += 1
            if not self.tty:
                self._write(f"{self.label}: case {res.index} {res.case_id} ({res.label}) ok in "
                            f"{res.wall_time_s:.1f} s  [{self.line()}]", True)
        else:
            self.failed += 1
            self._write(f"{self.label}: case {res.index} {res.case_id} ({what}) "
                        f"FAILED: {res.error}", True)
        if self.tty:
            now = time.perf_counter()
            if now - self._last >= MIN_REDRAW_INTERVAL_S or \
                    self.done + self.failed >= self.to_run:
                self._last = now
                self._write(self.line(), False)

    def close(self) -> None:
        """Final summary line."""
        wall = time.perf_counter() - self.start
        self._write(f"{self.label}: {self.done} done, {self.failed} failed, {self.skipped} "
                    f"skipped (resume) of {self.total} cases in {wall:.1f} s", True)


@dataclass
class SweepRun:
    """What a sweep run did."""

    total: int
    computed: int = 0
    failed: int = 0
    skipped: int = 0
    wall_time_s: float = 0.0
    workers: int = 0
    scheduler: str = ""
    #: Failed cases: (index, case_id, label, error).
    failures: list[tuple[int, str, str, str]] = field(default_factory=list)
    tables: dict[str, Path] = field(default_factory=dict)


def _failed(task: Task, exc: BaseException) -> CaseResult:
    """A failed result for a task whose worker did not return (e.g. a killed worker)."""
    return CaseResult(task.index, task.case_id, task.label, "failed",
                      error=f"worker error: {error_text(exc)}")


def run_plan(plan: Plan, out: Path, scheduler: str | None = None, workers: int | None = None,
             resume: bool = False, stream: TextIO | None = None) -> SweepRun:
    """Run every case of ``plan`` (skipping finished ones with ``resume``) and write tables.

    Parameters
    ----------
    scheduler
        ``tcp://HOST:PORT`` of a running Dask scheduler; None: start a loopback LocalCluster.
    workers
        Worker processes of the local cluster (default one per core, at most one per case);
        0 runs the cases in this process, one by one, without Dask.
    resume
        Skip the cases whose result files say they finished ``ok``; failed cases are rerun.
    """
    out = Path(out)
    (out / "cases").mkdir(parents=True, exist_ok=True)
    write_json_atomic(out / "sweep.json", plan.meta())
    entries = {e["case_id"]: e for e in plan.entries}
    todo = [t for t in plan.tasks if not (resume and is_done(out, t.case_id))]
    run = SweepRun(total=len(plan.tasks), skipped=len(plan.tasks) - len(todo))
    bar = SweepProgress(run.total, run.skipped, stream, label=f"sweep {plan.spec.name}")
    start = time.perf_counter()

    def finished(res: CaseResult) -> None:
        entry = entries[res.case_id]
        write_case(out, res, {"parameters": entry["parameters"], "varied": entry["varied"],
                              "base": entry["base"], "case": dict(plan.tasks[res.index].raw)})
        run.computed += 1
        if res.status != "ok":
            run.failed += 1
            run.failures.append((res.index, res.case_id, res.label, res.error))
        bar.case_finished(res, entry["parameters"])

    try:
        if not todo:
            run.scheduler = "none (all cases done)"
        elif workers == 0:
            run.scheduler, run.workers = "in-process", 0
            for task in todo:
                finished(execute(task))
        else:
            n = default_workers(len(todo)) if workers is None else workers
            with dask_client(scheduler, n) as client:
                from distributed import as_completed  # Dask is optional (sweep extra)

                run.scheduler = scheduler or client.scheduler.address
                run.workers = len(client.scheduler_info().get("workers", {}))
                futures = {client.submit(execute, t, key=f"drillriser-case-{t.case_id}",
                                         pure=False): t for t in todo}
                for fut in as_completed(futures):
                    task = futures[fut]
                    try:
                        res = fut.result()
                    except Exception as exc:  # noqa: BLE001 - a lost worker fails its case
                        res = _failed(task, exc)
                    finished(res)
                    fut.release()
    finally:
        bar.close()
        run.tables = collect(out, plan.entries, plan.spec.parameter_keys)
        run.wall_time_s = time.perf_counter() - start
    return run
