"""A campaign's recordings replayed at scale: ``drillriser replay A.mcap B.mcap DIR/ --out OUT``.

Each recording is replayed on its own (:func:`drillriser_ros.replay.replay`) as a Dask task,
on the loopback :class:`distributed.LocalCluster` the sweeps use
(:func:`drillriser_ros.sweep.runner.dask_client`) or on ``scheduler``; ``workers=0`` replays
them one by one in this process. Every recording gives ``OUT/<stem>.mcap`` (written as
``<stem>.partial.mcap`` and renamed when the replay finished) and ``OUT/<stem>.json`` (its row,
written last: it marks the recording as done for ``resume``). A recording that fails (not
MCAP, no inputs, an engine failure at the start) is reported with its error and the others
go on. The table ``OUT/campaign.csv`` / ``OUT/campaign.json`` holds one row per recording in
the order given and a ``total`` row.

What a row says of the fatigue and the alarms is read from the replay's own output: the
accumulated damage per node of the last ``riser/fatigue`` message (the replay's fatigue
monitor: Miner's sum over the counted blocks; the total adds the recordings node by node when
their node levels agree), and the first ``/diagnostics`` message with a status at WARN or
ERROR (model time from the recording's start, and the statuses' names).
"""

from __future__ import annotations

import csv
import json
import math
import os
import sys
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from ..case.checks import case_from_dict
from ..case.schema import ConfigError, set_dotted
from ..io import safe_yaml
from ..io.case_file import load_case
from ..io.progress import format_duration
from . import common

#: Status levels of diagnostic_msgs/DiagnosticStatus that count as an alarm.
WARN, ERROR = 1, 2
#: Columns of the campaign table, in order.
COLUMNS = ("recording", "output", "status", "error", "model_time_s", "steps", "step_failures",
           "inputs_applied", "inputs_rejected", "source_loss", "wall_time_s",
           "fatigue_damage_max", "fatigue_damage_z_m", "fatigue_damage_pipe",
           "first_warn_s", "first_warn", "first_error_s", "first_error")
#: Name of the table (``.csv`` and ``.json``) in the output folder.
TABLE = "campaign"
#: Suffix of an output being written (renamed to ``.mcap`` when its replay finished).
PARTIAL = ".partial.mcap"


@dataclass(frozen=True)
class ReplayTask:
    """One recording of a campaign, as sent to a worker."""

    index: int
    recording: str
    out: str
    case_file: str | None
    overrides: tuple[str, ...]
    #: :class:`drillriser_ros.replay.ReplaySettings`
    settings: Any


def recordings(paths: Sequence[str | Path]) -> list[Path]:
    """The recordings named: files as given, every ``*.mcap`` of a folder (sorted); each once."""
    out: list[Path] = []
    for p in map(Path, paths):
        found = sorted(f for f in p.glob("*.mcap") if f.is_file()) if p.is_dir() else [p]
        out += [f for f in found if f not in out]
    return out


def output_names(inputs: Sequence[Path]) -> list[str]:
    """One output stem per input: its own stem, ``_2``, ``_3``, ... when two share one."""
    seen: dict[str, int] = {}
    names = []
    for p in inputs:
        stem = p.stem
        seen[stem] = seen.get(stem, 0) + 1
        names.append(stem if seen[stem] == 1 else f"{stem}_{seen[stem]}")
    return names


def resolve_case(case_file: str | None, overrides: Sequence[str], stored_yaml: str | None,
                 recording: str) -> tuple[Any, str]:
    """The case of a replay: ``case_file``, else the case stored in the recording, else the
    paper's 2000 m case; ``overrides`` (``KEY=VALUE``) change it. Returns (case, its source)."""
    values = common.checked_overrides(list(overrides))
    if case_file is not None or stored_yaml is None:
        return load_case(case_file, values), (case_file or "paper_2000m (default)")
    data = safe_yaml.loads(stored_yaml, f"case stored in {recording}") or {}
    if not isinstance(data, dict):
        raise ConfigError(f"case stored in {recording}: not a mapping of keys")
    for key, value in values.items():
        set_dotted(data, key, value)
    try:
        return case_from_dict(data), "the case stored in the recording"
    except ConfigError as exc:
        raise ConfigError(f"case stored in {recording}: {exc}") from None


