"""Sweep files: parsing, validation and expansion into cases (pure: no file or engine access).

A sweep file is a YAML mapping::

    name: design_parameters            # short name for outputs
    description: ...                   # optional free text
    base: paper_2000m.yaml             # base case (relative to the sweep file, or a file
                                       # name in the package's config/cases)
    cases: [paper_200m.yaml, ...]      # optional: base case files as the varied thing
    set: {vessel.offset_x: 40.0}       # optional: fixed overrides applied to every case
    mode: one_at_a_time                # factorial | zipped | one_at_a_time
    parameters:                        # dotted case keys, as in --set
      riser.wall_thickness: [0.0254]                 # a list of values
      water_depth: {start: 300, stop: 500, num: 3}   # an inclusive linear range
      riser.top_tension_ratio: {values: [1.4], labels: [more top tension]}
    analysis:
      type: simulate                   # static | simulate | modes
      duration_periods: 20             # simulate: overrides time.duration_periods
      window_periods: 5                # simulate: overrides time.window_periods
      count: 10                        # modes: number of modes
    outputs:
      quantities: [riser_deflection_m, ...]   # per-node envelope quantities (default: all)
      series: [lower_flex_joint_deg, ...]     # window time series kept (default: all)

Modes of combination:

* ``factorial``: every combination of the varied values (``cases`` counts as one dimension);
* ``zipped``: the i-th value of every parameter together (all lists of equal length);
* ``one_at_a_time``: the standard case (``base`` with ``set``) first, then each value of
  each parameter in turn with the others at their standard values (the paper's design study);
  ``cases`` entries are variants that replace the base file.

Only the keys are checked here (they must name case fields); values are checked when a case
is resolved, so that one bad value fails its case alone (see :mod:`.execute`).
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from itertools import product
from pathlib import PurePath
from typing import Any, get_type_hints

from ..case.checks import case_from_dict
from ..case.schema import Case, ConfigError, case_to_dict, set_dotted
from ..engine.analysis import DS_QUANTITIES, NODE_QUANTITIES, SERIES

#: Version of the per-case result layout; part of every case id, so that a change of layout
#: makes ``--resume`` recompute instead of mixing old and new files.
RESULT_SCHEMA = 2
#: Ways of combining the varied parameters.
MODES = ("factorial", "zipped", "one_at_a_time")
#: Analyses a sweep can run.
ANALYSES = ("static", "simulate", "modes")
#: Keys allowed at the top of a sweep file.
TOP_KEYS = ("name", "description", "base", "cases", "set", "mode", "parameters", "analysis",
            "outputs", "standard_label")
#: Keys allowed in ``analysis`` (per type).
ANALYSIS_KEYS = {"static": ("type",), "simulate": ("type", "duration_periods", "window_periods"),
                 "modes": ("type", "count")}
#: Default number of modes of a ``modes`` sweep.
DEFAULT_MODE_COUNT = 10
#: Largest number of cases a sweep may expand to (a guard against typos in ranges).
MAX_CASES = 10000
#: The column of the varied base case file.
CASE_FILE_KEY = "case_file"
#: Label of the standard case of a one_at_a_time sweep (unless the file says otherwise).
STANDARD_LABEL = "standard"
#: Per-node quantities a sweep can keep.
ALL_QUANTITIES = tuple(NODE_QUANTITIES) + tuple(DS_QUANTITIES)
#: Time-series channels a sweep can keep.
ALL_SERIES = tuple(SERIES)


def case_keys(cls: type = Case, prefix: str = "") -> tuple[str, ...]:
    """Every dotted leaf key of a case (``water_depth``, ``riser.wall_thickness``, ...)."""
    keys: list[str] = []
    hints = get_type_hints(cls)
    for f in dataclasses.fields(cls):
        hint = hints[f.name]
        if dataclasses.is_dataclass(hint):
            keys += case_keys(hint, prefix + f.name + ".")  # type: ignore[arg-type]
        else:
            keys.append(prefix + f.name)
    return tuple(keys)


CASE_KEYS = frozenset(case_keys())


@dataclass(frozen=True)
class Analysis:
    """What each case runs."""

    #: ``static``, ``simulate`` or ``modes``.
    type: str = "static"
    #: Simulate: duration and window in wave periods (None: the case's own values) [-].
    duration_periods: float | None = None
    window_periods: float | None = None
    #: Modes: how many of the lowest modes [-].
    count: int = DEFAULT_MODE_COUNT

    def overrides(self) -> dict[str, Any]:
        """Case overrides implied by the analysis options."""
        out: dict[str, Any] = {}
        if self.type == "simulate":
            if self.duration_periods is not None:
                out["time.duration_periods"] = self.duration_periods
            if self.window_periods is not None:
                out["time.window_periods"] = self.window_periods
        return out


@dataclass(frozen=True)
class Outputs:
    """What each case keeps."""

    #: Per-node quantities whose envelopes go into the result table.
    quantities: tuple[str, ...] = ALL_QUANTITIES
    #: Time-series channels kept over the analysis window (simulate only).
    series: tuple[str, ...] = ALL_SERIES


@dataclass(frozen=True)
class Dimension:
    """One varied thing: a case key (or :data:`CASE_FILE_KEY`) and its values."""

    key: str
    values: tuple[Any, ...]
    #: A legend label per value ('' : made from key and value).
    labels: tuple[str, ...] = ()

    def label(self, i: int) -> str:
        """Label of the i-th value."""
        if self.labels:
            return self.labels[i]
        v = self.values[i]
        if self.key == CASE_FILE_KEY:
            return PurePath(str(v)).stem
        return f"{self.key}={v:g}" if isinstance(v, float) else f"{self.key}={v}"


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep file."""

    name: str
    #: Base case file as written (resolved by the loader), or None for the package default.
    base: str | None
    mode: str
    dimensions: tuple[Dimension, ...]
    analysis: Analysis
    outputs: Outputs
    #: Fixed overrides applied to every case.
    fixed: Mapping[str, Any] = field(default_factory=dict)
    description: str = ""
    standard_label: str = STANDARD_LABEL

    @property
    def parameter_keys(self) -> tuple[str, ...]:
        """The varied keys, in file order (the table's parameter columns)."""
        return tuple(d.key for d in self.dimensions)


