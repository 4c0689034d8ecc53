"""Sweep result files: one pair of files per case, and the tidy tables of a whole sweep.

Layout of a sweep directory ``DIR``::

    DIR/sweep.json                 the sweep (file, cases in order, ids, labels, parameters)
    DIR/cases/<case_id>.parquet    per-node envelope columns of one case (.csv without pyarrow)
    DIR/cases/<case_id>.json       status, error, summary scalars, window time series, case
    DIR/results.parquet            one row per case x node level (tidy)
    DIR/summary.parquet            one row per case
    DIR/series.parquet             one row per case x time step of the window (simulate)

Every file is written to a temporary name and renamed into place (atomic on POSIX), and the
case's JSON is written last: a case counts as done when its JSON exists, says ``ok``, and
its node table exists. Tables are Parquet when pyarrow is installed, else CSV.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..io.tables import jsonable
from .execute import CaseResult
from .spec import RESULT_SCHEMA

if TYPE_CHECKING:  # pragma: no cover - typing only
    import pandas as pd

#: Table names of a sweep directory.
TABLES = ("results", "summary", "series")


def table_format() -> str:
    """``parquet`` when pyarrow can be imported, else ``csv``."""
    try:
        import pyarrow  # noqa: F401 - pyarrow is optional: only probed here
    except ImportError:
        return "csv"
    return "parquet"


def _atomic(path: Path, write: Callable[[Path], None]) -> Path:
    """Call ``write(tmp)`` on a temporary file beside ``path``, then rename it to ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        write(Path(tmp))
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_json_atomic(path: Path, data: Mapping[str, Any]) -> Path:
    """Strict JSON (NaN as null, inf as "inf"), written atomically."""
    text = json.dumps(jsonable(data), indent=1, allow_nan=False) + "\n"
    return _atomic(path, lambda p: p.write_text(text, encoding="utf-8"))


def write_frame(path_stem: Path, frame: pd.DataFrame, fmt: str | None = None) -> Path:
    """Write ``frame`` as ``<stem>.parquet`` (or ``.csv``) atomically; returns the path."""
    fmt = fmt or table_format()
    path = path_stem.with_suffix(f".{fmt}")
    if fmt == "parquet":
        return _atomic(path, lambda p: frame.to_parquet(p, index=False))
    return _atomic(path, lambda p: frame.to_csv(p, index=False))


def read_frame(path_stem: Path) -> pd.DataFrame | None:
    """``<stem>.parquet`` or ``<stem>.csv`` as a DataFrame, or None when neither exists."""
    import pandas as pd  # pandas is optional (sweep extra) and slow to import

    pq, csv = path_stem.with_suffix(".parquet"), path_stem.with_suffix(".csv")
    if pq.is_file():
        return pd.read_parquet(pq)
    if csv.is_file():
        return pd.read_csv(csv, keep_default_na=False, na_values=["nan", "NaN", ""])
    return None


def case_paths(out: Path, case_id: str) -> tuple[Path, Path]:
    """(JSON file, node-table stem) of a case."""
    return out / "cases" / f"{case_id}.json", out / "cases" / case_id


def write_case(out: Path, res: CaseResult, meta: Mapping[str, Any]) -> Path:
    """Write the files of one finished case (node table first, JSON last); returns the JSON."""
    import pandas as pd  # pandas is optional (sweep extra) and slow to import

    js, stem = case_paths(out, res.case_id)
    fmt = table_format()
    if res.status == "ok":
        write_frame(stem, pd.DataFrame({k: np.asarray(v) for k, v in res.nodes.items()}), fmt)
    data = {"schema": RESULT_SCHEMA, "case_id": res.case_id, "index": res.index,
            "label": res.label, "status": res.status, "error": res.error,
            "detail": res.detail, "wall_time_s": res.wall_time_s, "summary": res.summary,
            "table_format": fmt if res.status == "ok" else None,
            "series": {k: np.asarray(v).tolist() for k, v in res.series.items()}}
    data.update(meta)
    return write_json_atomic(js, data)


def read_case(out: Path, case_id: str) -> dict[str, Any] | None:
    """The JSON of a case, or None when it is missing or unreadable."""
    js, _stem = case_paths(out, case_id)
    try:
        return json.loads(js.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def is_done(out: Path, case_id: str) -> bool:
    """Whether a case finished ``ok`` earlier (its JSON says so and its node table exists)."""
    data = read_case(out, case_id)
    if not data or data.get("status") != "ok" or data.get("schema") != RESULT_SCHEMA or \
            data.get("case_id") != case_id:
        return False
    _js, stem = case_paths(out, case_id)
    return stem.with_suffix(f".{data.get('table_format')}").is_file()


def _key_columns(entry: Mapping[str, Any], param_keys: Sequence[str]) -> dict[str, Any]:
    cols: dict[str, Any] = {"case_index": entry["index"], "case_id": entry["case_id"],
                            "label": entry["label"]}
    params = entry.get("parameters", {})
    for k in param_keys:
        cols[k] = params.get(k)
    return cols


def collect(out: Path, entries: Sequence[Mapping[str, Any]], param_keys: Sequence[str]
            ) -> dict[str, Path]:
    """Build results / summary / series tables from the case files, in ``entries`` order.

    ``entries`` are the cases of the sweep (index, case_id, label, parameters). Cases
    without files (not run) get a summary row with status ``missing``.
    """
    import pandas as pd  # pandas is optional (sweep extra) and slow to import

    results, summary, series = [], [], []
    for entry in entries:
        key = _key_columns(entry, param_keys)
        data = read_case(out, entry["case_id"])
        if data is None:
            summary.append({**key, "status": "missing", "error": "not run",
                            "wall_time_s": np.nan})
            continue
        row = {**key, "status": data["status"], "error": data["error"],
               "wall_time_s": data["wall_time_s"]}
        row.update(data.get("summary", {}))
        summary.append(row)
        if data["status"] != "ok":
            continue
        nodes = read_frame(case_paths(out, entry["case_id"])[1])
        if nodes is not None:
            nodes = nodes.copy()
            for i, (k, v) in enumerate(key.items()):
                nodes.insert(i, k, [v] * len(nodes))
            results.append(nodes)
        s = data.get("series") or {}
        if s.get("time_s"):
            frame = pd.DataFrame(s)
            t = frame["time_s"].to_numpy()
            frame.insert(1, "window_time_s", t - t[0])
            for i, (k, v) in enumerate(key.items()):
                frame.insert(i, k, [v] * len(frame))
            series.append(frame)
    fmt = table_format()
    written = {"summary": write_frame(out / "summary", pd.DataFrame(summary), fmt)}
    for name, frames in (("results", results), ("series", series)):
        for old in (out / f"{name}.parquet", out / f"{name}.csv"):  # never leave a stale one
            old.unlink(missing_ok=True)
        if frames:
            written[name] = write_frame(out / name, pd.concat(frames, ignore_index=True), fmt)
    return written
