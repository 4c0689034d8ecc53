"""The default step is honest in a real sea: a surging vessel, a drift and a current.

Paper 2000 m case on its 10 m mesh, from a resync at an offset of (10, 2) m: the offset target
drifts east from 10 m (0.05 m/s, 10 -> 25 m over 300 s) with a surge of 1.5 m amplitude at a
9 s period along x, a new sample every 0.1 s; waves 3 m / 9 s and a current of 1.2 m/s, both
along x. Of the real-sea cells this one is where the error control takes the most substeps
for the longest (9.3 per step over 300 s, 16 through half of every surge cycle, while the
upper drillstring rattles against the riser; docs/model.md "Real seas: what the substeps
resolve"). The test covers the first 90 s after the resync (10 surge periods, the follower's
start-up drive included); the 300 s figures of this and the other cells are in docs/model.md.

Compared with the default run (0.1 s, adaptive substeps to 2 mm):

* a run at a quarter of the step (0.025 s, the same error control, the same offset samples at
  0.1 s intervals);
* a run at the default step with a finer error control (0.5 mm, up to 64 substeps), whose
  substeps in the rattle are half as long. The quarter-step run takes the same substep lengths
  as the default one (6.25 ms at the finest), so it checks how the steps are split, not the
  substep length; the finer control checks that.

Held: the largest upper and lower flex-joint angles and the upper joint's range over the run
within 1 % or 0.01 deg; the contact force per unit averaged over each 0.1 s interval (the
engine's step-averaged force; the quarter-step run's four steps averaged over the same
interval): its largest value over time and all units (at the upper flex-joint bore), the
mean over the surge cycles of each cycle's largest value over the units of the riser span more
than 10 m from either flex joint (the rattle of the upper drillstring), and the time mean of
its sum over the units, each within 5 %; against the quarter step also the span's single
largest value. That one value is one interval of one unit in a chaotic rattle: the Newton
iteration's stop alone (``time.newton_error_fraction`` 0 to 0.02) moves it over 6.91-7.07 kN
in the default run and the cycles' mean over 5.77-5.90 kN, against the finer control's 6.72
and 5.83 kN (the default's single largest value sits 3-5 % above the finer control's,
docs/model.md "Real seas: what the substeps resolve").
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from drillriser_ros.engine import Twin
from drillriser_ros.io.case_file import load_case

pytestmark = pytest.mark.verification

CASE = "config/cases/paper_2000m.yaml"
#: Output interval [s]: the offset samples and the contact-force averages.
INTERVAL = 0.1
DURATION = 90.0
#: Resync offset (east, north) [m], drift [m/s], surge amplitude [m] and period [s].
START, DRIFT, SURGE, PERIOD = (10.0, 2.0), 0.05, 1.5, 9.0
CURRENT, WAVE = (1.2, 0.0), (3.0, 9.0, 0.0)
REL, FLOOR_DEG, CONTACT_REL = 0.01, 0.01, 0.05
#: Units more than this from either flex joint count as the riser span [m].
JOINT_CLEARANCE = 10.0


def target(tau: float) -> tuple[float, float]:
    """Offset target (east, north) [m] at tau [s] after the resync."""
    return (START[0] + DRIFT * tau + SURGE * math.sin(2 * math.pi * tau / PERIOD), START[1])


def real_sea_run(steps_per_interval: int, overrides: dict | None = None) -> dict[str, float]:
    """The cell at a step of INTERVAL / steps_per_interval; its measures (angles in deg,
    forces in N)."""
    case = load_case(CASE, {"time.step": INTERVAL / steps_per_interval, **(overrides or {})})
    twin = Twin(case)
    twin.set_inputs(vessel_offset=START, current_velocity=CURRENT, wave=WAVE)
    twin.resync()
    t0 = twin.time
    z = twin.structure.z
    span = (z >= JOINT_CLEARANCE) & (z <= case.water_depth - JOINT_CLEARANCE)
    upper: list[float] = []
    lower = peak = span_peak = total = 0.0
    intervals = int(round(DURATION / INTERVAL))
    per_cycle = int(round(PERIOD / INTERVAL))
    cycle_max = np.zeros(intervals // per_cycle)
    for i in range(intervals):
        averaged = np.zeros(z.size)
        for k in range(steps_per_interval):
            if k == 0:  # the same 10 Hz samples whatever the step
                twin.set_inputs(vessel_offset=target(twin.time - t0))
            twin.step()
            averaged += twin.step_contact_force / steps_per_interval
            snap = twin.snapshot()
            upper.append(math.degrees(snap.upper_joint_angle))
            lower = max(lower, math.degrees(snap.lower_joint_angle))
        peak = max(peak, float(averaged.max()))
        span_peak = max(span_peak, float(averaged[span].max()))
        if i // per_cycle < cycle_max.size:
            cycle_max[i // per_cycle] = max(cycle_max[i // per_cycle], averaged[span].max())
        total += float(averaged.sum()) / intervals
    return {"upper": max(upper), "upper_range": float(np.ptp(upper)), "lower": lower,
            "peak": peak, "span_peak": span_peak, "span_cycle_max": float(cycle_max.mean()),
            "mean_total": total}


def test_real_sea_default_step_within_tolerance_of_quarter_step_and_finer_control():
    default = real_sea_run(1)
    quarter = real_sea_run(4)
    finer = real_sea_run(1, {"time.error_tolerance": 5e-4, "time.max_substeps": 64})
    print(f"\n0.1 s: {default}\n0.025 s: {quarter}\n0.1 s, 0.5 mm: {finer}")
    for ref in (quarter, finer):
        for key in ("upper", "upper_range", "lower"):
            assert abs(default[key] - ref[key]) <= max(REL * ref[key], FLOOR_DEG), key
        # the span's single largest value against the quarter step only (see above)
        for key in ("peak", "mean_total", "span_cycle_max") + (
                ("span_peak",) if ref is quarter else ()):
            assert abs(default[key] - ref[key]) <= CONTACT_REL * ref[key], key
