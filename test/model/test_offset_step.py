"""An offset step the vessel must drive to: the coupled stepper stays converged and cheap.

Paper 2000 m case on a coarse 50 m mesh (a few seconds of CPU): the offset target jumps from 0
to 5 % of the depth (100 m) and the follower drives there (0.1 m/s^2, up to 2.5 m/s, ~70 s).
Over 90 s of model time every step converges, and Newton needs few iterations per substep
(counted on each step's last substep): the mean over the run is at most 6 (measured 2.3), the
most at most 20 (measured 10; the engine gives up at 30); the substeps the local error
estimate asks for stay at or below 8 (measured mean 6.6, the rattle of the coarse string).
These are counts, not times (benchmarks/envelope.py measures the speed).
"""

from __future__ import annotations

import numpy as np

from drillriser_ros.engine import Twin
from drillriser_ros.io.case_file import load_case

CASE = "config/cases/paper_2000m.yaml"


def test_five_percent_offset_step_converges_in_few_iterations():
    case = load_case(CASE, {"mesh.element_length": 50.0})
    twin = Twin(case)
    twin.set_inputs(vessel_offset=(0.05 * case.water_depth, 0.0))
    per_substep, substeps = [], []
    for _ in range(900):
        info = twin.step()
        assert info.converged
        per_substep.append(info.iterations)
        substeps.append(twin.last_substeps)
    assert np.mean(per_substep) <= 6.0
    assert max(per_substep) <= 20
    assert max(substeps) <= 8
    assert abs(twin.applied_offset[0] - 100.0) < 0.01  # arrived
