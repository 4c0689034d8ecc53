"""Twin.resync: the static state at the present inputs, with the model clock kept."""

import numpy as np

from drillriser_ros.engine.twin import Twin
from drillriser_ros.io.case_file import load_case

CASE = "config/cases/paper_2000m.yaml"
COARSE = {"mesh.element_length": 25.0}


def test_resync_gives_the_static_state_at_the_new_offset_and_keeps_the_clock():
    twin = Twin(load_case(CASE, COARSE))
    for _ in range(5):
        twin.step()
    twin.set_inputs(vessel_offset=(40.0, -10.0))
    twin.resync()
    assert twin.time == 0.5
    reference = Twin(load_case(CASE, {**COARSE, "vessel.offset_x": 40.0,
                                      "vessel.offset_y": -10.0}))
    # both are static solves to the Newton tolerance (1e-6 of the load scale)
    assert np.max(np.abs(twin.state.u - reference.state.u)) < 1e-6
    assert not np.any(twin.state.v)
    twin.step()
    assert abs(twin.time - 0.6) < 1e-12
