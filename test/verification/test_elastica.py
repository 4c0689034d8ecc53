"""Small-rotation beam theory against an exact large-deflection elastica of a tensioned riser.

The engine is geometrically linear: lateral displacement w(z) over the vertical span, slope
w' = tan(theta) ~ theta, tension fixed by weight. The exact planar elastica of the same riser
(inextensible, arc length s in [0, L]) is solved here independently with
:func:`scipy.integrate.solve_bvp`:

    theta' = kappa,  EI kappa' = V sin(theta) - H cos(theta),  x' = sin(theta),
    z' = cos(theta), H' = -q, V' = w,

with the bottom at the origin on the lower flex joint's spring (EI kappa(0) = k_b theta(0)),
the top at the vessel offset (here 0) on the upper joint's spring (EI kappa(L) = -k_t
theta(L)) and the tensioner's vertical force V(L) = T_top; q is the current's drag per
length (horizontal), w the submerged weight per length. The riser is the paper's 2000 m
riser alone (buoyed over its whole length, so w is constant), under a uniform current
scaled until the exact largest inclination is 5, 10, 15, 20 or 25 deg. The same q is fed to
the engine as a uniform current table.

Error of the small-rotation answer = the largest of the relative errors of the maximum
inclination, the maximum bending moment and the maximum lateral deflection. The table in
docs/validation.md and the default ``MODEL_VALIDITY_ANGLE`` of assessments/limits.py (the
inclination past which that error exceeds 1 %) come from here.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_bvp
from scipy.optimize import brentq

from drillriser_ros.assessments.limits import MODEL_VALIDITY_ANGLE, MODEL_VALIDITY_ERROR
from drillriser_ros.case import with_overrides
from drillriser_ros.engine.analysis import solve_static
from drillriser_ros.io.case_file import load_case

pytestmark = pytest.mark.verification

TARGETS_DEG = (5.0, 10.0, 15.0, 20.0, 25.0)
#: Errors measured by this module (docs/validation.md), asserted to +/- 0.1 percentage point
#: (solve_bvp tolerance 1e-6 and the engine's mesh move them by < 0.02 points).
MEASURED = {5.0: 0.0015, 10.0: 0.0060, 15.0: 0.0139, 20.0: 0.0252, 25.0: 0.0404}

BASE = with_overrides(load_case(), {"drillstring.enabled": False, "environment.wind.speed": 0.0})
L = BASE.water_depth


def _engine(q: float):
    """Engine static solution under a uniform drag q [N/m] (riser alone)."""
    fl, r = BASE.fluids, BASE.riser
    d_h = r.buoyed_hydrodynamic_diameter or r.outer_diameter
    speed = math.sqrt(2 * q / (fl.seawater_density * fl.drag_coefficient * d_h))
    case = with_overrides(BASE, {"environment.current.profile": [[0.0, speed, 0.0],
                                                                 [L, speed, 0.0]]})
    twin, snap = solve_static(case)
    load = snap.riser_load[snap.riser_span][1:-1, 0]
    np.testing.assert_allclose(load, q, rtol=1e-9)
    return twin, snap


TWIN0, _ = _engine(1.0)
STRUCT = TWIN0.structure
EI = STRUCT.riser.bending_stiffness
W = STRUCT.riser_tension.weight - STRUCT.riser_tension.uplift
T_TOP = STRUCT.riser_tension.top_tension
S = np.linspace(0.0, L, 20001)


def elastica(q: float):
    """solve_bvp solution of the planar elastica under drag q [N/m]."""
    kb, kt = BASE.riser.lower_joint_stiffness, BASE.riser.upper_joint_stiffness

    def rhs(_s, y):
        th, k, _x, _z, h, v = y
        one = np.ones_like(th)
        return np.vstack([k, (v * np.sin(th) - h * np.cos(th)) / EI, np.sin(th), np.cos(th),
                          -q * one, W * one])

    def bc(a, b):
        return np.array([a[2], a[3], EI * a[1] - kb * a[0], b[2], b[5] - T_TOP,
                         EI * b[1] + kt * b[0]])

    grid = np.linspace(0.0, L, 4001)
    y = np.zeros((6, grid.size))
    y[3] = grid
    y[4] = q * (L / 2 - grid)
    y[5] = T_TOP - W * (L - grid)
    sol = solve_bvp(rhs, bc, grid, y, tol=1e-6, max_nodes=400000)
    assert sol.status == 0, sol.message
    return sol


def exact_maxima(q: float) -> tuple[float, float, float]:
    """(max inclination [rad], max moment [N m], max lateral deflection [m]) of the elastica."""
    y = elastica(q).sol(S)
    return float(np.abs(y[0]).max()), float(np.abs(EI * y[1]).max()), float(np.abs(y[2]).max())


def small_rotation_error(target_deg: float) -> dict[str, float]:
    """Relative errors of the engine where the exact largest inclination is ``target_deg``."""
    target = math.radians(target_deg)
    q = brentq(lambda qq: exact_maxima(qq)[0] - target, 1.0, 400.0, xtol=1e-6)
    th, m, x = exact_maxima(q)
    _, snap = _engine(q)
    th_e = float(snap.riser.rotation.max())
    m_e = float(snap.riser.moment_magnitude.max())
    x_e = float(snap.riser.deflection.max())
    errs = {"inclination": abs(th_e / th - 1), "moment": abs(m_e / m - 1),
            "deflection": abs(x_e / x - 1)}
    errs["max"] = max(errs.values())
    errs["q"] = q
    return errs


@pytest.fixture(scope="module")
def table() -> dict[float, dict[str, float]]:
    out = {t: small_rotation_error(t) for t in TARGETS_DEG}
    for t, e in out.items():
        print(f"{t:4.0f} deg: q = {e['q']:.1f} N/m, inclination {100 * e['inclination']:.2f} %, "
              f"moment {100 * e['moment']:.2f} %, deflection {100 * e['deflection']:.2f} %")
    return out


def test_elastica_agrees_with_the_engine_at_small_angles():
    """At 1 deg the two theories must agree (error O(theta^2) ~ 3e-4): the BVP is right."""
    q = brentq(lambda qq: exact_maxima(qq)[0] - math.radians(1.0), 0.01, 50.0, xtol=1e-8)
    th, m, x = exact_maxima(q)
    _, snap = _engine(q)
    assert snap.riser.rotation.max() == pytest.approx(th, rel=1e-3)
    assert snap.riser.moment_magnitude.max() == pytest.approx(m, rel=2e-3)
    assert snap.riser.deflection.max() == pytest.approx(x, rel=1e-3)


def test_small_rotation_error_table(table):
    """The error grows ~ theta^2 and matches the table of docs/validation.md."""
    for t in TARGETS_DEG:
        assert table[t]["max"] == pytest.approx(MEASURED[t], abs=1e-3), t
    errs = np.array([table[t]["max"] for t in TARGETS_DEG])
    assert np.all(np.diff(errs) > 0)
    slope = np.polyfit(np.log(TARGETS_DEG), np.log(errs), 1)[0]
    assert 1.5 < slope < 2.5


def test_validity_angle_is_where_the_error_passes_one_percent(table):
    """MODEL_VALIDITY_ANGLE is the inclination where the error crosses MODEL_VALIDITY_ERROR,
    interpolated in log-log between the table's angles (to 0.5 deg)."""
    errs = np.array([table[t]["max"] for t in TARGETS_DEG])
    crossing = math.exp(np.interp(math.log(MODEL_VALIDITY_ERROR), np.log(errs),
                                  np.log(TARGETS_DEG)))
    assert math.degrees(MODEL_VALIDITY_ANGLE) == pytest.approx(crossing, abs=0.5)