def output_summary(path: str | Path) -> dict[str, Any]:
    """Fatigue damage and first alarms of a replay's output ``path`` (see the module text);
    ``damage`` and ``z`` are the per-node arrays (lists) of the last ``riser/fatigue``."""
    from ..io.mcap import (
        read as mcap_read,  # only when a campaign runs: every CLI start imports this module
    )
    from ..messages.conversions import cloud_to_arrays

    s = mcap_read.scan(path, topics=lambda t: t.endswith(("/diagnostics", "/riser/fatigue")))
    t0 = s.first_ns or 0
    out: dict[str, Any] = {"first_warn_s": None, "first_warn": "", "first_error_s": None,
                           "first_error": "", "damage": None, "z": None, "pipe": None}
    last_fatigue = None
    for raw, msg in mcap_read.decoded(s):
        if raw.topic.endswith("/riser/fatigue"):
            last_fatigue = msg
            continue
        for level, key in ((WARN, "warn"), (ERROR, "error")):
            if out[f"first_{key}_s"] is not None:
                continue
            names = [st.name for st in msg.status if st.level == level
                     or (level == WARN and st.level == ERROR)]
            if names:
                out[f"first_{key}_s"] = (raw.log_time - t0) / 1e9
                out[f"first_{key}"] = "; ".join(names)
    if last_fatigue is not None:
        cols = cloud_to_arrays(last_fatigue)
        out["damage"] = [float(v) for v in cols["damage"]]
        out["z"] = [float(v) for v in cols["z"]]
        out["pipe"] = [int(v) for v in cols["pipe"]]
    return out


def _peak(damage: list[float] | None, z: list[float] | None, pipe: list[int] | None
          ) -> tuple[float | None, float | None, str]:
    if not damage:
        return None, None, ""
    i = max(range(len(damage)), key=damage.__getitem__)
    return damage[i], z[i] if z else None, ("drillstring" if pipe and pipe[i] else "riser")


def replay_task(task: ReplayTask) -> dict[str, Any]:
    """Replay one recording (on a Dask worker or here); never raises: a failure is a row."""
    from ..io.mcap.read import (
        McapReadError,  # only when a campaign runs: every CLI start imports this module
    )
    from ..replay import (  # only when a campaign runs: every CLI start imports this module
        load_recording,
        replay,
    )

    start = time.perf_counter()
    out = Path(task.out)
    row: dict[str, Any] = {c: None for c in COLUMNS}
    row.update(recording=task.recording, output=str(out), error="", first_warn="",
               first_error="", fatigue_damage_pipe="")
    partial = out.with_name(out.stem + PARTIAL)
    try:
        try:
            rec = load_recording(task.recording)
        except McapReadError as exc:
            raise ValueError(str(exc)) from None
        case, _ = resolve_case(task.case_file, task.overrides, rec.case_yaml, task.recording)
        result = replay(rec, case, partial, task.settings)
        summary = output_summary(partial)
        os.replace(partial, out)
        peak = _peak(summary["damage"], summary["z"], summary["pipe"])
        row.update(status="ok" if not result.failures else "step failures",
                   model_time_s=result.model_time, steps=result.steps,
                   step_failures=result.failures, inputs_applied=result.inputs_applied,
                   inputs_rejected=result.inputs_rejected,
                   source_loss=rec.loss_report or "none",
                   fatigue_damage_max=peak[0], fatigue_damage_z_m=peak[1],
                   fatigue_damage_pipe=peak[2],
                   first_warn_s=summary["first_warn_s"], first_warn=summary["first_warn"],
                   first_error_s=summary["first_error_s"], first_error=summary["first_error"])
        row["_damage"], row["_z"] = summary["damage"], summary["z"]
    except Exception as exc:  # noqa: BLE001 - one bad recording must not stop the campaign
        partial.unlink(missing_ok=True)
        text = str(exc) if isinstance(exc, (ValueError, OSError)) else \
            f"{type(exc).__name__}: {exc}"
        row.update(status="failed", output="", error=text)
    row["wall_time_s"] = time.perf_counter() - start
    return row