@dataclass(frozen=True)
class CaseSpec:
    """One expanded case, before its base file is read."""

    #: Position in the sweep (the order of every output) [-].
    index: int
    label: str
    #: Base case file of this case (as written in the sweep file), None: the default.
    base: str | None
    #: Overrides of this case: the sweep's fixed ones, the analysis ones, then the varied.
    overrides: Mapping[str, Any]
    #: The varied values of this case (key -> value; only the keys it changes).
    varied: Mapping[str, Any]


# ---------------------------------------------------------------------- parsing
def _err(where: str, text: str) -> ConfigError:
    return ConfigError(f"sweep file key {where}: {text}")


def _number_list(where: str, values: Any) -> tuple[Any, ...]:
    if not isinstance(values, (list, tuple)) or not values:
        raise _err(where, f"expected a non-empty list of values, got {values!r}")
    out = []
    for v in values:
        if isinstance(v, float) and math.isnan(v):
            raise _err(where, "NaN is not allowed")
        if isinstance(v, (dict, list)):
            raise _err(where, f"values must be scalars, got {v!r}")
        out.append(float(v) if isinstance(v, int) and not isinstance(v, bool) else v)
    return tuple(out)


def _range(where: str, spec: Mapping[str, Any]) -> tuple[float, ...]:
    unknown = sorted(set(spec) - {"start", "stop", "num"})
    if unknown:
        raise _err(f"{where}.{unknown[0]}", "unknown key (a range has start, stop, num)")
    for k in ("start", "stop", "num"):
        if k not in spec:
            raise _err(f"{where}.{k}", "missing (a range needs start, stop and num)")
    try:
        start, stop = float(spec["start"]), float(spec["stop"])
    except (TypeError, ValueError):
        raise _err(where, f"start and stop must be numbers, got {spec!r}") from None
    num = spec["num"]
    if isinstance(num, bool) or not isinstance(num, (int, float)) or num != int(num) \
            or num < 1:
        raise _err(f"{where}.num", f"must be an integer >= 1, got {num!r}")
    num = int(num)
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise _err(where, "start and stop must be finite")
    if num == 1:
        return (start,)
    step = (stop - start) / (num - 1)
    return tuple(start + i * step if i < num - 1 else stop for i in range(num))


