"""Reading case files (YAML) and ``--set key=value`` overrides into a validated Case."""

from __future__ import annotations

import dataclasses
import difflib
import errno
import math
import os
import re
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import yaml

from ..case.checks import case_from_dict
from ..case.schema import Case, ConfigError, apply_overrides, case_to_dict, from_dict, set_dotted
from ..engine.plausibility import check_physics
from . import safe_yaml

#: Directory of the case files shipped with the package (source tree or installed share/).
CASES_DIR = Path(__file__).resolve().parents[2] / "config" / "cases"


def default_case_path() -> Path:
    """The paper's 2000 m case file, from the source tree or the installed share directory."""
    candidates = [CASES_DIR / "paper_2000m.yaml"]
    try:  # colcon / ament install
        # ament_index_python is optional: it comes with ROS 2 (a ROS install or the ros extra)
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


def parse_set_options(items: Iterable[str]) -> tuple[dict[str, Any], dict[str, str]]:
    """``--set`` items -> (overrides as :func:`parse_overrides`, {key: the item as typed,
    ``"--set key=value"``}) for messages that name what the user wrote."""
    items = list(items)
    overrides = parse_overrides(items)
    typed = {item.split("=", 1)[0].strip(): f"--set {item}" for item in items}
    return overrides, typed


def case_keys(cls: type = Case, prefix: str = "") -> list[str]:
    """Every dotted key a case file or ``--set`` may name (numbers, switches, names, tables)."""
    keys: list[str] = []
    for f in dataclasses.fields(cls):
        default = f.default_factory() if f.default_factory is not dataclasses.MISSING \
            else f.default
        if dataclasses.is_dataclass(default):
            keys += case_keys(type(default), f"{prefix}{f.name}.")
        else:
            keys.append(prefix + f.name)
    return keys


def check_override(key: str, value: Any, given_as: str | None = None) -> None:
    """Refuse an override that no case accepts: an unknown key (with the closest keys as a
    suggestion) or a value of the wrong type or out of the key's range.

    ``given_as`` is how the user wrote it (``"--set riser.top_tension_ratio=1.3"``,
    ``"--duration-periods 0"``); the message then starts with it instead of the key.
    Cross-field checks (one value against another) are left to :func:`load_case`.

    Raises
    ------
    ConfigError
        Naming ``given_as`` (else the key), the value and the allowed range.
    """
    head = given_as if given_as is not None else key
    keys = case_keys()
    if key not in keys:
        if any(k.startswith(key + ".") for k in keys):
            raise ConfigError(f"{head}: {key} is a section, not a value (set one of its "
                              f"keys, e.g. {next(k for k in keys if k.startswith(key + '.'))})")
        section, _, name = key.rpartition(".")
        beside = [k for k in keys if k.rpartition(".")[0] == section]
        close = [f"{section}.{n}" if section else n for n in difflib.get_close_matches(
            name, [k.rpartition(".")[2] for k in beside], n=2, cutoff=0.75)]
        close = close or difflib.get_close_matches(key, keys, n=3, cutoff=0.75)
        if close:
            raise ConfigError(f"{head}: unknown key {key}; did you mean {' or '.join(close)}?")
        raise ConfigError(f"{head}: unknown key {key} (allowed here: "
                          f"{', '.join(_names_beside(key, keys))})")
    data: dict[str, Any] = {}
    set_dotted(data, key, value)
    try:
        from_dict(Case, data)
    except ConfigError as exc:
        text = str(exc)
        if given_as is None:
            raise
        m = re.match(re.escape(key) + r" = .*? (is out of range .*)$", text)
        if m:
            raise ConfigError(f"{given_as} {m.group(1)}") from None
        if text.startswith(key + ": "):
            text = text[len(key) + 2:]
        raise ConfigError(f"{given_as}: {text}") from None


def _names_beside(key: str, keys: list[str]) -> list[str]:
    """The names allowed at the deepest section of ``key`` that exists."""
    parts = key.split(".")[:-1]
    while True:
        prefix = "".join(p + "." for p in parts)
        names = sorted({k[len(prefix):].split(".")[0] for k in keys if k.startswith(prefix)})
        if names or not parts:
            return names
        parts.pop()


def _short(text: str, limit: int = 40) -> str:
    return repr(text) if len(text) <= limit else repr(text[:limit - 3] + "...")


def read_case_mapping(path: str | Path) -> dict[str, Any]:
    """The raw mapping of a YAML case file, read by the strict reader of :mod:`.safe_yaml`.

    Raises
    ------
    FileNotFoundError
        No file at ``path`` (``exc.filename`` is the path).
    ConfigError
        The file is not UTF-8 YAML within the reader's bounds, is empty (an empty case file
        is refused rather than silently running the built-in defaults) or is not a mapping.
    """
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(errno.ENOENT, os.strerror(errno.ENOENT), str(p))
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
    apply_overrides(data, overrides or {})  # one top-tension form replaces the other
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
