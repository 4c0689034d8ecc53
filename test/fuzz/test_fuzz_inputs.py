"""Fuzz: random case files, ``--set`` values and input messages thrown at the loader, the
command line and the node's input checks (a seeded generator: the same inputs every run).

Asserted for every input: the outcome is an accepted value or ONE short line naming the
reason (a ConfigError / a rejection), never another exception or a traceback; what is
accepted obeys the bounds; the Python memory allocated while handling one input stays
below :data:`PEAK_BYTES` (tracemalloc). Time is bounded by the pytest-timeout marks (a
safety net, not a measurement). ``DRILLRISER_FUZZ_SEED`` / ``DRILLRISER_FUZZ_CASES`` change
the seed and the count (defaults keep the suite to a few seconds).
"""

from __future__ import annotations

import math
import os
import random
import string
import tracemalloc
from collections.abc import Callable
from pathlib import Path
from types import SimpleNamespace as Ns
from typing import Any

import numpy as np
import pytest
import yaml

from drillriser_ros.case import checks as pl
from drillriser_ros.case.schema import Case, ConfigError, case_to_dict, field_info
from drillriser_ros.engine import plausibility as phys
from drillriser_ros.io.case_file import load_case, parse_overrides
from drillriser_ros.messages import conversions as conv
from drillriser_ros.monitors.inputs import InputBounds, InputSet, parse_frames

SEED = int(os.environ.get("DRILLRISER_FUZZ_SEED", "20261215"))
CASES = int(os.environ.get("DRILLRISER_FUZZ_CASES", "300"))
#: Random case files (each one loaded under tracemalloc, its physics checked: the costly
#: one; raise it for a longer search).
CASE_FILES = int(os.environ.get("DRILLRISER_FUZZ_CASE_FILES", "80"))
#: Most Python memory one input may allocate while it is read and checked [bytes]: a
#: billion-laughs expansion or a 1e6-node mesh would need gigabytes.
PEAK_BYTES = 64 << 20
ROOT = Path(__file__).resolve().parents[2]
KEYS = [row[0] for row in field_info()] + ["name", "drillstring.enabled",
                                           "time.start_from_static",
                                           "environment.current.profile"]

NASTY_NUMBERS = [0, -0.0, 1, -1, 1e-300, -1e-300, 1e308, -1e308, 1e-9, 0.011, 0.1, 1e6,
                 10**400, -(10**30), 2**63, math.inf, -math.inf, math.nan, 0.5, 7.0, 30.0,
                 1e-6, 0.999, 12000.0, 100000]
NASTY_TEXT = ["", " ", "nan", "inf", "-.inf", ".nan", "1e999", "0x10", "0o17", "1_000",
              "yes", "no", "~", "null", "[]", "{}", "[1, 2, 3]", "{a: 1}", "&a 1", "*a",
              "&a [*a]", "!!python/object:os.system", "!!binary aGVsbG8=", "'quoted'",
              "\"esc\\u0000\"", "\t", "a: b: c", "[[[[[[[[[[]]]]]]]]]]", "é", "\ud7ff",
              "x" * 5000, "- - - -", "? a", "|\n  block", "%YAML 1.2", "---", "...", "<<: *a"]


def _one_line(text: str) -> None:
    assert "\n" not in text.strip(), text
    assert "Traceback" not in text
    assert len(text) < 600, text[:200]


def _bounded(fn: Callable[[], Any]) -> Any:
    """Run ``fn`` and check the Python memory it allocated at its peak."""
    tracemalloc.start()
    try:
        return fn()
    finally:
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        assert peak < PEAK_BYTES, f"allocated {peak / 2**20:.0f} MiB"


def _random_value(rng: random.Random, depth: int = 0) -> Any:
    r = rng.random()
    if r < 0.35:
        return rng.choice(NASTY_NUMBERS)
    if r < 0.5:
        return rng.uniform(-1e4, 1e4)
    if r < 0.65:
        return rng.choice(NASTY_TEXT)
    if r < 0.75:
        return rng.choice([True, False, None])
    if r < 0.87 and depth < 6:
        return [_random_value(rng, depth + 1) for _ in range(rng.randint(0, 4))]
    if depth < 6:
        return {rng.choice(KEYS).split(".")[-1]: _random_value(rng, depth + 1)
                for _ in range(rng.randint(0, 3))}
    return rng.random()


