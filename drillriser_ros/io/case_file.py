"""Reading case files (YAML) and ``--set key=value`` overrides into a validated Case."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import yaml

from ..case.checks import case_from_dict
from ..case.schema import Case, ConfigError, apply_overrides, case_to_dict
from ..engine.plausibility import check_physics
from . import safe_yaml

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
    """A --set value as YAML scalar (numbers, true/false, lists); 'nan' is kept to be rejected.

    Parsed by the strict reader of :mod:`.safe_yaml` (no aliases, bounded nesting).
    """
    value = safe_yaml.loads(text, f"value {_short(text)}")
    if isinstance(value, float) and math.isnan(value):
        raise ConfigError(f"value {text!r}: NaN is not allowed")
    return value


def parse_overrides(items: Iterable[str]) -> dict[str, Any]:
    """``["riser.top_tension_ratio=1.4", ...]`` -> {dotted key: value}."""
    out: dict[str, Any] = {}
    for item in items:
        if "=" not in item:
            raise ConfigError(f"--set expects key=value, got {_short(item)}")
        key, text = item.split("=", 1)
        key = key.strip()
        if not key:
            raise ConfigError(f"--set expects key=value, got {_short(item)}")
        out[key] = parse_value(text.strip())
    return out


def _short(text: str, limit: int = 40) -> str:
    return repr(text) if len(text) <= limit else repr(text[:limit - 3] + "...")


def read_case_mapping(path: str | Path) -> dict[str, Any]:
    """The raw mapping of a YAML case file, read by the strict reader of :mod:`.safe_yaml`.

    Raises
    ------
    ConfigError
        The file is not UTF-8 YAML within the reader's bounds, is empty (an empty case file
        is refused rather than silently running the built-in defaults) or is not a mapping.
    """
    p = Path(path)
    data = safe_yaml.loads(safe_yaml.read_text(p, "case file"), str(p))
    if data is None:
        raise ConfigError(f"{p}: the case file is empty (write at least one key, e.g. "
                          f"'name: my_case'; config/cases/ has complete examples)")
    if not isinstance(data, dict):
        raise ConfigError(f"{p}: a case file must be a mapping of keys, got {type(data).__name__}")
    return data


def load_case(path: str | Path | None = None, overrides: Mapping[str, Any] | None = None
              ) -> Case:
    """Validated case from a YAML file (default: the paper's 2000 m case) plus overrides:
    the schema's ranges, :mod:`~drillriser_ros.case.checks` and the physical plausibility of
    :func:`~drillriser_ros.engine.plausibility.check_physics`."""
    data = read_case_mapping(default_case_path() if path is None else path)
    apply_overrides(data, overrides or {})  # i10: one top-tension form replaces the other
    try:
        case = case_from_dict(data)
        check_physics(case)
        return case
    except ConfigError as exc:
        where = f"{path}: " if path is not None else ""
        raise ConfigError(f"{where}{exc}") from None


def dump_case(case: Case) -> str:
    """YAML text of a case (every value explicit), e.g. to embed in outputs."""
    data = case_to_dict(case)
    return yaml.safe_dump(data, sort_keys=False)
