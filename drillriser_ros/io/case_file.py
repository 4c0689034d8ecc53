"""Reading case files (YAML) and ``--set key=value`` overrides into a validated Case."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import yaml

from ..model.config import (
    Case,
    ConfigError,
    apply_overrides,
    case_from_dict,
    case_to_dict,
)

#: Directory of the case files shipped with the package (source tree or installed share/).
CASES_DIR = Path(__file__).resolve().parents[2] / "config" / "cases"


def default_case_path() -> Path:
    """The paper's 2000 m case file, from the source tree or the installed share directory."""
    candidates = [CASES_DIR / "paper_2000m.yaml"]
    try:  # colcon / ament install
        from ament_index_python.packages import get_package_share_directory

        candidates.append(Path(get_package_share_directory("drillriser_ros")) / "config" /
                          "cases" / "paper_2000m.yaml")
    except Exception:  # noqa: BLE001 - ament index absent or package not installed
        pass
    for c in candidates:
        if c.is_file():
            return c
    raise FileNotFoundError("the default case config/cases/paper_2000m.yaml was not found")


def parse_value(text: str) -> Any:
    """A --set value as YAML scalar (numbers, true/false, lists); 'nan' is kept to be rejected."""
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"cannot parse value {text!r}: {exc}") from None
    if isinstance(value, float) and math.isnan(value):
        raise ConfigError(f"value {text!r}: NaN is not allowed")
    return value


def parse_overrides(items: Iterable[str]) -> dict[str, Any]:
    """``["riser.top_tension_ratio=1.4", ...]`` -> {dotted key: value}."""
    out: dict[str, Any] = {}
    for item in items:
        if "=" not in item:
            raise ConfigError(f"--set expects key=value, got {item!r}")
        key, text = item.split("=", 1)
        key = key.strip()
        if not key:
            raise ConfigError(f"--set expects key=value, got {item!r}")
        out[key] = parse_value(text.strip())
    return out


def read_case_mapping(path: str | Path) -> dict[str, Any]:
    """The raw mapping of a YAML case file."""
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f"case file {p} does not exist")
    if p.is_dir():
        raise IsADirectoryError(f"case file {p} is a directory")
    try:
        data = yaml.safe_load(p.read_text())
    except yaml.YAMLError as exc:
        raise ConfigError(f"{p}: not valid YAML ({str(exc).splitlines()[0]})") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{p}: a case file must be a mapping of keys, got {type(data).__name__}")
    return data


def load_case(path: str | Path | None = None, overrides: Mapping[str, Any] | None = None
              ) -> Case:
    """Validated case from a YAML file (default: the paper's 2000 m case) plus overrides."""
    data = read_case_mapping(default_case_path() if path is None else path)
    apply_overrides(data, overrides or {})  # i10: one top-tension form replaces the other
    try:
        return case_from_dict(data)
    except ConfigError as exc:
        where = f"{path}: " if path is not None else ""
        raise ConfigError(f"{where}{exc}") from None


def dump_case(case: Case) -> str:
    """YAML text of a case (every value explicit), e.g. to embed in outputs."""
    data = case_to_dict(case)
    return yaml.safe_dump(data, sort_keys=False)
