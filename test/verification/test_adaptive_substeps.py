"""Adaptive substeps resolve the drillstring's contact dynamics where a fixed step fails.

At 1000 m the drillstring is pressed only lightly against the riser and the 1 Hz bit keeps
contact units opening and closing. A fixed 0.1 s step pumps energy into that motion (the
lower flex joint swings by ~1 deg, contact peaks reach ~0.5 MN); 0.025 s is converged
(0.0102 deg, 12.5 kN; 0.0125 s gives 0.0099 deg, 12.7 kN). The adaptive twin asked for 0.1 s
must land near the converged answer. Tolerances: the lower joint range to 0.002 deg (0.05 %
of the 4 deg API limit) and the peak contact force to 5 %, the accuracy a 2 mm local error
tolerance buys; the fixed-step artefact is > 10x larger.
"""

from __future__ import annotations

import numpy as np
import pytest

from drillriser_ros.io.case_file import load_case
from drillriser_ros.model.analysis import simulate

pytestmark = pytest.mark.verification

CASE = "config/cases/paper_1000m.yaml"
DURATION, WINDOW = 60.0, 20.0


def _run(overrides: dict) -> tuple[float, float]:
    r = simulate(load_case(CASE, overrides), duration=DURATION, window=WINDOW)
    w = r.time >= r.window_start
    return (float(np.ptp(r.series["lower_flex_joint_deg"][w])),
            float(r.series["max_contact_force_N"][w].max()))


def test_adaptive_step_matches_converged_fixed_step() -> None:
    ref_range, ref_contact = _run({"time.step": 0.025, "time.error_tolerance": 0.0})
    ada_range, ada_contact = _run({"time.step": 0.1})
    fix_range, _ = _run({"time.step": 0.1, "time.error_tolerance": 0.0})
    print(f"fixed 0.025 s: {ref_range:.4f} deg, {ref_contact:.0f} N; adaptive 0.1 s: "
          f"{ada_range:.4f} deg, {ada_contact:.0f} N; fixed 0.1 s: {fix_range:.4f} deg")
    assert abs(ada_range - ref_range) <= 0.002
    assert abs(ada_contact - ref_contact) <= 0.05 * ref_contact
    assert fix_range > 10 * ref_range


def test_smooth_deep_water_keeps_one_substep() -> None:
    from drillriser_ros.model import Twin

    twin = Twin(load_case())
    subs = []
    for _ in range(300):
        twin.step()
        subs.append(twin.last_substeps)
    assert max(subs) == 1
    assert twin.last_error < load_case().time.error_tolerance
