"""The contact dashpot: one unit's impact against a semi-analytic solution.

A drillstring mass m meets the riser wall at closing speed v0. With the sharp switch the unit
is a linear spring-dashpot (K, c = 2 zeta sqrt(K m)) that carries no tension: during contact
x(t) = v0 / w_d exp(-zeta w t) sin(w_d t), and the contact ends at the first t* > 0 where
N = K x + c x' = 0; the restitution is -x'(t*) / v0 (root by brentq, to 1e-14 s). The same
impact integrated with the engine's contact law (scipy solve_ivp, rtol 1e-10) must rebound with
that restitution to 1e-4. Without the clamp the classic relation e = exp(-pi zeta /
sqrt(1 - zeta^2)) would hold; the clamp lets go earlier (e larger), which the test also shows.
With the 2 mm rounded switch (the default) the whole impact of a 0.2 m/s closing speed lies
inside the rounding and rebounds softer still; its restitution is reported in
docs/validation.md from the same integration.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from drillriser_ros.engine.contact import (
    ContactUnits,
    contact_forces,
    critical_damping,
    linear_restitution,
)

pytestmark = pytest.mark.verification

MASS, STIFFNESS, GAP = 690.0, 1.8e8, 0.173  # kg (10 m of drillstring), N/m, m


def semi_analytic_restitution(zeta: float) -> float:
    """Restitution of a clamped (no-tension) linear spring-dashpot impact."""
    w = math.sqrt(STIFFNESS / MASS)
    wd = w * math.sqrt(1 - zeta * zeta)
    c = zeta * critical_damping(STIFFNESS, MASS)

    def x(t: float) -> float:
        return math.exp(-zeta * w * t) * math.sin(wd * t) / wd

    def xd(t: float) -> float:
        return math.exp(-zeta * w * t) * (math.cos(wd * t) - zeta * w / wd * math.sin(wd * t))

    def normal(t: float) -> float:
        return STIFFNESS * x(t) + c * xd(t)
    # N > 0 just after touch (c v0 > 0) and N < 0 at half a damped period
    t_star = brentq(normal, 1e-9 / w, math.pi / wd, xtol=1e-14)
    return -xd(t_star)


def engine_restitution(zeta: float, smoothing: float, v0: float = 0.2) -> float:
    c = float(zeta * critical_damping(STIFFNESS, MASS))
    unit = ContactUnits(np.array([STIFFNESS]), GAP, 0.0, 0.01, 0.0, smoothing, c)

    def rhs(_t, y):
        res = contact_forces(unit, np.array([[GAP + y[0], 0.0]]), np.array([[y[1], 0.0]]))
        return [y[1], -res.normal[0] / MASS]

    def leave(_t, y):
        return y[0] + smoothing + 1e-12
    leave.terminal, leave.direction = True, -1
    sol = solve_ivp(rhs, (0.0, 0.1), [-smoothing, v0], events=leave, max_step=2e-5,
                    rtol=1e-10, atol=1e-13)
    assert sol.status == 1  # it did leave the wall
    return -sol.y[1, -1] / v0


@pytest.mark.parametrize("zeta", [0.05, 0.2, 0.5])
def test_sharp_switch_impact_matches_the_semi_analytic_restitution(zeta):
    want = semi_analytic_restitution(zeta)
    got = engine_restitution(zeta, smoothing=0.0)
    assert got == pytest.approx(want, abs=1e-4)
    assert want > linear_restitution(zeta)  # the no-tension clamp lets go early


def test_rounded_switch_rebounds_softer_and_no_damping_is_elastic():
    assert engine_restitution(0.0, smoothing=0.0) == pytest.approx(1.0, abs=1e-4)
    assert engine_restitution(0.0, smoothing=2e-3) == pytest.approx(1.0, abs=1e-4)
    sharp, rounded = engine_restitution(0.2, 0.0), engine_restitution(0.2, 2e-3)
    print(f"restitution at zeta 0.2, 0.2 m/s: sharp {sharp:.4f}, rounded 2 mm {rounded:.4f}")
    assert sharp < rounded < 1.0
