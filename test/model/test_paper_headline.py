"""The paper's headline findings on config/cases/paper_*.yaml, as the engine reproduces them.

These tests guard what the engine reproduces of the paper (see docs/validation.md for the
numbers and for where the engine differs). They never tune physics: the bounds sit around
the engine's own results with room for mesh and solver changes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from drillriser_ros.case import with_overrides
from drillriser_ros.engine.analysis import simulate, solve_static
from drillriser_ros.io.case_file import CASES_DIR, load_case

#: Dynamic run [s]: 3 wave periods (the 27 s ramp), the last period analysed. Long enough
#: for the wave-frequency part of the moment and joint angles to show, short enough to stay
#: within the test budget; the mean response is the static one (start from static).
DURATION, WINDOW = 27.0, 9.0


@pytest.fixture(scope="module")
def deep():
    """Static and short dynamic results of the 2000 m case, coupled and riser alone."""
    case = load_case(Path(CASES_DIR) / "paper_2000m.yaml")
    out = {}
    for coupled in (True, False):
        c = with_overrides(case, {"drillstring.enabled": coupled})
        _, snap = solve_static(c)
        out[coupled] = (c, snap, simulate(c, duration=DURATION, window=WINDOW))
    return out


def test_coupled_riser_deflects_less_than_riser_alone(deep):
    """Paper, Sec. 3 / Fig. 2(c): the drillstring-riser interaction restricts the riser's
    deflection. Engine: 137 m coupled vs 183 m alone (static), the same in the dynamic
    envelope (paper ends, before the rig ends: 139 m). Asserted: coupled at most 90 % of
    alone, both static and dynamic."""
    static = {k: v[1].riser.deflection.max() for k, v in deep.items()}
    dynamic = {k: v[2].envelopes["riser_deflection_m"]["max"].max() for k, v in deep.items()}
    assert static[True] < 0.9 * static[False]
    assert dynamic[True] < 0.9 * dynamic[False]


def test_maximum_deflection_near_a_third_of_the_depth_from_the_mudline(deep):
    """Paper: the maximum deflection sits "around 1/3 sea depth". The engine puts it at
    z/L = 0.373 (coupled) and 0.399 (alone) above the mudline, i.e. 0.6 L below the
    surface: it agrees only if the paper's 1/3 is measured from the mudline. Asserted:
    0.3 <= z/L <= 0.45 above the mudline."""
    for case, snap, _ in deep.values():
        z_max = snap.z[np.argmax(snap.riser.deflection)]
        assert 0.3 <= z_max / case.water_depth <= 0.45


def test_deep_water_moment_concentrates_near_the_top(deep):
    """Paper: at 1000-2000 m the large bending moments are within the top 10 %. Engine,
    2000 m coupled: over the top 10 % the static moment peaks at ~3.3x the largest value in
    the middle 80 %, and the wave-induced (standard deviation) moment peaks in the top 10 %
    at ~10x anywhere below (9.9 with the rig ends, 27 s run). (The overall maximum is at the
    lower flex joint, k_b x 14 deg: a difference from the paper, see docs/validation.md.)
    Asserted: 2x and 3x."""
    case, snap, sim = deep[True]
    z, depth = snap.z, case.water_depth
    top = z >= 0.9 * depth
    middle = (z > 0.1 * depth) & (z < 0.9 * depth)
    moment = snap.riser.moment_magnitude
    assert moment[top].max() > 2.0 * moment[middle].max()
    std = sim.envelopes["riser_moment_Nm"]["std"]
    assert np.argmax(std) in np.nonzero(top)[0]
    assert std[top].max() > 3.0 * std[~top].max()


def test_deep_water_lower_flex_joint_barely_moves(deep):
    """Paper, Fig. 3(h)-(i): the upper flex joint angle follows the wave; at 1000-2000 m the
    lower one stays steady. Engine, coupled 2000 m: the lower joint's range over the window is
    ~0.01 % of the upper joint's with the rig ends (the bit excitation now enters 45 m below
    the joint, in the casing; 1.7 % with the paper's ends). Asserted: below 10 %."""
    sim = deep[True][2]
    window = sim.time >= sim.window_start
    upper = np.ptp(sim.series["upper_flex_joint_deg"][window])
    lower = np.ptp(sim.series["lower_flex_joint_deg"][window])
    assert upper > 0.05  # deg: the wave does move the top
    assert lower < 0.1 * upper


def test_shallow_water_moment_spreads_along_the_riser():
    """Paper: at 200 m the bending moment varies considerably along the whole riser, unlike
    deep water. Engine (static, coupled): the middle-80 % maximum is about the top-10 %
    maximum at 200 m (1.01x) but 0.30x of it at 2000 m. Asserted: > 0.7x at 200 m and
    a ratio at 2000 m below half the 200 m one."""
    ratios = {}
    for name in ("paper_200m", "paper_2000m"):
        case = load_case(Path(CASES_DIR) / f"{name}.yaml")
        _, snap = solve_static(case)
        z, depth, m = snap.z, case.water_depth, snap.riser.moment_magnitude
        mid = m[(z > 0.1 * depth) & (z < 0.9 * depth)].max()
        ratios[name] = mid / m[z >= 0.9 * depth].max()
    assert ratios["paper_200m"] > 0.7
    assert ratios["paper_2000m"] < 0.5 * ratios["paper_200m"]