def is_done(out_dir: Path, stem: str) -> bool:
    """Whether ``stem``'s output and row are there from a finished replay."""
    row_file = out_dir / f"{stem}.json"
    if not (out_dir / f"{stem}.mcap").is_file() or not row_file.is_file():
        return False
    try:
        return json.loads(row_file.read_text()).get("status") in ("ok", "step failures")
    except (OSError, ValueError):
        return False


class CampaignProgress:
    """Recordings done / failed / ETA on ``stream``, one line per finished recording."""

    def __init__(self, total: int, skipped: int, stream: TextIO | None = None) -> None:
        self.stream = sys.stderr if stream is None else stream
        self.total, self.skipped = total, skipped
        self.done = self.failed = 0
        self.start = time.perf_counter()

    def finished(self, row: dict[str, Any]) -> None:
        """Count a finished recording and report it (a failure with its error)."""
        if row["status"] == "failed":
            self.failed += 1
        else:
            self.done += 1
        n = self.done + self.failed
        left = self.total - self.skipped - n
        eta = (time.perf_counter() - self.start) * left / n if n else math.inf

        what = (f"FAILED: {row['error']}" if row["status"] == "failed"
                else f"{row['status']} in {row['wall_time_s']:.1f} s")
        print(f"replay: {row['recording']} {what}  [{n + self.skipped}/{self.total} "
              f"recordings: {self.done} done, {self.failed} failed, {self.skipped} skipped; "
              f"ETA {format_duration(eta)}]", file=self.stream, flush=True)


@dataclass
class Campaign:
    """What a campaign run did."""

    rows: list[dict[str, Any]]
    total: dict[str, Any]
    skipped: int = 0
    failed: int = 0
    scheduler: str = ""
    tables: list[Path] = field(default_factory=list)


def _total(rows: list[dict[str, Any]]) -> dict[str, Any]:
    ok = [r for r in rows if r["status"] != "failed"]
    total: dict[str, Any] = {c: None for c in COLUMNS}
    total.update(recording="total", output="", status=f"{len(ok)} of {len(rows)} replayed",
                 error="; ".join(f"{r['recording']}: {r['error']}" for r in rows
                                 if r["status"] == "failed"),
                 first_warn="", first_error="", fatigue_damage_pipe="")
    for key in ("model_time_s", "steps", "step_failures", "inputs_applied", "inputs_rejected",
                "wall_time_s"):
        total[key] = sum(r[key] or 0 for r in ok)
    # Miner's sum node by node when every recording has the same node levels
    damages = [r.get("_damage") for r in ok if r.get("_damage")]
    zs = {tuple(r["_z"]) for r in ok if r.get("_damage")}
    if damages and len(zs) == 1:
        z = list(next(iter(zs)))
        summed = [sum(d[i] for d in damages) for i in range(len(z))]
        i = max(range(len(summed)), key=summed.__getitem__)
        total.update(fatigue_damage_max=summed[i], fatigue_damage_z_m=z[i])
    elif damages:  # different meshes: the sum of the maxima (an upper bound)
        total["fatigue_damage_max"] = sum(r["fatigue_damage_max"] for r in ok
                                          if r["fatigue_damage_max"] is not None)
    for key in ("warn", "error"):
        first = [(r[f"first_{key}_s"], r["recording"]) for r in ok
                 if r[f"first_{key}_s"] is not None]
        if first:
            t, name = min(first)
            total[f"first_{key}_s"], total[f"first_{key}"] = t, name
    return total


