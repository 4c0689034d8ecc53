"""Adaptive substeps resolve the drillstring's contact dynamics; the fixed step no longer pumps.

At 1000 m the drillstring is pressed only lightly against the riser and the 1 Hz bit keeps
contact units opening and closing. With the undamped contact and HHT alpha = -0.05 of the
first release, a fixed 0.1 s step pumped energy into that motion (the lower flex joint swung by
~1 deg, contact peaks reached ~0.5 MN). The contact dashpot (damping ratio 0.2) and alpha = -0.3
(docs/model.md, "Contact transients") remove that artefact: the fixed 0.1 s step now stays
within 15 % of the converged peak contact force and within 0.05 deg of its lower-joint range.
The reference is a fixed 0.0125 s step (with the buoyancy modules' mass 0.025 s is not
converged). The adaptive twin asked for 0.1 s must land on the converged answer with the
default 2 mm local error tolerance and with 1 mm: lower joint range to 0.002 deg (0.05 % of
the 4 deg API limit), peak contact force to 5 %.

The set-up is the paper's literal drillstring ends (clamped vertical at the flex joints) on
the uniform 10 m mesh, where the artefact was: with the rig ends (the default) the drillstring
is held by the flex-joint bores and a fixed 0.1 s step agrees with 0.025 s even with the first
release's integrator (docs/model.md).
"""

from __future__ import annotations

import numpy as np
import pytest

from drillriser_ros.engine.analysis import simulate
from drillriser_ros.io.case_file import load_case

pytestmark = pytest.mark.verification

CASE = "config/cases/paper_1000m.yaml"
DURATION, WINDOW = 60.0, 20.0


#: The paper's ends on a uniform mesh: the set-up whose fixed-step artefact is tested here.
PAPER_ENDS = {"drillstring.end_condition": "paper", "mesh.joint_element_fraction": 1.0}


def _run(overrides: dict) -> tuple[float, float]:
    r = simulate(load_case(CASE, {**PAPER_ENDS, **overrides}), duration=DURATION,
                 window=WINDOW)
    w = r.time >= r.window_start
    return (float(np.ptp(r.series["lower_flex_joint_deg"][w])),
            float(r.series["max_contact_force_N"][w].max()))


def test_adaptive_step_matches_converged_fixed_step() -> None:
    ref_range, ref_contact = _run({"time.step": 0.0125, "time.error_tolerance": 0.0})
    fix_range, fix_contact = _run({"time.step": 0.1, "time.error_tolerance": 0.0})
    # the default 2 mm tolerance removes the energy-pumping artefact ...
    dflt_range, dflt_contact = _run({"time.step": 0.1})
    # ... and 1 mm reaches the converged answer
    fine_range, fine_contact = _run({"time.step": 0.1, "time.error_tolerance": 1e-3})
    print(f"fixed 0.0125 s: {ref_range:.4f} deg, {ref_contact:.0f} N; fixed 0.1 s: "
          f"{fix_range:.4f} deg, {fix_contact:.0f} N; adaptive 2 mm: {dflt_range:.4f} deg, "
          f"{dflt_contact:.0f} N; adaptive 1 mm: {fine_range:.4f} deg, {fine_contact:.0f} N")
    assert abs(fix_range - ref_range) <= 0.05 and abs(fix_contact - ref_contact) <= \
        0.15 * ref_contact
    for rng, peak in ((dflt_range, dflt_contact), (fine_range, fine_contact)):
        assert abs(rng - ref_range) <= 0.002
        assert abs(peak - ref_contact) <= 0.05 * ref_contact


def test_smooth_deep_water_keeps_one_substep() -> None:
    """The 2000 m case in calm conditions: one substep with the paper's ends; with the rig
    ends (the default) the wave, once ramped up (t ~ 20 s), makes the drillstring bear on the
    upper flex-joint bore and a few steps need two substeps (measured over 30 s: mean 1.10,
    max 2, error estimate at most 1.5 mm). Asserted: max 1 / max 2 and mean <= 1.25."""
    from drillriser_ros.engine import Twin

    for overrides, most, mean in ((PAPER_ENDS, 1, 1.0), ({}, 2, 1.25)):
        twin = Twin(load_case(overrides=overrides))
        subs = []
        for _ in range(300):
            twin.step()
            subs.append(twin.last_substeps)
        assert max(subs) <= most, overrides
        assert np.mean(subs) <= mean, overrides
        assert twin.last_error < load_case().time.error_tolerance