def _dimension(key: str, spec: Any) -> Dimension:
    where = f"parameters.{key}"
    if key not in CASE_KEYS:
        raise _err(where, f"{key!r} is not a case key (see `drillriser params` or "
                          f"docs/sweeps.md; e.g. water_depth, riser.wall_thickness)")
    labels: tuple[str, ...] = ()
    if isinstance(spec, Mapping):
        if "values" in spec:
            unknown = sorted(set(spec) - {"values", "labels"})
            if unknown:
                raise _err(f"{where}.{unknown[0]}", "unknown key (allowed: values, labels)")
            values = _number_list(f"{where}.values", spec["values"])
            if "labels" in spec:
                raw = spec["labels"]
                if not isinstance(raw, (list, tuple)) or len(raw) != len(values):
                    raise _err(f"{where}.labels", f"expected {len(values)} labels, "
                                                  f"got {raw!r}")
                labels = tuple(str(x) for x in raw)
        else:
            values = _range(where, spec)
    else:
        values = _number_list(where, spec)
    return Dimension(key, values, labels)


def _cases_dimension(spec: Any) -> Dimension:
    if not isinstance(spec, (list, tuple)) or not spec:
        raise _err("cases", f"expected a non-empty list of case files, got {spec!r}")
    files, labels = [], []
    for i, item in enumerate(spec):
        if isinstance(item, Mapping):
            unknown = sorted(set(item) - {"file", "label"})
            if unknown or "file" not in item:
                raise _err(f"cases[{i}]", "expected a file name or {file: ..., label: ...}")
            files.append(str(item["file"]))
            labels.append(str(item.get("label", PurePath(str(item["file"])).stem)))
        elif isinstance(item, str) and item:
            files.append(item)
            labels.append(PurePath(item).stem)
        else:
            raise _err(f"cases[{i}]", f"expected a case file name, got {item!r}")
    return Dimension(CASE_FILE_KEY, tuple(files), tuple(labels))


def _analysis(spec: Any) -> Analysis:
    if spec is None:
        return Analysis()
    if isinstance(spec, str):
        spec = {"type": spec}
    if not isinstance(spec, Mapping):
        raise _err("analysis", f"expected a mapping or one of {', '.join(ANALYSES)}")
    kind = spec.get("type", "static")
    if kind not in ANALYSES:
        raise _err("analysis.type", f"{kind!r} is not one of {', '.join(ANALYSES)}")
    unknown = sorted(set(spec) - set(ANALYSIS_KEYS[kind]))
    if unknown:
        raise _err(f"analysis.{unknown[0]}", f"not an option of a {kind} analysis "
                                             f"(allowed: {', '.join(ANALYSIS_KEYS[kind])})")
    kw: dict[str, Any] = {"type": kind}
    for k in ("duration_periods", "window_periods"):
        if k in spec:
            v = spec[k]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0 \
                    or not math.isfinite(v):
                raise _err(f"analysis.{k}", f"must be a positive number, got {v!r}")
            kw[k] = float(v)
    if kw.get("duration_periods") is not None and kw.get("window_periods") is not None and \
            kw["window_periods"] > kw["duration_periods"]:
        raise _err("analysis.window_periods", "must not exceed analysis.duration_periods")
    if "count" in spec:
        c = spec["count"]
        if isinstance(c, bool) or not isinstance(c, int) or c < 1:
            raise _err("analysis.count", f"must be an integer >= 1, got {c!r}")
        kw["count"] = c
    return Analysis(**kw)


