"""The modal analysis linearises each closed contact unit with the force model's own normal
force: at the flex-joint bores (gaps of 83 mm against the 173 mm annulus) the scalar annulus
gap gave a normal force of -4 MN, 60 times the largest real one."""

from __future__ import annotations

import numpy as np
import pytest

from drillriser_ros.engine import Twin
from drillriser_ros.engine.modal import _normal_tangent
from drillriser_ros.io.case_file import load_case


def test_contact_tangent_uses_each_units_normal_force() -> None:
    twin = Twin(load_case(None, {}))
    res = twin.last_forces.contact
    gap = twin.forces_model.contact.gap
    closed = np.nonzero(res.active)[0]
    assert np.any(gap[closed] < twin.structure.gap - 1e-6)  # bore units are among them
    tr = twin.structure.translational()
    u = twin.state.u
    for i in closed:
        d = u[tr[i, 0:2]] - u[tr[i, 2:4]]
        delta = float(np.hypot(*d))
        t = np.array([-d[1], d[0]]) / delta
        a = _normal_tangent(twin, int(i))
        # the tangential stiffness is N / delta, N the force model's normal force (>= 0)
        assert t @ a @ t == pytest.approx(res.normal[i] / delta, rel=1e-9, abs=1e-9)
        assert t @ a @ t >= 0.0