def write_table(out_dir: Path, rows: list[dict[str, Any]], total: dict[str, Any]
                ) -> list[Path]:
    """``campaign.csv`` and ``campaign.json`` (the rows, then the total)."""
    from ..sweep.tables import (
        write_json_atomic,  # only when a campaign runs: every CLI start imports this module
    )

    public = [{c: r.get(c) for c in COLUMNS} for r in [*rows, total]]
    csv_path = out_dir / f"{TABLE}.csv"
    tmp = csv_path.with_suffix(".csv.tmp")
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        w.writerows({k: ("" if v is None else v) for k, v in r.items()} for r in public)
    os.replace(tmp, csv_path)
    json_path = write_json_atomic(out_dir / f"{TABLE}.json",
                                  {"recordings": public[:-1], "total": public[-1]})
    return [csv_path, json_path]


def run_campaign(paths: Iterable[Path], out_dir: Path, *, case_file: str | None = None,
                 overrides: Sequence[str] = (), settings: Any = None,
                 scheduler: str | None = None, workers: int | None = None,
                 resume: bool = False, stream: TextIO | None = None) -> Campaign:
    """Replay every recording of ``paths`` into ``out_dir`` and write the campaign table.

    ``scheduler``: ``tcp://HOST:PORT`` of a running Dask scheduler (its workers must import
    drillriser_ros and see the same files); None: a loopback LocalCluster of ``workers``
    processes (default one per core, at most one per recording); ``workers=0``: in this
    process. ``resume`` skips recordings whose output and row are there.
    """
    from ..replay import (
        ReplaySettings,  # only when a campaign runs: every CLI start imports this module
    )
    from ..sweep.runner import (  # only when a campaign runs: every CLI start imports this module
        dask_client,
        default_workers,
    )
    from ..sweep.tables import (
        write_json_atomic,  # only when a campaign runs: every CLI start imports this module
    )

    inputs = list(paths)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    settings = settings or ReplaySettings()
    tasks = [ReplayTask(i, str(p), str(out_dir / f"{stem}.mcap"), case_file, tuple(overrides),
                        settings)
             for i, (p, stem) in enumerate(zip(inputs, output_names(inputs), strict=True))]
    rows: dict[int, dict[str, Any]] = {}
    todo = []
    for t in tasks:
        stem = Path(t.out).stem
        if resume and is_done(out_dir, stem):
            rows[t.index] = json.loads((out_dir / f"{stem}.json").read_text())
        else:
            todo.append(t)
    bar = CampaignProgress(len(tasks), len(tasks) - len(todo), stream)
    run = Campaign(rows=[], total={}, skipped=len(tasks) - len(todo))

    def finished(task: ReplayTask, row: dict[str, Any]) -> None:
        rows[task.index] = row
        write_json_atomic(out_dir / f"{Path(task.out).stem}.json", row)
        bar.finished(row)

    if not todo:
        run.scheduler = "none (every recording done)"
    elif workers == 0:
        run.scheduler = "in-process"
        for t in todo:
            finished(t, replay_task(t))
    else:
        n = default_workers(len(todo)) if workers is None else workers
        with dask_client(scheduler, n) as client:
            from distributed import as_completed  # Dask is optional (sweep extra)

            run.scheduler = scheduler or client.scheduler.address
            futures = {client.submit(replay_task, t, key=f"drillriser-replay-{t.index}-"
                                     f"{Path(t.out).stem}", pure=False): t for t in todo}
            for fut in as_completed(futures):
                task = futures[fut]
                try:
                    row = fut.result()
                except Exception as exc:  # noqa: BLE001 - a lost worker fails its recording
                    row = {c: None for c in COLUMNS}
                    row.update(recording=task.recording, output="", status="failed",
                               error=f"worker error: {type(exc).__name__}: {exc}",
                               first_warn="", first_error="", fatigue_damage_pipe="",
                               wall_time_s=0.0)
                finished(task, row)
                fut.release()
    run.rows = [rows[t.index] for t in tasks]
    run.failed = sum(1 for r in run.rows if r["status"] == "failed")
    run.total = _total(run.rows)
    run.tables = write_table(out_dir, run.rows, run.total)
    return run