def _scaled(rng: random.Random, data: dict) -> None:
    """Scale one numeric value of ``data`` by a factor in [0.3, 3] (mostly in range)."""
    paths = []

    def walk(d: dict, prefix: tuple) -> None:
        for k, v in d.items():
            if isinstance(v, dict):
                walk(v, prefix + (k,))
            elif isinstance(v, (int, float)) and not isinstance(v, bool):
                paths.append(prefix + (k,))
    walk(data, ())
    *head, last = rng.choice(paths)
    node = data
    for k in head:
        node = node[k]
    v = node[last] * rng.uniform(0.3, 3.0)
    node[last] = int(v) if isinstance(node[last], int) else v


def _mutated_case(rng: random.Random) -> dict:
    data = case_to_dict(Case())
    for _ in range(rng.randint(0, 2)):
        _scaled(rng, data)
    for _ in range(rng.randint(0, 2)):
        key = rng.choice(KEYS) if rng.random() < 0.9 else "".join(
            rng.choice(string.ascii_lowercase + ".") for _ in range(rng.randint(1, 12)))
        node = data
        parts = [p for p in key.split(".") if p] or ["x"]
        for p in parts[:-1]:
            nxt = node.setdefault(p, {})
            if not isinstance(nxt, dict):
                break
            node = nxt
        else:
            node[parts[-1]] = _random_value(rng)
    return data


def _case_text(rng: random.Random) -> bytes:
    """A random case file: a mutated valid case, then (sometimes) damaged as text or bytes."""
    text = yaml.safe_dump(_mutated_case(rng), sort_keys=False, allow_unicode=True)
    r = rng.random()
    if r < 0.15:  # splice a nasty fragment into a random line
        lines = text.splitlines()
        i = rng.randrange(len(lines))
        lines[i] = lines[i] + " " + rng.choice(NASTY_TEXT)
        text = "\n".join(lines)
    elif r < 0.25:  # truncate
        text = text[:rng.randrange(len(text) + 1)]
    elif r < 0.3:  # duplicate a top-level line
        lines = text.splitlines()
        text = "\n".join(lines + [rng.choice([ln for ln in lines if not ln.startswith(" ")])])
    elif r < 0.35:  # an anchor/alias chain
        text = "a: &x [1, 2]\n" + text + "name: *x\n"
    data = text.encode("utf-8", "surrogatepass")
    if rng.random() < 0.08:  # flip bytes
        b = bytearray(data)
        for _ in range(rng.randint(1, 5)):
            if b:
                b[rng.randrange(len(b))] = rng.randrange(256)
        data = bytes(b)
    return data


def _check_case(case: Case) -> None:
    """What the loader accepted obeys the plausibility and size bounds."""
    assert pl.mesh_nodes(case) <= pl.MAX_MESH_NODES
    assert case.time.step >= pl.MIN_TIME_STEP
    w = case.environment.wave
    assert phys.wave_problem(w.height, w.period, case.water_depth, case.gravity) is None
    assert phys.tension_problem(case) is None
    for f in (case.water_depth, case.riser.top_tension_ratio, w.height, w.period):
        assert math.isfinite(f)


@pytest.mark.timeout(120)
def test_random_case_files_load_or_fail_in_one_line(tmp_path, capsys):
    from drillriser_ros.cli import main

    rng = random.Random(SEED)
    outcomes = {"accepted": 0, "refused": 0}
    refused_paths: list[Path] = []
    for i in range(CASE_FILES):
        path = tmp_path / f"case_{i}.yaml"
        path.write_bytes(_case_text(rng))
        try:
            case = _bounded(lambda p=path: load_case(p))
        except ConfigError as exc:
            _one_line(str(exc))
            outcomes["refused"] += 1
            refused_paths.append(path)
            continue
        _check_case(case)
        outcomes["accepted"] += 1
    # both outcomes occur, so the generator reaches past the first check
    assert outcomes["accepted"] > CASE_FILES // 20, outcomes
    assert outcomes["refused"] > CASE_FILES // 5, outcomes
    for path in refused_paths[:15]:  # through the command line: exit 2, one line on stderr
        code = main(["static", str(path), "--out", str(tmp_path / "out"), "--no-figures"])
        _, err = capsys.readouterr()
        assert code == 2, err
        assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err


