"""The offline fatigue analysis: a time-domain run whose hot-spot stresses are rainflow
counted block by block (the live monitor's counter, so both give the same damage)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..case.schema import Case
from ..engine.twin import Twin
from .fatigue import DamageCounter, HotSpots, LevelTable, hot_spots, level_table

#: Steps per counting block of the offline run [-].
BLOCK_STEPS = 500


@dataclass
class FatigueResult:
    """Outcome of :func:`fatigue_analysis`."""

    case: Case
    spots: HotSpots
    #: Miner's sum per hot spot over the counted time (residue as half cycles) [-].
    damage: NDArray
    #: Counted time [s] (the run after ``skip``).
    duration: float
    #: Time of each counted step [s].
    time: NDArray
    #: Worst point per level and pipe.
    levels: LevelTable
    #: Indices of the most damaged hot spots (most damaged first) and their stress
    #: histories [Pa] [steps, k].
    top: NDArray
    top_stress: NDArray
    #: The live monitor's rate: worst point per level of the closed-cycle damage counted in
    #: the last blocks covering ``fatigue.rate_window`` (blocks of ``fatigue.block_length``
    #: from the first counted step, as :class:`~drillriser_ros.monitors.fatigue.FatigueMonitor`
    #: cuts them), and the time those blocks cover [s] (less than the window when the run
    #: is shorter).
    window_levels: LevelTable | None = None
    window_s: float = 0.0


def fatigue_analysis(case: Case, duration: float | None = None, skip: float | None = None,
                     progress: Callable[[int, int], None] | None = None, top: int = 3,
                     twin: Twin | None = None, block_steps: int = BLOCK_STEPS
                     ) -> FatigueResult:
    """Run ``case`` for ``duration`` [s] and count the hot-spot stresses after ``skip`` [s].

    Defaults: the case's ``time.duration_periods`` wave periods; ``skip`` the wave ramp time.
    ``progress(done_steps, total_steps)`` is called every step.
    """
    period = case.environment.wave.period
    duration = case.time.duration_periods * period if duration is None else float(duration)
    skip = case.environment.wave.ramp_time if skip is None else float(skip)
    if not (duration > 0 and math.isfinite(duration)):
        raise ValueError(f"duration must be > 0 s, got {duration}")
    if not (0 <= skip < duration):
        raise ValueError(f"need 0 <= skip ({skip} s) < duration ({duration} s)")
    dt = case.time.step
    steps = max(1, int(round(duration / dt)))
    first = min(int(round(skip / dt)), steps - 1)
    twin = Twin(case) if twin is None else twin
    spots = hot_spots(case, twin.structure)
    counter = DamageCounter(spots)
    comps: list[NDArray] = []
    block: list[NDArray] = []
    times = []
    # blocks cut where the live monitor cuts them (its block length from the first counted
    # step): the same cycles close in the same blocks, so the rate over its window compares
    live_steps = max(1, int(round(case.fatigue.block_length / dt)))
    block_steps = min(block_steps, live_steps)
    blocks: list[tuple[float, NDArray]] = []
    in_live_block = 0
    for i in range(steps):
        twin.step(dt)
        if i >= first:
            snap = twin.snapshot()
            c = spots.components(snap)
            comps.append(c)
            block.append(c)
            times.append(snap.t)
            in_live_block += 1
            if len(block) >= block_steps or in_live_block >= live_steps:
                added = counter.add_block(spots.stresses(np.asarray(block)), len(block) * dt)
                _book(blocks, added, len(block) * dt, in_live_block == len(block))
                block = []
                in_live_block %= live_steps
        if progress is not None:
            progress(i + 1, steps)
    if block:
        added = counter.add_block(spots.stresses(np.asarray(block)), len(block) * dt)
        _book(blocks, added, len(block) * dt, in_live_block == len(block))
    counted = (steps - first) * dt
    damage = counter.total_damage()
    levels = level_table(spots, damage, counted)
    window = case.fatigue.rate_window
    kept: list[tuple[float, NDArray]] = []
    for d, a in reversed(blocks):  # the latest blocks that cover the window
        if sum(x for x, _ in kept) >= window - 1e-9:
            break
        kept.append((d, a))
    window_s = float(sum(d for d, _ in kept))
    window_levels = level_table(spots, sum((a for _, a in kept), np.zeros(spots.count)),
                                window_s) if kept else None
    order = np.argsort(-damage, kind="stable")[:top]
    all_c = np.asarray(comps)
    # the same rows as counted, recomputed in chunks (no [steps, H] array at once)
    top_stress = np.concatenate([spots.stresses(all_c[j:j + block_steps])[:, order]
                                 for j in range(0, all_c.shape[0], block_steps)])
    return FatigueResult(case, spots, damage, counted, np.asarray(times), levels, order,
                         top_stress, window_levels, window_s)


def _book(blocks: list[tuple[float, NDArray]], added: NDArray, duration: float,
          starts: bool) -> None:
    """Add a counted piece to the live-length blocks (a new block when ``starts``)."""
    if starts or not blocks:
        blocks.append((duration, added))
    else:
        d, a = blocks[-1]
        blocks[-1] = (d + duration, a + added)
