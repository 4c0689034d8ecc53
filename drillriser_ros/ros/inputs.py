"""Live inputs of the twin: validation, latest-sample slots and staleness (no ROS imports).

Each input keeps only its latest good sample (bounded memory whatever the message rate).
A sample that is NaN, infinite or out of range is rejected and counted and never reaches
the model; an input older than its timeout is *stale*: the model holds the last good value
(the measured current profile instead falls back to the case's current law).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..interface import INPUT_TOPICS as TOPICS  # input name -> topic, in report order

#: Default timeouts [s]: the vessel position is fast, the sea state slow.
DEFAULT_TIMEOUTS: dict[str, float] = {
    "vessel_offset": 2.0, "wave": 30.0, "current": 30.0, "current_profile": 60.0, "wind": 30.0,
}


class InputRejected(ValueError):
    """A sample is not acceptable; the message says which value and why."""


@dataclass(frozen=True)
class InputBounds:
    """Plausibility bounds of the live inputs (SI units)."""

    #: Water depth of the case [m].
    water_depth: float
    #: Largest horizontal offset as a fraction of water depth [-] (default 20 %).
    max_offset_fraction: float = 0.2
    #: Largest wave height H [m].
    max_wave_height: float = 30.0
    #: Wave period range [s] (exclusive lower bound).
    min_wave_period: float = 0.0
    max_wave_period: float = 40.0
    #: Largest surface current speed [m/s].
    max_current_speed: float = 5.0
    #: Largest wind speed at 10 m [m/s].
    max_wind_speed: float = 80.0

    @property
    def max_offset(self) -> float:
        """Largest accepted horizontal offset [m]."""
        return self.max_offset_fraction * self.water_depth


def _finite(name: str, *values: float) -> None:
    for v in values:
        if not math.isfinite(v):
            raise InputRejected(f"{name}: non-finite value {v!r}")


def validate_offset(xy: tuple[float, float], b: InputBounds) -> tuple[float, float]:
    """Vessel offset (east, north) [m]: finite and within ``b.max_offset`` of the well."""
    x, y = float(xy[0]), float(xy[1])
    _finite("vessel_offset", x, y)
    r = math.hypot(x, y)
    if r > b.max_offset:
        raise InputRejected(f"vessel_offset: {r:.1f} m exceeds {b.max_offset_fraction:g} x water "
                            f"depth = {b.max_offset:.1f} m")
    return x, y


def validate_wave(hpd: tuple[float, float, float], b: InputBounds) -> tuple[float, float, float]:
    """Wave (height [m], period [s], direction [deg]): H in [0, max], T in (min, max]."""
    h, p, d = (float(v) for v in hpd)
    _finite("wave", h, p, d)
    if not 0.0 <= h <= b.max_wave_height:
        raise InputRejected(f"wave: height {h:g} m outside [0, {b.max_wave_height:g}] m")
    if not b.min_wave_period < p <= b.max_wave_period:
        raise InputRejected(f"wave: period {p:g} s outside ({b.min_wave_period:g}, "
                            f"{b.max_wave_period:g}] s")
    return h, p, math.remainder(d, 360.0)


def validate_velocity(name: str, v: tuple[float, float], limit: float) -> tuple[float, float]:
    """A horizontal velocity (east, north) [m/s] with speed at most ``limit``."""
    x, y = float(v[0]), float(v[1])
    _finite(name, x, y)
    s = math.hypot(x, y)
    if s > limit:
        raise InputRejected(f"{name}: speed {s:g} m/s exceeds {limit:g} m/s")
    return x, y


def validate_profile(rows: np.ndarray, b: InputBounds) -> np.ndarray:
    """Current profile rows (depth below surface [m], east, north [m/s]) [k, 3].

    Depths must be finite, within [0, water depth] and strictly increasing; speeds within
    ``b.max_current_speed``. An empty table is accepted (it returns the model to the law).
    """
    a = np.asarray(rows, float)
    if a.size == 0:
        return a.reshape(0, 3)
    if a.ndim != 2 or a.shape[1] != 3:
        raise InputRejected(f"current_profile: expected rows of 3 values, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InputRejected("current_profile: non-finite value")
    depth = a[:, 0]
    if depth.min() < 0 or depth.max() > b.water_depth:
        raise InputRejected(f"current_profile: depths must lie in [0, {b.water_depth:g}] m")
    if depth.size > 1 and np.any(np.diff(depth) <= 0):
        raise InputRejected("current_profile: depths must be strictly increasing")
    speed = np.hypot(a[:, 1], a[:, 2]).max()
    if speed > b.max_current_speed:
        raise InputRejected(f"current_profile: speed {speed:g} m/s exceeds "
                            f"{b.max_current_speed:g} m/s")
    return a


@dataclass
class Slot:
    """The latest good sample of one input and its counters."""

    name: str
    timeout: float
    value: Any = None
    #: Node-clock time [s] of the latest good sample (None: never received).
    received: float | None = None
    #: Whether ``value`` is newer than what the model last took.
    pending: bool = False
    accepted: int = 0
    rejected: int = 0
    last_reject_reason: str = ""
    #: Node-clock time [s] of the latest rejection.
    last_reject: float | None = None

    def age(self, now: float) -> float:
        """Seconds since the latest good sample (inf when never received)."""
        return math.inf if self.received is None else max(0.0, now - self.received)

    def stale(self, now: float) -> bool:
        """Received at least once, but not within the timeout."""
        return self.received is not None and self.age(now) > self.timeout


@dataclass
class InputSet:
    """All live inputs: validated latest-sample slots (see :data:`TOPICS`)."""

    bounds: InputBounds
    timeouts: Mapping[str, float] = field(default_factory=lambda: dict(DEFAULT_TIMEOUTS))
    #: Rejections within this many seconds keep the ``inputs`` diagnostic at WARN.
    reject_hold: float = 10.0

    def __post_init__(self) -> None:
        self.slots = {n: Slot(n, float(self.timeouts.get(n, DEFAULT_TIMEOUTS[n])))
                      for n in TOPICS}

    def set_timeout(self, name: str, timeout: float) -> None:
        """Change the timeout [s] of one input."""
        self.slots[name].timeout = float(timeout)

    def offer(self, name: str, raw: Any, now: float) -> bool:
        """Validate ``raw`` for input ``name`` received at node time ``now`` [s].

        Returns True when accepted (it replaces the slot's value), False when rejected (the
        reason is kept in the slot and counted).
        """
        slot = self.slots[name]
        b = self.bounds
        try:
            if raw is None:
                raise InputRejected(f"{name}: malformed message")
            if name == "vessel_offset":
                value: Any = validate_offset(raw, b)
            elif name == "wave":
                value = validate_wave(raw, b)
            elif name == "current":
                value = validate_velocity(name, raw, b.max_current_speed)
            elif name == "wind":
                value = validate_velocity(name, raw, b.max_wind_speed)
            elif name == "current_profile":
                value = validate_profile(raw, b)
            else:  # pragma: no cover - names are fixed
                raise KeyError(name)
        except (InputRejected, TypeError, ValueError, IndexError) as exc:
            slot.rejected += 1
            slot.last_reject_reason = str(exc)
            slot.last_reject = now
            return False
        slot.value = value
        slot.received = now
        slot.pending = True
        slot.accepted += 1
        return True

    def take(self, now: float) -> dict[str, Any]:
        """Inputs for the model: fresh new values only (a stale profile gives an empty table).

        A stale input other than the profile yields nothing, so the model holds its value.
        """
        out: dict[str, Any] = {}
        for name, slot in self.slots.items():
            if name == "current_profile" and slot.stale(now) and slot.value is not None \
                    and len(slot.value):
                slot.value = np.zeros((0, 3))
                out[name] = slot.value
                slot.pending = False
                continue
            if slot.pending:
                out[name] = slot.value
                slot.pending = False
        return out

    def status(self, now: float) -> tuple[int, str, list[tuple[str, str]]]:
        """(level 0 OK / 1 WARN / 3 STALE, message, key-values) of the ``inputs`` check."""
        stale = [n for n, s in self.slots.items() if s.stale(now)]
        recent = [n for n, s in self.slots.items()
                  if s.last_reject is not None and now - s.last_reject <= self.reject_hold]
        kv: list[tuple[str, str]] = []
        for n, s in self.slots.items():
            age = s.age(now)
            kv += [(f"{n}.age_s", "never" if math.isinf(age) else f"{age:.2f}"),
                   (f"{n}.timeout_s", f"{s.timeout:g}"),
                   (f"{n}.accepted", str(s.accepted)),
                   (f"{n}.rejected", str(s.rejected))]
            if s.last_reject_reason:
                kv.append((f"{n}.last_reject", s.last_reject_reason))
        kv.append(("rejected_total", str(sum(s.rejected for s in self.slots.values()))))
        parts = []
        if stale:
            parts.append("stale (holding last value): " + ", ".join(stale))
        if recent:
            parts.append("rejected recently: " + ", ".join(
                f"{n} ({self.slots[n].last_reject_reason})" for n in recent))
        never = [n for n, s in self.slots.items() if s.received is None]
        if not parts:
            parts.append("all received inputs fresh" if len(never) < len(TOPICS)
                         else "no inputs received yet")
        if never:
            parts.append("case values for: " + ", ".join(never))
        level = 3 if stale else (1 if recent else 0)
        return level, "; ".join(parts), kv
