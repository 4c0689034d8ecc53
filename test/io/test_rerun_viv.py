"""The VIV power-in regions for Rerun: the strips lie where the hand computation puts the
lock-in band of a sheared current, and the .rrd holds one entity per best-ranked mode."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from drillriser_ros.assessments.viv import screen, screening_modes
from drillriser_ros.case import case_from_dict
from drillriser_ros.engine import Twin
from drillriser_ros.io.rerun.viv import VIV_POWER_IN, power_in_strips, write_viv_rrd

pytestmark = pytest.mark.io

DEPTH = 300.0
U0 = 1.2


@pytest.fixture(scope="module")
def sheared():
    # bare joints (one shedding diameter) on a uniform mesh (one element length h)
    case = case_from_dict({"water_depth": DEPTH, "drillstring": {"enabled": False},
                           "riser": {"buoyancy_factor": 0.0},
                           "mesh": {"joint_element_fraction": 1.0},
                           "environment": {"wind": {"speed": 0.0}, "current": {
                               "profile": [[0.0, U0, 0.0], [DEPTH, 0.0, 0.0]]}}})
    twin = Twin(case, start_static=True)
    s = screen(case, screening_modes(case, twin), twin.sea.current)
    return case, twin, s


def test_strips_lie_in_the_lock_in_band(sheared) -> None:
    case, twin, s = sheared
    pos = twin.snapshot().riser.position
    pieces = power_in_strips(s, pos, exaggeration=10.0)
    assert len(pieces) == 3
    h = DEPTH / (s.z.size - 1)
    d, st, b = case.riser.outer_diameter, case.viv.strouhal, case.viv.lock_in_band
    for j, label, strips in pieces:
        assert label.startswith(f"mode {int(s.mode_index[j]) + 1}:")
        f = s.frequency[j]
        lo = (1 - b) * f * DEPTH * d / (st * U0)
        hi = (1 + b) * f * DEPTH * d / (st * U0)
        for strip in strips:
            assert strip.shape[1] == 3
            # nodes inside the band; a strip may reach one element beyond to be drawable
            assert strip[:, 2].min() >= lo - h - 1e-9 and strip[:, 2].max() <= hi + h + 1e-9
            np.testing.assert_allclose(strip[:, :2], 10.0 * pos[np.searchsorted(
                s.z, strip[:, 2])], rtol=0, atol=1e-12)


def test_rrd_has_the_power_in_entities(sheared, tmp_path: Path) -> None:
    _, twin, s = sheared
    path = write_viv_rrd(tmp_path / "viv.rrd", s, twin.snapshot().riser.position,
                         twin.sea.current)
    assert path.stat().st_size > 1000
    exe = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    out = subprocess.run([exe, "rrd", "print", str(path)], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    for k in (1, 2, 3):
        assert f"{VIV_POWER_IN}/mode_{k}" in out.stdout
