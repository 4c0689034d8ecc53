"""A small equivalent of ``diagnostic_updater`` (which is not on PyPI), without ROS imports.

Tasks produce :class:`Status` records; :class:`Updater` collects them and decides when to
publish: every ``period`` seconds, and at once when any status changed level since the
last publication. Converting to ``diagnostic_msgs`` is :mod:`drillriser_ros.messages.conversions`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

from ..assessments.limits import ERROR, OK, STALE, WARN, CheckResult

LEVEL_NAMES = {OK: "OK", WARN: "WARN", ERROR: "ERROR", STALE: "STALE"}


@dataclass(frozen=True)
class Status:
    """One diagnostic status: ``name`` is ``"<node>: <check>"``; values are (key, text)."""

    name: str
    level: int
    message: str
    hardware_id: str
    values: tuple[tuple[str, str], ...] = field(default_factory=tuple)


def fmt(value: float) -> str:
    """A number as diagnostic text (6 significant digits, 'nan' / 'inf' spelled out)."""
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return f"{value:.6g}"


def check_status(result: CheckResult, prefix: str, hardware_id: str) -> Status:
    """A :class:`Status` of an alarm check: value, limit, margin, utilisation, node level.

    Angles also get ``_deg`` copies for operators (degrees only at this edge).
    """
    kv: list[tuple[str, str]] = [
        ("value", fmt(result.value)), ("limit", fmt(result.limit)),
        ("margin", fmt(result.margin)), ("unit", result.unit),
        ("utilisation", fmt(result.utilisation)),
        ("z_m", fmt(result.z)), ("depth_m", fmt(result.depth))]
    if result.unit == "rad":
        kv += [("value_deg", fmt(math.degrees(result.value))),
               ("limit_deg", fmt(math.degrees(result.limit))),
               ("margin_deg", fmt(math.degrees(result.margin)))]
    kv += [(k, fmt(v)) for k, v in result.extra]
    return Status(f"{prefix}: {result.name}", result.level, result.message, hardware_id,
                  tuple(kv))


class Updater:
    """Collects statuses from tasks and rate-limits their publication.

    Parameters
    ----------
    prefix
        Node name used in status names ``"<prefix>: <check>"``.
    hardware_id
        Value of every status's ``hardware_id``.
    period
        Regular publication period [s].
    """

    def __init__(self, prefix: str, hardware_id: str, period: float = 1.0) -> None:
        self.prefix = prefix
        self.hardware_id = hardware_id
        self.period = float(period)
        self._tasks: list[Callable[[], Iterable[Status]]] = []
        self._last_levels: dict[str, int] = {}
        self._last_time: float | None = None
        self._forced = False
        #: The statuses of the last publication.
        self.last: list[Status] = []

    def add(self, task: Callable[[], Iterable[Status]]) -> None:
        """Register a task returning the statuses it owns."""
        self._tasks.append(task)

    def status(self, check: str, level: int, message: str,
               values: Iterable[tuple[str, str]] = ()) -> Status:
        """A :class:`Status` named and tagged for this updater."""
        return Status(f"{self.prefix}: {check}", int(level), message, self.hardware_id,
                      tuple(values))

    def collect(self) -> list[Status]:
        """Run every task; a task that raises becomes an ERROR status instead."""
        out: list[Status] = []
        for i, task in enumerate(self._tasks):
            try:
                out.extend(task())
            except Exception as exc:  # noqa: BLE001 - a broken task must not stop the rest
                name = getattr(task, "__name__", f"task{i}")
                out.append(self.status(f"diagnostic_task_{name}", ERROR,
                                       f"diagnostic task failed: {exc!r}"))
        return out

    def changed(self, statuses: Iterable[Status]) -> bool:
        """Whether any status's level differs from the last publication (or is new)."""
        return any(self._last_levels.get(s.name) != s.level for s in statuses)

    def request(self) -> None:
        """Publish at the next opportunity (e.g. limits changed: values and limits did)."""
        self._forced = True

    def due(self, now: float, statuses: list[Status]) -> bool:
        """Publish now? (period elapsed, first time, requested, or a level changed.)"""
        if self._forced or self._last_time is None or \
                now - self._last_time >= self.period - 1e-9:
            return True
        return self.changed(statuses)

    def mark_published(self, now: float, statuses: list[Status]) -> None:
        """Record a publication at node time ``now`` [s]."""
        self._last_time = now
        self._forced = False
        self._last_levels = {s.name: s.level for s in statuses}
        self.last = list(statuses)

    def worst(self) -> int:
        """Highest level of the last publication (OK when nothing published)."""
        return max((s.level for s in self.last), default=OK)