def _names(where: str, spec: Any, allowed: Sequence[str]) -> tuple[str, ...]:
    if spec == "all":
        return tuple(allowed)
    if spec in (None, "none") or spec == []:
        return ()
    if not isinstance(spec, (list, tuple)):
        raise _err(where, f"expected a list of names or 'all', got {spec!r}")
    for name in spec:
        if name not in allowed:
            raise _err(where, f"{name!r} is not one of {', '.join(allowed)}")
    return tuple(dict.fromkeys(spec))


def _outputs(spec: Any) -> Outputs:
    if spec is None:
        return Outputs()
    if not isinstance(spec, Mapping):
        raise _err("outputs", "expected a mapping with quantities and/or series")
    unknown = sorted(set(spec) - {"quantities", "series"})
    if unknown:
        raise _err(f"outputs.{unknown[0]}", "unknown key (allowed: quantities, series)")
    return Outputs(_names("outputs.quantities", spec.get("quantities", "all"), ALL_QUANTITIES),
                   _names("outputs.series", spec.get("series", "all"), ALL_SERIES))


def parse_sweep(data: Any) -> SweepSpec:
    """Validate a parsed sweep file (a mapping) into a :class:`SweepSpec`.

    Raises
    ------
    ConfigError
        Naming the offending key, e.g. ``sweep file key parameters.riser.wal_thickness: ...``.
    """
    if not isinstance(data, Mapping):
        raise ConfigError(f"a sweep file must be a mapping of keys, got {type(data).__name__}")
    unknown = sorted(set(data) - set(TOP_KEYS))
    if unknown:
        raise _err(unknown[0], f"unknown key (allowed: {', '.join(TOP_KEYS)})")
    name = str(data.get("name", "sweep"))
    base = data.get("base")
    if base is not None and (not isinstance(base, str) or not base):
        raise _err("base", f"expected a case file name, got {base!r}")
    mode = data.get("mode", "factorial")
    if mode not in MODES:
        raise _err("mode", f"{mode!r} is not one of {', '.join(MODES)}")
    fixed = data.get("set", {}) or {}
    if not isinstance(fixed, Mapping):
        raise _err("set", "expected a mapping of dotted case keys to values")
    for k in fixed:
        if k not in CASE_KEYS:
            raise _err(f"set.{k}", f"{k!r} is not a case key")
    params = data.get("parameters", {}) or {}
    if not isinstance(params, Mapping):
        raise _err("parameters", "expected a mapping of dotted case keys to values")
    dims: list[Dimension] = []
    if "cases" in data:
        dims.append(_cases_dimension(data["cases"]))
    dims += [_dimension(str(k), v) for k, v in params.items()]
    if not dims:
        raise _err("parameters", "nothing to vary: give parameters or cases")
    if mode == "zipped":
        lengths = {len(d.values) for d in dims}
        if len(lengths) != 1:
            sizes = ", ".join(f"{d.key}: {len(d.values)}" for d in dims)
            raise _err("parameters", f"zipped mode needs lists of one length ({sizes})")
    if mode == "one_at_a_time" and base is None and "cases" in data:
        raise _err("base", "one_at_a_time with cases needs a base (the standard case)")
    spec = SweepSpec(name=name, base=base, mode=mode, dimensions=tuple(dims),
                     analysis=_analysis(data.get("analysis")),
                     outputs=_outputs(data.get("outputs")), fixed=dict(fixed),
                     description=str(data.get("description", "")),
                     standard_label=str(data.get("standard_label", STANDARD_LABEL)))
    n = count_cases(spec)
    if n > MAX_CASES:
        raise _err("parameters", f"the sweep expands to {n} cases (more than {MAX_CASES})")
    return spec


# ---------------------------------------------------------------------- expansion
def count_cases(spec: SweepSpec) -> int:
    """Number of cases ``spec`` expands to."""
    sizes = [len(d.values) for d in spec.dimensions]
    if spec.mode == "factorial":
        return math.prod(sizes)
    if spec.mode == "zipped":
        return sizes[0]
    return 1 + sum(sizes)


