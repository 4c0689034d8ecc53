"""The default time step is honest: a run at a quarter of it changes the answers by < 1 %.

Criterion (engine issue): flex-joint angle amplitudes and the maximum contact force of the
paper's coupled 2000 m case at the default step stay within 1 % of a run at step / 4. The
lower flex joint barely moves at 2000 m (amplitude ~0.005 deg, all of it from the 1 Hz bit
excitation), so its amplitude is compared with an absolute floor of 0.001 deg (1/4000 of the
4 deg API RP 16Q maximum, 1/2000 of the 2 deg mean limit); the floor is documented in
docs/model.md. The default also resolves the fastest excitation (bit
at rpm/60 = 1 Hz) with 10 steps per cycle.
"""

from __future__ import annotations

import numpy as np
import pytest

from drillriser_ros.engine.analysis import simulate
from drillriser_ros.io.case_file import load_case

#: Relative tolerance of the criterion.
REL = 0.01
#: Absolute floor on flex-joint amplitude differences [deg].
AMPLITUDE_FLOOR_DEG = 0.001
#: Simulated time and window [s]: 3 wave periods of ramp, then 7 more, the last 3 analysed.
DURATION, WINDOW = 90.0, 27.0


def _measures(step: float) -> dict[str, float]:
    case = load_case(None, {"time.step": step})
    r = simulate(case, duration=DURATION, window=WINDOW)
    w = r.time >= r.window_start
    s = r.series
    return {"upper_amp": float(np.ptp(s["upper_flex_joint_deg"][w])),
            "lower_amp": float(np.ptp(s["lower_flex_joint_deg"][w])),
            "max_contact": float(s["max_contact_force_N"][w].max())}


@pytest.mark.verification
def test_default_step_within_one_percent_of_quarter_step() -> None:
    default = load_case().time.step
    coarse = _measures(default)
    fine = _measures(default / 4)
    print(f"dt={default}: {coarse}\ndt={default / 4}: {fine}")
    for key in ("upper_amp", "lower_amp"):
        assert abs(coarse[key] - fine[key]) <= max(REL * abs(fine[key]), AMPLITUDE_FLOOR_DEG)
    assert abs(coarse["max_contact"] - fine["max_contact"]) <= REL * fine["max_contact"]
    # the step resolves the 1 Hz bit excitation with at least 10 steps per cycle
    case = load_case()
    bit_hz = case.drillstring.bit_frequency or abs(case.drillstring.rpm) / 60
    assert default * bit_hz <= 0.1 + 1e-12
