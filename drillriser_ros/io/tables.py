"""CSV and JSON writers for analysis results (column names carry their units).

CSV files are plain comma-separated text with one header line; floats are written with
Python's shortest round-trip representation, so a value read back equals the one written.
JSON is strict (RFC 8259): NaN is written as ``null`` and infinities as the strings
``"inf"`` / ``"-inf"`` (which :func:`drillriser_ros.case.checks.case_from_dict` reads back).
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np


def _cell(value: Any) -> str:
    """Text of one CSV cell."""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    text = str(value)
    if any(c in text for c in ',"\n'):
        text = '"' + text.replace('"', '""') + '"'
    return text


def write_csv(path: str | Path, columns: Mapping[str, Sequence[Any] | np.ndarray]) -> Path:
    """Write equal-length ``columns`` (name -> values) as a CSV file with a header line.

    Parameters
    ----------
    path
        Output file; its directory must exist.
    columns
        Ordered mapping of column name (unit in the name, e.g. ``riser_moment_Nm``) to a
        1-D sequence of numbers or strings; all columns must have the same length.

    Returns
    -------
    Path
        The path written.
    """
    names = list(columns)
    if not names:
        raise ValueError("write_csv needs at least one column")
    data = [np.asarray(columns[k]) if not isinstance(columns[k], list) else columns[k]
            for k in names]
    lengths = {len(c) for c in data}
    if len(lengths) != 1:
        sizes = ", ".join(f"{k}={len(c)}" for k, c in zip(names, data, strict=True))
        raise ValueError(f"CSV columns differ in length: {sizes}")
    rows = [",".join(names)]
    cols = [c.tolist() if isinstance(c, np.ndarray) else list(c) for c in data]
    for row in zip(*cols, strict=True):
        rows.append(",".join(_cell(v) for v in row))
    p = Path(path)
    p.write_text("\n".join(rows) + "\n", encoding="utf-8")
    return p


def jsonable(value: Any) -> Any:
    """``value`` converted to plain JSON types (numpy scalars/arrays, tuples, Paths, inf)."""
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if math.isnan(v):
            return None
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return v
    if isinstance(value, Path):
        return str(value)
    return value


def write_json(path: str | Path, data: Mapping[str, Any]) -> Path:
    """Write ``data`` as indented, strict JSON (see the module docstring for inf and NaN)."""
    p = Path(path)
    p.write_text(json.dumps(jsonable(data), indent=2, allow_nan=False) + "\n", encoding="utf-8")
    return p


def read_csv(path: str | Path) -> dict[str, np.ndarray]:
    """Read a numeric CSV written by :func:`write_csv` into name -> float array.

    Non-numeric columns come back as arrays of strings.
    """
    with Path(path).open(newline="", encoding="utf-8") as fh:
        rows = [r for r in csv.reader(fh) if r]
    names, cells = rows[0], rows[1:]
    out: dict[str, np.ndarray] = {}
    for j, name in enumerate(names):
        col = [row[j] for row in cells]
        try:
            out[name] = np.array([float(c) for c in col])
        except ValueError:
            out[name] = np.array(col)
    return out