@pytest.mark.timeout(60)
def test_random_set_values(tmp_path):
    rng = random.Random(SEED + 1)
    base = ROOT / "config" / "cases" / "paper_200m.yaml"
    for _ in range(CASES):
        items = []
        for _ in range(rng.randint(1, 3)):
            key = rng.choice(KEYS + ["", "riser", "riser.", ".x", "a..b", "name.x"])
            value = rng.choice(NASTY_TEXT + [repr(v) for v in NASTY_NUMBERS] +
                               [str(rng.uniform(-1e3, 1e3))])
            items.append(rng.choice([f"{key}={value}", f"{key}{value}", f"={value}"]))
        try:
            case = _bounded(lambda it=items: load_case(base, parse_overrides(it)))
        except ConfigError as exc:
            _one_line(str(exc))
            continue
        _check_case(case)


def _stamp(rng: random.Random, now: float) -> Ns:
    t = rng.choice([now, now - rng.uniform(0, 100), now + rng.uniform(0, 100), 0.0,
                    2**31 - 1, -(2**31), now - 1e-3])
    sec = math.floor(t)
    return Ns(sec=int(sec), nanosec=int(min(999_999_999, max(0, (t - sec) * 1e9))))


def _number(rng: random.Random) -> float:
    v = rng.choice(NASTY_NUMBERS + [rng.uniform(-50, 50)] * 8)
    return float(v) if not isinstance(v, int) or abs(v) < 1e300 else 1e300


def _message(rng: random.Random, name: str, now: float) -> Any:
    frame = rng.choice(["well"] * 6 + ["", "map", "vessel_ref", "x" * 10_000, "wéll", "well "])
    header = Ns(frame_id=frame, stamp=_stamp(rng, now))
    if name == "vessel_offset":
        return Ns(header=header, point=Ns(x=_number(rng), y=_number(rng), z=_number(rng)))
    if name == "current_profile":
        n = rng.randint(0, 40)
        data = [_number(rng) if rng.random() < 0.2 else rng.uniform(0, 2000) for _ in range(n)]
        dims = [Ns(size=rng.randint(0, 20), stride=rng.choice([0, 3, 5]))
                for _ in range(rng.choice([0, 0, 2, 2, 1, 3]))]
        return Ns(data=data, layout=Ns(data_offset=rng.choice([0, 0, 1, 50]), dim=dims))
    if name == "wave" and rng.random() < 0.5:  # plausible-looking waves near the limits
        return Ns(header=header, vector=Ns(x=rng.uniform(0, 30), y=rng.uniform(0, 20),
                                           z=rng.uniform(-720, 720)))
    return Ns(header=header, vector=Ns(x=_number(rng), y=_number(rng), z=_number(rng)))


DECODERS = {"vessel_offset": conv.offset_from_msg, "wave": conv.wave_from_msg,
            "current": conv.velocity_from_msg, "wind": conv.velocity_from_msg,
            "current_profile": conv.profile_from_msg}


@pytest.mark.timeout(60)
def test_random_input_messages_are_accepted_within_bounds_or_rejected_in_one_line():
    rng = random.Random(SEED + 2)
    bounds = InputBounds(water_depth=2000.0, frames=parse_frames(["vessel_ref 5 5 30"]))
    inputs = InputSet(bounds)
    now = 1_800_000_000.0
    counts = {"accepted": 0, "rejected": 0}
    for _ in range(CASES * 10):
        name = rng.choice(list(DECODERS))
        msg = _message(rng, name, now)
        slot = inputs.slots[name]
        before = slot.rejected
        ok = _bounded(lambda m=msg, n=name, t=now: inputs.offer_message(n, m, DECODERS[n], t))
        assert ok is (slot.rejected == before)
        if not ok:
            counts["rejected"] += 1
            _one_line(slot.last_reject_reason)
            assert slot.last_reject_reason.startswith(name)
            continue
        counts["accepted"] += 1
        v = slot.value
        if name == "vessel_offset":
            assert math.hypot(*v) <= bounds.max_offset + 1e-9
        elif name == "wave":
            h, t, _ = v
            assert bounds.min_wave_period <= t <= bounds.max_wave_period
            assert phys.wave_problem(h, t, 2000.0, 9.81) is None
        elif name == "current_profile":
            assert np.all(np.isfinite(v)) and v.shape[1:] == (3,)
        else:
            limit = bounds.max_current_speed if name == "current" else bounds.max_wind_speed
            assert math.hypot(*v) <= limit + 1e-9
        now += 0.01
    assert counts["accepted"] > 100 and counts["rejected"] > 100, counts
    level, message, kv = inputs.status(now)
    assert level in (0, 1, 3) and all(len(v) < 600 for _, v in kv)