def _make_case(spec: SweepSpec, index: int, picks: Sequence[tuple[Dimension, int]],
               label: str | None = None) -> CaseSpec:
    base = spec.base
    varied: dict[str, Any] = {}
    for dim, i in picks:
        varied[dim.key] = dim.values[i]
        if dim.key == CASE_FILE_KEY:
            base = str(dim.values[i])
    overrides = dict(spec.fixed)
    overrides.update(spec.analysis.overrides())
    overrides.update({k: v for k, v in varied.items() if k != CASE_FILE_KEY})
    if label is None:
        label = ", ".join(d.label(i) for d, i in picks)
    return CaseSpec(index, label, base, overrides, varied)


def expand(spec: SweepSpec) -> list[CaseSpec]:
    """The cases of ``spec`` in sweep-file order (the order of every output)."""
    dims = spec.dimensions
    cases: list[CaseSpec] = []
    if spec.mode == "factorial":
        for idx in product(*(range(len(d.values)) for d in dims)):
            cases.append(_make_case(spec, len(cases), list(zip(dims, idx, strict=True))))
    elif spec.mode == "zipped":
        for i in range(len(dims[0].values)):
            cases.append(_make_case(spec, len(cases), [(d, i) for d in dims]))
    else:
        cases.append(_make_case(spec, 0, [], spec.standard_label))
        for d in dims:
            for i in range(len(d.values)):
                cases.append(_make_case(spec, len(cases), [(d, i)]))
    return cases


# ---------------------------------------------------------------------- resolution
def get_dotted(data: Mapping[str, Any], key: str) -> Any:
    """``data['a']['b']`` for ``key = 'a.b'`` (None when absent)."""
    node: Any = data
    for p in key.split("."):
        if not isinstance(node, Mapping) or p not in node:
            return None
        node = node[p]
    return node


def resolve(case: CaseSpec, base_mapping: Mapping[str, Any]) -> dict[str, Any]:
    """The raw case mapping of ``case``: its base file's mapping with its overrides applied.

    Values are not validated here (see :func:`validated`).
    """
    data = copy.deepcopy(dict(base_mapping))
    for key, value in case.overrides.items():
        set_dotted(data, key, value)
    return data


def validated(raw: Mapping[str, Any]) -> Case:
    """The validated :class:`Case` of a resolved mapping (raises ConfigError)."""
    return case_from_dict(raw)


def _canonical(obj: Any) -> Any:
    if isinstance(obj, Mapping):
        return {str(k): _canonical(v) for k, v in sorted(obj.items(), key=lambda i: str(i[0]))}
    if isinstance(obj, (list, tuple)):
        return [_canonical(v) for v in obj]
    if isinstance(obj, float):
        if math.isinf(obj):
            return "inf" if obj > 0 else "-inf"
        return repr(obj)
    if isinstance(obj, bool) or obj is None or isinstance(obj, str):
        return obj
    if isinstance(obj, int):
        return repr(float(obj))
    return str(obj)


def case_id(raw: Mapping[str, Any], analysis: Analysis, outputs: Outputs) -> str:
    """A stable id of a resolved case: 12 hex digits of a SHA-256 over the resolved case.

    The hash covers every resolved value (the validated case with all defaults filled in when
    it validates, else the raw mapping), the analysis, the outputs and
    :data:`RESULT_SCHEMA`; the same physics gives the same id whatever file it came from,
    and any change of a value gives a new one (so ``--resume`` never reuses a stale result).
    The case name is left out: it labels outputs and does not change the physics.
    """
    try:
        values: Any = case_to_dict(case_from_dict(raw))
    except ConfigError:
        values = {"unvalidated": dict(raw)}
    values = dict(values)
    values.pop("name", None)
    payload = {"schema": RESULT_SCHEMA, "case": values,
               "analysis": dataclasses.asdict(analysis), "outputs": dataclasses.asdict(outputs)}
    text = json.dumps(_canonical(payload), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def resolved_values(raw: Mapping[str, Any], keys: Sequence[str]) -> dict[str, Any]:
    """The value of each varied key in a resolved case (validated when possible)."""
    try:
        data: Mapping[str, Any] = case_to_dict(case_from_dict(raw))
    except ConfigError:
        data = raw
    return {k: get_dotted(data, k) for k in keys if k != CASE_FILE_KEY}
