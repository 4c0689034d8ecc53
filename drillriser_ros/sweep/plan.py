"""From a sweep file on disk to the list of tasks to run (reads the sweep and case files).

Base case files are looked up relative to the sweep file first, then among the package's
case files (``config/cases``), so ``base: paper_2000m.yaml`` works from anywhere.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..case.schema import ConfigError
from ..io import safe_yaml
from ..io.case_file import CASES_DIR, default_case_path, read_case_mapping
from .execute import Task
from .spec import (
    CASE_FILE_KEY,
    SweepSpec,
    case_id,
    expand,
    parse_sweep,
    resolve,
    resolved_values,
)


@dataclass(frozen=True)
class Plan:
    """A sweep ready to run: its spec, tasks in order and one table entry per task."""

    path: Path
    spec: SweepSpec
    tasks: tuple[Task, ...]
    #: Per task: index, case_id, label, base file, parameters (resolved values by key).
    entries: tuple[dict[str, Any], ...]

    def meta(self) -> dict[str, Any]:
        """What ``DIR/sweep.json`` holds."""
        return {"sweep_file": str(self.path), "name": self.spec.name,
                "description": self.spec.description, "mode": self.spec.mode,
                "parameters": list(self.spec.parameter_keys),
                "analysis": {"type": self.spec.analysis.type,
                             "duration_periods": self.spec.analysis.duration_periods,
                             "window_periods": self.spec.analysis.window_periods,
                             "count": self.spec.analysis.count},
                "fixed": dict(self.spec.fixed), "cases": list(self.entries)}


def find_case_file(name: str, sweep_dir: Path) -> Path:
    """A base case file: relative to the sweep file, else in the package's config/cases."""
    p = Path(name)
    candidates = [p] if p.is_absolute() else [sweep_dir / p, CASES_DIR / p]
    for c in candidates:
        if c.is_file():
            return c
    tried = ", ".join(str(c) for c in candidates)
    raise FileNotFoundError(f"case file {name!r} not found (tried {tried})")


def read_sweep_mapping(path: Path) -> Any:
    """The parsed YAML of a sweep file."""
    # the one strict reader of user YAML (drillriser_ros.io.safe_yaml)
    return safe_yaml.loads(safe_yaml.read_text(path, "sweep file"), str(path))


def apply_command_line(data: Any, overrides: Mapping[str, Any] | None = None,
                       analysis: Mapping[str, Any] | None = None) -> Any:
    """The sweep mapping with command-line changes: ``--set`` overrides join ``set`` (and win),
    ``analysis`` entries replace the file's (a new ``type`` replaces the whole section)."""
    if not isinstance(data, Mapping) or not (overrides or analysis):
        return data
    data = dict(data)
    if overrides:
        fixed = data.get("set") or {}
        data["set"] = {**(fixed if isinstance(fixed, Mapping) else {}), **overrides}
    if analysis:
        old = data.get("analysis") or {}
        old = {"type": old} if isinstance(old, str) else dict(old)
        if "type" in analysis and analysis["type"] != old.get("type", "static"):
            old = {}
        data["analysis"] = {**old, **analysis}
    return data


def plan_sweep(path: str | Path, overrides: Mapping[str, Any] | None = None,
               analysis: Mapping[str, Any] | None = None) -> Plan:
    """Read and validate ``path``, read its base case files and expand it into tasks.

    ``overrides`` (dotted case keys) and ``analysis`` (type, duration_periods, ...) change
    the sweep file as :func:`apply_command_line` says.

    Raises
    ------
    ConfigError
        For an invalid sweep file (the message names the key).
    FileNotFoundError
        For a missing sweep or base case file.
    """
    path = Path(path)
    try:
        spec = parse_sweep(apply_command_line(read_sweep_mapping(path), overrides, analysis))
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    cache: dict[str | None, tuple[Path, Mapping[str, Any]]] = {}

    def base_of(name: str | None) -> tuple[Path, Mapping[str, Any]]:
        if name not in cache:
            f = default_case_path() if name is None else find_case_file(name, path.parent)
            cache[name] = (f, read_case_mapping(f))
        return cache[name]

    tasks, entries = [], []
    keys = spec.parameter_keys
    for c in expand(spec):
        base_path, mapping = base_of(c.base)
        raw = resolve(c, mapping)
        cid = case_id(raw, spec.analysis, spec.outputs)
        params = resolved_values(raw, keys)
        if CASE_FILE_KEY in keys:
            params[CASE_FILE_KEY] = str(c.varied.get(CASE_FILE_KEY, c.base))
        tasks.append(Task(c.index, cid, c.label, raw, spec.analysis, spec.outputs))
        entries.append({"index": c.index, "case_id": cid, "label": c.label,
                        "base": str(base_path), "varied": dict(c.varied),
                        "parameters": params})
    ids = [e["case_id"] for e in entries]
    dup = sorted({i for i in ids if ids.count(i) > 1})
    if dup:
        same = [e["label"] for e in entries if e["case_id"] == dup[0]]
        raise ConfigError(f"{path}: cases {', '.join(same)} resolve to the same case "
                          f"(id {dup[0]}); remove the duplicate")
    return Plan(path, spec, tuple(tasks), tuple(entries))
