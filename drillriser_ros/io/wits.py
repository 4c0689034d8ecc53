"""WITS level 0 from a rig's drilling data acquisition: bytes in, SI values out (no ROS).

A WITS 0 frame is ASCII lines: ``&&``, then one data item per line as ``RRIIvalue`` (two
digits record, two digits item, the value), then ``!!``. :class:`WitsReader` takes lines
(cut by :class:`drillriser_ros.io.nmea.LineBuffer`), assembles frames and returns, for each
complete frame, the mapped items converted to SI units (:class:`WitsMapping`, read from
``config/wits.yaml`` by :func:`load_mapping`). A frame counts only when it ends: one without
its ``!!`` is dropped when the next ``&&`` starts, when it passes :data:`MAX_FRAME_ITEMS`
lines or when it stays open longer than :data:`FRAME_TIMEOUT_S`.

No maintained Python library reads WITS 0 (PyPI has ``pywits`` 0.1, a 2008 serial API), so
this reader is our own; it is small because the format is.

Item numbers of record 01 (time-based drilling data) follow the public WITS dictionary:
0114 hookload (avg, KDN | KLB), 0116 weight on bit (surface, avg, KDN | KLB), 0120 rotary
speed (surface, avg, RPM), 0132 mud density in (avg, KGM3 | PPG). The tensioners' load has no
WITS item; rigs send it as a custom item (``config/wits.yaml`` uses record 01 spare item 0141
by default).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..case.schema import ConfigError
from .safe_yaml import load_file

#: Longest WITS line kept [bytes] (an item is 4 digits and a value of at most ~20 characters).
MAX_LINE_BYTES = 1024
#: Most lines in one frame before it is dropped as unterminated [-] (record 01 has 45 items).
MAX_FRAME_ITEMS = 512
#: Longest time a frame may stay open [s]: WITS 0 sends a frame every few seconds at most.
FRAME_TIMEOUT_S = 30.0
#: Values rigs send for "no reading" (the LAS/WITS null -999.25 and the common -9999).
NULL_VALUES = (-999.25, -9999.0)

# ------------------------------------------------------------------ units
#: Pound-force [N]: 0.45359237 kg (exact, international pound) x 9.80665 m/s^2 (exact,
#: standard gravity), NIST SP 811 (2008) B.8.
LBF_N = 0.45359237 * 9.80665
#: Kilopound-force (kip, klbf) [N].
KLBF_N = 1000.0 * LBF_N
#: Decanewton [N]; the WITS metric unit of hook load and weight on bit is KDN = kilodecanewton.
DAN_N = 10.0
#: Metric tonne-force [N] (1000 kg x standard gravity, exact).
TF_N = 1000.0 * 9.80665
#: US gallon [m^3] (231 in^3 exactly, NIST SP 811 B.8).
US_GALLON_M3 = 231.0 * 0.0254 ** 3
#: Pound per US gallon (ppg) [kg/m^3] (= 119.826 kg/m^3).
PPG_KG_M3 = 0.45359237 / US_GALLON_M3
#: Pound per cubic foot [kg/m^3] (= 16.0185 kg/m^3).
LB_FT3_KG_M3 = 0.45359237 / 0.3048 ** 3
#: Specific gravity / g/cm^3 [kg/m^3].
SG_KG_M3 = 1000.0

#: Unit name (as written in config/wits.yaml) -> (quantity, factor to SI).
UNITS: Mapping[str, tuple[str, float]] = {
    "N": ("force", 1.0), "kN": ("force", 1000.0), "daN": ("force", DAN_N),
    "kdaN": ("force", 1000.0 * DAN_N), "lbf": ("force", LBF_N), "klbf": ("force", KLBF_N),
    "tf": ("force", TF_N),
    "rpm": ("rotary_speed", 1.0),
    "kg/m3": ("density", 1.0), "g/cm3": ("density", SG_KG_M3), "sg": ("density", SG_KG_M3),
    "ppg": ("density", PPG_KG_M3), "lb/ft3": ("density", LB_FT3_KG_M3),
}

#: Published names -> (quantity, metric unit, imperial unit), the units of the WITS dictionary.
QUANTITIES: Mapping[str, tuple[str, str, str]] = {
    "hook_load": ("force", "kdaN", "klbf"),
    "weight_on_bit": ("force", "kdaN", "klbf"),
    "rotary_speed": ("rotary_speed", "rpm", "rpm"),
    "mud_density": ("density", "kg/m3", "ppg"),
    "tensioner_load": ("force", "kdaN", "klbf"),
}

#: Reasons a line is rejected, in report order.
REASONS = ("too_long", "not_ascii", "malformed_item", "unknown_item", "null_value",
           "out_of_range", "outside_frame", "frame_too_long")


@dataclass(frozen=True)
class WitsItem:
    """One mapped WITS item."""

    #: Published name (a key of :data:`QUANTITIES`).
    name: str
    #: Four-digit code ``RRII``.
    code: str
    #: Unit the rig sends (a key of :data:`UNITS`).
    unit: str
    #: Accepted range of the SI value (after conversion).
    minimum: float
    maximum: float

    @property
    def factor(self) -> float:
        """Factor from the rig's unit to SI."""
        return UNITS[self.unit][1]


