"""The paper's offline analyses on the same engine: static equilibrium and time domain.

Results are returned as data (dataclasses of arrays); writing files and figures is the job
of :mod:`drillriser_ros.io` and the command line.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..case.checks import check_run_budget
from ..case.schema import Case
from .ends import joint_zone
from .postpro import Snapshot, envelope
from .twin import Twin

#: Per-node quantities kept in envelopes and their units (name -> getter of a snapshot).
NODE_QUANTITIES: dict[str, Callable[[Snapshot], NDArray]] = {
    "riser_x_m": lambda s: s.riser.position[:, 0],
    "riser_y_m": lambda s: s.riser.position[:, 1],
    "riser_deflection_m": lambda s: s.riser.deflection,
    "riser_rotation_rad": lambda s: s.riser.rotation,
    "riser_moment_Nm": lambda s: s.riser.moment_magnitude,
    "riser_von_mises_Pa": lambda s: s.riser.von_mises,
    "riser_effective_tension_N": lambda s: s.riser.effective_tension,
    "contact_force_N": lambda s: s.contact_force,
}
DS_QUANTITIES: dict[str, Callable[[Snapshot], NDArray]] = {
    "ds_x_m": lambda s: s.drillstring.position[:, 0],
    "ds_y_m": lambda s: s.drillstring.position[:, 1],
    "ds_deflection_m": lambda s: s.drillstring.deflection,
    "ds_moment_Nm": lambda s: s.drillstring.moment_magnitude,
    "ds_von_mises_Pa": lambda s: s.drillstring.von_mises,
    "ds_rotation_rad": lambda s: s.drillstring.rotation,
}

#: Time-series channels recorded every step (name -> getter of a snapshot).
SERIES: dict[str, Callable[[Snapshot], float]] = {
    "upper_flex_joint_deg": lambda s: math.degrees(s.upper_joint_angle),
    "lower_flex_joint_deg": lambda s: math.degrees(s.lower_joint_angle),
    "upper_flex_joint_x_deg": lambda s: math.degrees(math.atan(s.upper_joint[0])),
    "upper_flex_joint_y_deg": lambda s: math.degrees(math.atan(s.upper_joint[1])),
    "lower_flex_joint_x_deg": lambda s: math.degrees(math.atan(s.lower_joint[0])),
    "lower_flex_joint_y_deg": lambda s: math.degrees(math.atan(s.lower_joint[1])),
    "riser_max_deflection_m": lambda s: float(s.riser.deflection.max()),
    "riser_max_moment_Nm": lambda s: float(s.riser.moment_magnitude.max()),
    "riser_max_von_mises_Pa": lambda s: float(s.riser.von_mises.max()),
    "max_contact_force_N": lambda s: float(s.contact_force.max()),
    "contact_nodes": lambda s: float(np.count_nonzero(s.contact_force)),
    "lower_flex_joint_contact_force_N": lambda s: _bore_force(s, s.riser_first),
    "upper_flex_joint_contact_force_N": lambda s: _bore_force(s, s.riser_last),
    "vessel_offset_x_m": lambda s: float(s.vessel_offset[0]),
    "vessel_offset_y_m": lambda s: float(s.vessel_offset[1]),
}


def _bore_force(snap: Snapshot, joint: int) -> float:
    """Contact force [N] of the drillstring on a flex joint's bore (sum over its zone)."""
    return float(snap.contact_force[joint_zone(snap.z, float(snap.z[joint]))].sum())


def quantities(snap: Snapshot) -> dict[str, NDArray]:
    """Per-node quantities of a snapshot (drillstring ones only when it is modelled)."""
    out = {k: f(snap) for k, f in NODE_QUANTITIES.items()}
    if snap.drillstring is not None:
        out.update({k: f(snap) for k, f in DS_QUANTITIES.items()})
    return out


def solve_static(case: Case) -> tuple[Twin, Snapshot]:
    """Static equilibrium under the mean offset and current (waves off): (twin, snapshot)."""
    twin = Twin(case, start_static=True)
    return twin, twin.snapshot()


@dataclass
class SimulationResult:
    """Outcome of a time-domain run."""

    case: Case
    #: Node heights [m].
    z: NDArray
    #: Time of each recorded step [s].
    time: NDArray
    #: Time series per channel (see :data:`SERIES`), each [steps].
    series: dict[str, NDArray]
    #: Envelopes over the analysis window: quantity -> {min, max, mean, std} arrays [n].
    envelopes: dict[str, dict[str, NDArray]]
    #: Snapshot at the end of the run.
    final: Snapshot
    #: Snapshots kept for figures (every ``keep_every`` steps of the window).
    kept: list[Snapshot] = field(default_factory=list)
    #: Newton iterations per step.
    iterations: NDArray = field(default_factory=lambda: np.zeros(0, int))
    #: Start of the analysis window [s].
    window_start: float = 0.0


def simulate(case: Case, duration: float | None = None, window: float | None = None,
             progress: Callable[[int, int], None] | None = None, keep_every: int = 0,
             twin: Twin | None = None) -> SimulationResult:
    """Time-domain run of ``case``.

    Parameters
    ----------
    duration, window
        Simulated time and analysis window at its end [s]; default
        ``case.time.duration_periods`` and ``window_periods`` wave periods.
    progress
        Called as ``progress(done_steps, total_steps)`` every step.
    keep_every
        Keep a full snapshot every this many steps of the window (0: none).
    """
    period = case.environment.wave.period
    duration = case.time.duration_periods * period if duration is None else duration
    window = case.time.window_periods * period if window is None else window
    if not (duration > 0 and 0 < window <= duration):
        raise ValueError(f"need 0 < window ({window} s) <= duration ({duration} s)")
    dt = case.time.step
    steps = max(1, int(round(duration / dt)))
    w_steps = max(1, min(steps, int(round(window / dt))))
    check_run_budget(case, steps, w_steps)  # before any allocation (case/checks.py)
    twin = Twin(case) if twin is None else twin
    times = np.zeros(steps)
    series = {k: np.zeros(steps) for k in SERIES}
    iters = np.zeros(steps, int)
    acc: dict[str, list[NDArray]] = {}
    kept: list[Snapshot] = []
    for i in range(steps):
        info = twin.step(dt)
        snap = twin.snapshot()
        times[i] = snap.t
        iters[i] = info.iterations
        for k, f in SERIES.items():
            series[k][i] = f(snap)
        if i >= steps - w_steps:
            for k, v in quantities(snap).items():
                acc.setdefault(k, []).append(v)
            j = i - (steps - w_steps)
            if keep_every and j % keep_every == 0:
                kept.append(snap)
        if progress is not None:
            progress(i + 1, steps)
    envelopes = {k: envelope(np.asarray(v)) for k, v in acc.items()}
    return SimulationResult(case, twin.structure.z.copy(), times, series, envelopes,
                            twin.snapshot(), kept, iters, float(times[steps - w_steps]))
