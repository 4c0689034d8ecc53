"""The live fatigue monitor: block counting equals the offline count, the state file survives
a restart, and a corrupt or foreign state file is reported and kept aside, never zeroed
silently."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from drillriser_ros.assessments.fatigue import DamageCounter, hot_spots
from drillriser_ros.assessments.limits import OK, WARN
from drillriser_ros.case import case_from_dict
from drillriser_ros.engine import Twin
from drillriser_ros.io.fatigue_state import CorruptStateFile, load_state, save_state
from drillriser_ros.monitors.fatigue import FatigueMonitor, VivMonitor, fatigue_columns

STEPS = 150


@pytest.fixture(scope="module")
def run() -> tuple:
    """A small case stepped with waves: (case, structure, snapshots)."""
    case = case_from_dict({"water_depth": 300.0, "mesh": {"element_length": 15.0},
                           "environment": {"wave": {"height": 6.0, "period": 6.0,
                                                    "ramp_time": 3.0}},
                           "vessel": {"wave_motion_amplitude": 1.0},
                           "fatigue": {"block_length": 2.0, "rate_window": 6.0}})
    twin = Twin(case)
    snaps = []
    for _ in range(STEPS):
        twin.step()
        snaps.append(twin.snapshot())
    return case, twin.structure, snaps


def offline_damage(case, structure, snaps) -> np.ndarray:
    spots = hot_spots(case, structure)
    c = DamageCounter(spots)
    c.add_block(spots.stresses(np.array([spots.components(s) for s in snaps])),
                len(snaps) * case.time.step)
    return c.damage


def test_monitor_counts_what_the_offline_counter_counts(run) -> None:
    case, structure, snaps = run
    mon = FatigueMonitor(case, structure)
    for s in snaps:
        mon.observe(s, case.time.step)
    mon.flush()
    ref = offline_damage(case, structure, snaps)
    assert ref.max() > 0
    np.testing.assert_allclose(mon.counter.damage, ref, rtol=1e-12, atol=1e-300)
    assert mon.blocks == 8  # 7 full 2 s blocks and the 1 s flushed at the end
    # the rate window holds the blocks that cover 6 s (bounded): 2 + 2 + 1 s are too few
    assert [d for d, _ in mon._recent] == pytest.approx([2.0, 2.0, 2.0, 1.0])
    level, message, kv = mon.status()
    assert level in (OK, WARN) and "life" in message
    cols = fatigue_columns(mon, None)
    assert cols["z"].size == cols["damage"].size and np.all(cols["damage_rate"] >= 0)


def test_state_survives_a_restart(run, tmp_path: Path) -> None:
    case, structure, snaps = run
    path = tmp_path / "fatigue_state.json"
    first = FatigueMonitor(case, structure, path)
    assert first.state_event == "new"
    for s in snaps[:70]:  # three blocks and a part of the fourth
        first.observe(s, case.time.step)
    first.close()  # the part block is counted and saved
    saved = load_state(path)
    assert saved is not None and saved["counter"]["duration_s"] == pytest.approx(7.0)
    np.testing.assert_array_equal(saved["counter"]["damage"], first.counter.damage)

    second = FatigueMonitor(case, structure, path)  # the restart
    assert second.state_event == "loaded"
    np.testing.assert_array_equal(second.counter.damage, first.counter.damage)
    assert [r.tolist() for r in second.counter.residue] == \
        [r.tolist() for r in first.counter.residue]
    for s in snaps[70:]:
        second.observe(s, case.time.step)
    second.close()
    # closed cycles do not depend on where the history was cut
    np.testing.assert_allclose(second.counter.total_damage(),
                               _uninterrupted_total(case, structure, snaps), rtol=1e-12,
                               atol=1e-300)
    assert second.counter.duration == pytest.approx(STEPS * case.time.step)


def _uninterrupted_total(case, structure, snaps) -> np.ndarray:
    mon = FatigueMonitor(case, structure)
    for s in snaps:
        mon.observe(s, case.time.step)
    mon.flush()
    return mon.counter.total_damage()


@pytest.mark.parametrize("damage", ["truncate", "bitflip", "garbage"])
def test_corrupt_state_file_is_reported_and_kept_aside(run, tmp_path: Path,
                                                       damage: str) -> None:
    case, structure, snaps = run
    path = tmp_path / "state.json"
    mon = FatigueMonitor(case, structure, path)
    for s in snaps[:40]:
        mon.observe(s, case.time.step)
    mon.close()
    good = path.read_bytes()
    if damage == "truncate":
        bad = good[: len(good) // 2]
    elif damage == "bitflip":  # one character of the damage array changes: valid JSON and
        doc = json.loads(good)  # valid base64, only the checksum sees it
        d = doc["payload"]["counter"]["damage"]
        k = len(d["base64"]) // 2
        d["base64"] = d["base64"][:k] + ("B" if d["base64"][k] == "A" else "A") + \
            d["base64"][k + 1:]
        bad = json.dumps(doc).encode()
    else:
        bad = b"\x00\xff not json"
    path.write_bytes(bad)

    again = FatigueMonitor(case, structure, path)
    assert again.state_event == "corrupt"
    kept = [p for p in tmp_path.iterdir() if p.name.startswith("state.json.corrupt-")]
    assert len(kept) == 1 and kept[0].read_bytes() == bad  # kept aside, untouched
    assert not path.exists()  # nothing is written over it until the next block
    level, message, _ = again.status()
    assert level == WARN and "corrupt" in message and str(kept[0]) in message
    for s in snaps[:20]:
        again.observe(s, case.time.step)
    assert path.exists() and kept[0].read_bytes() == bad  # the aside copy survives saving
    assert again.status()[0] == WARN  # still reported after new blocks


def test_state_of_another_layout_is_kept_aside(run, tmp_path: Path) -> None:
    case, structure, snaps = run
    path = tmp_path / "state.json"
    mon = FatigueMonitor(case, structure, path)
    for s in snaps[:25]:
        mon.observe(s, case.time.step)
    mon.close()
    other = case_from_dict({**_plain(case), "fatigue": {"points": 16}})
    twin = Twin(other, start_static=False)
    foreign = FatigueMonitor(other, twin.structure, path)
    assert foreign.state_event == "mismatch"
    assert any(p.name.startswith("state.json.mismatch-") for p in tmp_path.iterdir())
    assert "another case" in foreign.status()[1]


def _plain(case) -> dict:
    from drillriser_ros.case import case_to_dict

    return case_to_dict(case)


def test_save_is_atomic_and_checked(tmp_path: Path) -> None:
    p = tmp_path / "s.json"
    arr = np.array([1e-300, 0.1 + 0.2, 5e17])
    save_state(p, {"a": [1.0, 0.1 + 0.2], "x": arr, "i": np.arange(3)})
    back = load_state(p)
    assert back is not None and back["a"] == [1.0, 0.1 + 0.2]  # floats round-trip exactly
    np.testing.assert_array_equal(back["x"], arr)
    assert back["i"].dtype == np.arange(3).dtype
    assert [q.name for q in tmp_path.iterdir()] == ["s.json"]  # no temporary left behind
    assert load_state(tmp_path / "missing.json") is None
    p.write_text('{"format": "other"}')
    with pytest.raises(CorruptStateFile) as exc:
        load_state(p)
    assert exc.value.kept_as is not None and exc.value.kept_as.exists()


def test_viv_monitor_status_names_the_mode(run) -> None:
    case, _, _ = run
    u = 1.0
    rows = ((0.0, u, 0.0), (300.0, u, 0.0))
    twin = Twin(case, start_static=True)
    twin.set_inputs(current_profile=np.array(rows))
    mon = VivMonitor(case, background=True, current=twin.sea.current)
    assert mon.wait(60.0)
    level, message, kv = mon.status(twin.sea.current)
    values = dict(kv)
    assert level == WARN and f"mode {values['mode']}" in message and "1.00 m/s" in message
    twin.set_inputs(current_profile=np.array(((0.0, 0.01, 0.0), (300.0, 0.01, 0.0))))
    level, message, _ = mon.status(twin.sea.current)
    assert level == OK and "no mode" in message


def test_non_finite_snapshots_are_left_out_and_counted(run) -> None:
    import dataclasses

    case, structure, snaps = run
    mon = FatigueMonitor(case, structure)
    bad = dataclasses.replace(snaps[0], riser=dataclasses.replace(
        snaps[0].riser, moment=np.full_like(snaps[0].riser.moment, np.nan)))
    dt = case.time.step
    assert mon.observe(bad, dt) is False
    for snap in snaps[1:4]:
        mon.observe(snap, dt)
    # the components are computed when the block is counted: the bad step is left out then,
    # and its time is not counted
    mon.flush()
    assert mon.skipped == 1 and mon._buf == []
    assert mon.counter.duration == pytest.approx(3 * dt)
    assert dict(mon.status()[2])["skipped_steps"] == "1"


def test_a_resync_ends_the_stress_sequence(run) -> None:
    """The model jumping (a resync) is no stress range: with a discontinuity between two
    runs, the damage is that of each run counted on its own (closed cycles, each residue as
    half cycles), to 1e-12; without it, the jump between them would be counted too."""
    case, structure, snaps = run
    first, second = snaps[:20], snaps[20:40]
    # the second run shifted by a large stress jump: its snapshots' forces and angles tripled
    spots = hot_spots(case, structure)
    dt = case.time.step
    inputs_a = [spots.inputs(s) for s in first]
    inputs_b = [tuple(None if x is None else 3.0 * x for x in spots.inputs(s))
                for s in second]
    comps_a = np.array([spots.components_of(i) for i in inputs_a])
    comps_b = np.array([spots.components_of(i) for i in inputs_b])

    def alone(comps) -> np.ndarray:
        c = DamageCounter(spots)
        c.add_block(spots.stresses(comps), len(comps) * case.time.step)
        c.close_sequence()
        return c.damage

    expect = alone(comps_a) + alone(comps_b)
    mon = FatigueMonitor(case, structure)
    mon._buf = [(i, dt) for i in inputs_a]
    mon._buf_time = len(comps_a) * dt
    mon.discontinuity()
    mon._buf = [(i, dt) for i in inputs_b]
    mon._buf_time = len(comps_b) * dt
    mon.discontinuity()
    np.testing.assert_allclose(mon.counter.damage, expect, rtol=1e-12, atol=1e-300)
    joined = DamageCounter(spots)
    joined.add_block(spots.stresses(np.concatenate([comps_a, comps_b])), 4.0)
    joined.close_sequence()
    assert joined.damage.max() > 1.01 * expect.max()  # the jump would have been counted


def test_the_live_monitor_computes_no_stresses_on_the_step(run, monkeypatch) -> None:
    """The engine's step only hands the snapshot's arrays over: the stress components are
    computed with the block, on the worker thread, and give the damage a direct count does."""
    import threading

    case, structure, snaps = run
    dt = case.time.step
    per_block = int(round(case.fatigue.block_length / dt))
    spots = hot_spots(case, structure)
    direct = DamageCounter(spots)
    direct.add_block(spots.stresses(np.array([spots.components(s) for s in snaps[:per_block]])),
                     per_block * dt)
    mon = FatigueMonitor(case, structure, threaded=True)
    calls: list[str] = []
    real = type(mon.spots).components_of

    def counted(self, inputs):
        calls.append(threading.current_thread().name)
        return real(self, inputs)

    monkeypatch.setattr(type(mon.spots), "components_of", counted)
    for snap in snaps[:per_block - 1]:
        assert mon.observe(snap, dt) is False
    assert calls == []  # a partial block: nothing computed yet
    assert mon.observe(snaps[per_block - 1], dt) is True
    mon.flush()
    assert len(calls) == per_block
    assert set(calls) == {"drillriser-fatigue"}
    np.testing.assert_allclose(mon.counter.damage, direct.damage, rtol=1e-12, atol=1e-300)
    mon.close()