@dataclass(frozen=True)
class WitsMapping:
    """The WITS items the bridge publishes, by code."""

    #: ``metric`` or ``imperial``: the rig's WITS unit setting.
    units: str
    items: Mapping[str, WitsItem]

    def by_name(self) -> dict[str, WitsItem]:
        """{published name: item}."""
        return {i.name: i for i in self.items.values()}


#: Default accepted SI ranges (hook load up to 2e7 N: the largest drilling derricks are rated
#: about 1.1e7 N (1250 sh tn); weight on bit to 2e6 N; rotary speed 0-400 rpm (top drives
#: reach 250-300 rpm); mud density 500-3000 kg/m^3 (base oils ~800, the heaviest muds ~2600);
#: tensioner load to 3e7 N (the largest tensioner systems are rated about 1.6e7 N)).
DEFAULT_RANGES: Mapping[str, tuple[float, float]] = {
    "hook_load": (0.0, 2.0e7), "weight_on_bit": (-1.0e5, 2.0e6),
    "rotary_speed": (0.0, 400.0), "mud_density": (500.0, 3000.0),
    "tensioner_load": (0.0, 3.0e7),
}
#: Default item codes (WITS dictionary record 01; 0141 is record 01's spare item 1).
DEFAULT_CODES: Mapping[str, str] = {"hook_load": "0114", "weight_on_bit": "0116",
                                    "rotary_speed": "0120", "mud_density": "0132",
                                    "tensioner_load": "0141"}


def default_mapping(units: str = "metric") -> WitsMapping:
    """The mapping of ``config/wits.yaml`` as shipped, for ``units`` metric or imperial."""
    return mapping_from({"units": units}, "defaults")


def mapping_from(data: Any, origin: str) -> WitsMapping:
    """A :class:`WitsMapping` from parsed YAML; unknown keys and bad values raise ConfigError
    naming the key, the value and what is allowed."""
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{origin}: expected a mapping with 'units' and 'items'")
    unknown = set(data) - {"units", "items"}
    if unknown:
        raise ConfigError(f"{origin}: unknown key(s) {sorted(unknown)}; allowed: units, items")
    units = data.get("units", "metric")
    if units not in ("metric", "imperial"):
        raise ConfigError(f"{origin}: units = {units!r}, allowed: metric, imperial")
    given = data.get("items") or {}
    if not isinstance(given, dict):
        raise ConfigError(f"{origin}: items must be a mapping of name -> item")
    bad = set(given) - set(QUANTITIES)
    if bad:
        raise ConfigError(f"{origin}: unknown item name(s) {sorted(bad)}; allowed: "
                          f"{', '.join(QUANTITIES)}")
    items: dict[str, WitsItem] = {}
    for name, (quantity, metric, imperial) in QUANTITIES.items():
        spec = given.get(name) or {}
        if not isinstance(spec, dict):
            raise ConfigError(f"{origin}: items.{name} must be a mapping")
        extra = set(spec) - {"code", "unit", "range", "enabled"}
        if extra:
            raise ConfigError(f"{origin}: items.{name}: unknown key(s) {sorted(extra)}; "
                              f"allowed: code, unit, range, enabled")
        if spec.get("enabled", True) is False:
            continue
        code = str(spec.get("code", DEFAULT_CODES[name]))
        if len(code) != 4 or not code.isdigit():
            raise ConfigError(f"{origin}: items.{name}.code = {code!r}, expected four digits "
                              f"RRII (record, item)")
        unit = str(spec.get("unit", metric if units == "metric" else imperial))
        if unit not in UNITS or UNITS[unit][0] != quantity:
            allowed = [u for u, (q, _) in UNITS.items() if q == quantity]
            raise ConfigError(f"{origin}: items.{name}.unit = {unit!r}, allowed for a "
                              f"{quantity}: {', '.join(allowed)}")
        rng = spec.get("range", DEFAULT_RANGES[name])
        try:
            lo, hi = (float(rng[0]), float(rng[1]))
        except (TypeError, ValueError, IndexError, KeyError):
            raise ConfigError(f"{origin}: items.{name}.range = {rng!r}, expected "
                              f"[min, max] in SI units") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ConfigError(f"{origin}: items.{name}.range = {rng!r}, expected finite "
                              f"min < max")
        if code in items:
            raise ConfigError(f"{origin}: items.{name}.code {code} is also "
                              f"items.{items[code].name}.code")
        items[code] = WitsItem(name, code, unit, lo, hi)
    return WitsMapping(units, items)


def load_mapping(path: str | Path) -> WitsMapping:
    """Read a mapping file (``config/wits.yaml``)."""
    return mapping_from(load_file(path, "WITS mapping"), str(path))


