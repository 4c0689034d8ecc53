"""Alarm level changes as log lines (pure: the node logs them through its rclpy logger, a
recording writes them to its alarm log).

:func:`level_changes` compares the previous and the new level of every status by name and
yields one ``(severity, text)`` line per change: ``"WARN"`` or ``"ERROR"`` when a status rises
to that level (from OK, from WARN, or from STALE: a check that had no data and now alarms),
``"INFO"`` when it recovers (falls to a lower level, OK included) or goes STALE.
A status seen for the first time counts as a change from OK (an OK status seen first is
silent).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping

from ..assessments.limits import ERROR, OK, STALE, WARN

#: Level names as diagnostic_msgs/DiagnosticStatus spells them.
LEVEL_NAMES = {OK: "OK", WARN: "WARN", ERROR: "ERROR", STALE: "STALE"}


#: A status now: (level, message); the message may be a function of no arguments, called only
#: when the level changed (a check's text is made when read).
Now = tuple[int, "str | Callable[[], str]"]


def level_changes(previous: Mapping[str, int], new: Mapping[str, Now]
                  ) -> Iterator[tuple[str, str]]:
    """``(severity, text)`` per status whose level changed.

    Parameters
    ----------
    previous
        Last level per status name (a name missing: OK).
    new
        (level, message) per status name now (message: a string or a function making it).

    Yields
    ------
    severity, text
        ``"WARN"`` / ``"ERROR"`` for a rise to that level, ``"INFO"`` for a recovery or a
        STALE status; text ``"<name>: OK -> WARN: <message>"``.
    """
    for name, (level, message) in new.items():
        before = previous.get(name, OK)
        if level == before:
            continue
        # STALE (3) is "no data", not a level above ERROR: a STALE check that alarms rises
        if level in (WARN, ERROR) and (level > before or before == STALE):
            severity = LEVEL_NAMES[level]
        else:
            severity = "INFO"
        text = message() if callable(message) else message
        yield severity, (f"{name}: {LEVEL_NAMES.get(before, str(before))} -> "
                         f"{LEVEL_NAMES.get(level, str(level))}: {text}")


class AlarmLog:
    """The last level of every status and the lines of its changes (the state the node keeps
    between two ``/diagnostics`` publications)."""

    def __init__(self) -> None:
        #: Last level per status name.
        self.levels: dict[str, int] = {}

    def update(self, statuses: Mapping[str, Now]) -> list[tuple[str, str]]:
        """Lines of the changes from the last call to ``statuses`` ((level, message) per
        name); the levels are kept for the next call."""
        lines = list(level_changes(self.levels, statuses))
        self.levels.update({name: level for name, (level, _) in statuses.items()})
        return lines
