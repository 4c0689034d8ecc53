"""Alarm level changes as one log line each (:mod:`drillriser_ros.monitors.alarm_log`)."""

from __future__ import annotations

from drillriser_ros.assessments.limits import ERROR, OK, STALE, WARN
from drillriser_ros.monitors.alarm_log import AlarmLog, level_changes


def test_one_line_per_change_with_its_severity():
    previous = {"a": OK, "b": WARN, "c": ERROR, "d": OK}
    new = {"a": (WARN, "x 0.9"), "b": (ERROR, "y 1.1"), "c": (OK, "z 0.2"), "d": (OK, "same"),
           "e": (STALE, "no input")}
    assert list(level_changes(previous, new)) == [
        ("WARN", "a: OK -> WARN: x 0.9"), ("ERROR", "b: WARN -> ERROR: y 1.1"),
        ("INFO", "c: ERROR -> OK: z 0.2"), ("INFO", "e: OK -> STALE: no input")]


def test_error_down_to_warn_is_a_recovery():
    assert list(level_changes({"a": ERROR}, {"a": (WARN, "m")})) == [
        ("INFO", "a: ERROR -> WARN: m")]


def test_alarm_log_keeps_the_levels_between_calls():
    log = AlarmLog()
    assert log.update({"a": (OK, "fine")}) == []  # first seen at OK: silent
    assert log.update({"a": (WARN, "w")}) == [("WARN", "a: OK -> WARN: w")]
    assert log.update({"a": (WARN, "w again"), "b": (OK, "")}) == []
    assert log.update({"a": (OK, "back")}) == [("INFO", "a: WARN -> OK: back")]
    assert log.levels == {"a": OK, "b": OK}


def test_a_message_function_is_called_only_on_a_change():
    calls = []

    def text() -> str:
        calls.append(1)
        return "made"

    log = AlarmLog()
    assert log.update({"a": (OK, text)}) == [] and calls == []
    assert log.update({"a": (ERROR, text)}) == [("ERROR", "a: OK -> ERROR: made")]
    assert log.update({"a": (ERROR, text)}) == [] and calls == [1]


def test_a_stale_check_that_alarms_is_logged_at_its_alarm_level():
    """STALE means no data: a STALE check turning WARN or ERROR is a rise (the measured
    angles arriving and disagreeing with the model), not a recovery."""
    from drillriser_ros.assessments.limits import ERROR, STALE, WARN
    from drillriser_ros.monitors.alarm_log import level_changes

    assert list(level_changes({"a": STALE}, {"a": (ERROR, "m")})) == \
        [("ERROR", "a: STALE -> ERROR: m")]
    assert list(level_changes({"a": STALE}, {"a": (WARN, "m")})) == \
        [("WARN", "a: STALE -> WARN: m")]
    assert list(level_changes({"a": ERROR}, {"a": (STALE, "m")}))[0][0] == "INFO"
    assert list(level_changes({"a": ERROR}, {"a": (WARN, "m")}))[0][0] == "INFO"
