"""The default step is honest in a hard cell: an offset step, not only calm conditions.

Paper 2000 m case, the offset target steps from 0 to 5 % of the depth and the follower drives
there; 60 s of model time (acceleration, cruise at up to 2.5 m/s). The default run (0.1 s with
adaptive substeps) against a run at a quarter of the step: the largest upper and lower
flex-joint angles within 1 % (or 0.01 deg), the peak contact force within 5 %. The contact
force compared is the engine's reported one, averaged over each 0.1 s output interval
(docs/model.md "Contact force reported"): the impulse of the drillstring's millisecond impacts,
which a 0.1 s step resolves, rather than their instantaneous peak, which no 10 Hz twin can.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from drillriser_ros.engine import Twin
from drillriser_ros.io.case_file import load_case

pytestmark = pytest.mark.verification

DURATION = 60.0
REL, FLOOR_DEG, CONTACT_REL = 0.01, 0.01, 0.05


def _run(divide: int) -> dict[str, float]:
    case = load_case("config/cases/paper_2000m.yaml", {})
    dt = case.time.step / divide
    twin = Twin(case)
    twin.set_inputs(vessel_offset=(0.05 * case.water_depth, 0.0))
    upper = lower = peak = 0.0
    window = np.zeros(twin.structure.nodes)
    for k in range(int(round(DURATION / dt))):
        twin.step(dt)
        snap = twin.snapshot()
        upper = max(upper, math.degrees(snap.upper_joint_angle))
        lower = max(lower, math.degrees(snap.lower_joint_angle))
        window += snap.contact_force / divide
        if (k + 1) % divide == 0:
            peak = max(peak, float(window.max()))
            window[:] = 0.0
    return {"upper": upper, "lower": lower, "peak": peak}


def test_offset_step_default_step_within_tolerance_of_quarter_step():
    coarse, fine = _run(1), _run(4)
    print(f"dt: {coarse}\ndt/4: {fine}")
    for key in ("upper", "lower"):
        assert abs(coarse[key] - fine[key]) <= max(REL * fine[key], FLOOR_DEG)
    assert abs(coarse["peak"] - fine["peak"]) <= CONTACT_REL * fine["peak"]