@dataclass
class WitsCounts:
    """What became of every line and frame."""

    #: Lines fed.
    lines: int = 0
    #: Lines that were ``&&`` or ``!!``, blank, or a mapped item taken into its frame.
    markers: int = 0
    blank: int = 0
    item_lines: int = 0
    #: Lines rejected, by reason (:data:`REASONS`).
    rejected: Counter = field(default_factory=Counter)
    #: Frames completed, and frames dropped without their end.
    frames: int = 0
    unterminated_frames: int = 0
    #: Values published, by name.
    items: Counter = field(default_factory=Counter)

    def total(self) -> int:
        """Lines accounted for (equals :attr:`lines`)."""
        return self.markers + self.blank + self.item_lines + sum(self.rejected.values())

    def as_pairs(self) -> list[tuple[str, str]]:
        """(key, value) pairs for a diagnostic status."""
        kv = [("lines", str(self.lines)), ("frames", str(self.frames)),
              ("unterminated_frames", str(self.unterminated_frames))]
        kv += [(f"accepted.{n}", str(self.items[n])) for n in QUANTITIES]
        kv += [(f"rejected.{r}", str(self.rejected[r])) for r in REASONS]
        return kv


@dataclass
class WitsReader:
    """Assembles WITS 0 frames from lines and converts the mapped items (never raises)."""

    mapping: WitsMapping = field(default_factory=default_mapping)
    counts: WitsCounts = field(default_factory=WitsCounts)
    frame_timeout: float = FRAME_TIMEOUT_S
    _open: dict[str, float] | None = None
    _opened_at: float = 0.0
    _lines_in_frame: int = 0

    def parse(self, line: bytes | str, received: float) -> dict[str, float] | None:
        """Feed one line received at ``received`` [s]; returns {name: SI value} when the line
        ends a frame (empty when the frame held none of the mapped items), else None."""
        self.counts.lines += 1
        try:
            return self._parse(line, received)
        except Exception:  # noqa: BLE001 - nothing a peer sends may end the bridge
            self.counts.rejected["malformed_item"] += 1
            return None

    def dropped_too_long(self, n: int = 1) -> None:
        """Count ``n`` lines the line buffer dropped for their length."""
        self.counts.lines += n
        self.counts.rejected["too_long"] += n

    def timeout(self, now: float) -> None:
        """Drop a frame open for longer than :attr:`frame_timeout` (call now and then)."""
        if self._open is not None and now - self._opened_at > self.frame_timeout:
            self._drop()

    def reset(self) -> None:
        """Drop a partial frame (the connection ended)."""
        if self._open is not None:
            self._drop()

    def _drop(self) -> None:
        self.counts.unterminated_frames += 1
        self._open = None

    def _parse(self, line: bytes | str, received: float) -> dict[str, float] | None:
        if isinstance(line, bytes):
            if len(line) > MAX_LINE_BYTES:
                self.counts.rejected["too_long"] += 1
                return None
            try:
                text = line.decode("ascii")
            except UnicodeDecodeError:
                self.counts.rejected["not_ascii"] += 1
                return None
        else:
            text = line
            if len(text) > MAX_LINE_BYTES:
                self.counts.rejected["too_long"] += 1
                return None
        text = text.strip()
        if not text.isprintable() or not text.isascii():
            self.counts.rejected["not_ascii"] += 1
            return None
        self.timeout(received)
        if text == "&&":
            self.counts.markers += 1
            if self._open is not None:
                self._drop()
            self._open, self._opened_at, self._lines_in_frame = {}, received, 0
            return None
        if text == "!!":
            if self._open is None:
                self.counts.rejected["outside_frame"] += 1
                return None
            self.counts.markers += 1
            values, self._open = self._open, None
            self.counts.frames += 1
            for name in values:
                self.counts.items[name] += 1
            return values
        if not text:
            self.counts.blank += 1
            return None  # blank lines between frames are harmless
        if self._open is None:
            self.counts.rejected["outside_frame"] += 1
            return None
        self._lines_in_frame += 1
        if self._lines_in_frame > MAX_FRAME_ITEMS:
            self._drop()
            self.counts.rejected["frame_too_long"] += 1
            return None
        code, value = text[:4], text[4:].strip()
        if len(text) < 5 or not code.isdigit():
            self.counts.rejected["malformed_item"] += 1
            return None
        item = self.mapping.items.get(code)
        if item is None:
            self.counts.rejected["unknown_item"] += 1
            return None
        try:
            raw = float(value)
        except ValueError:
            self.counts.rejected["malformed_item"] += 1
            return None
        if not math.isfinite(raw):
            self.counts.rejected["malformed_item"] += 1
            return None
        if raw in NULL_VALUES:
            self.counts.rejected["null_value"] += 1
            return None
        si = raw * item.factor
        if not item.minimum <= si <= item.maximum:
            self.counts.rejected["out_of_range"] += 1
            return None
        self._open[item.name] = si
        self.counts.item_lines += 1
        return None
