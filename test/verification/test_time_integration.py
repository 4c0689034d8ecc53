"""Time integration: second-order convergence in dt and energy conservation of Newmark."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sla

from drillriser_ros.case import Case, with_overrides
from drillriser_ros.engine import Twin
from drillriser_ros.engine.assembly import DISP, RISER, SLOPE, X, Y, assemble
from drillriser_ros.engine.forces import force_model
from drillriser_ros.engine.integrator import HHTIntegrator, State

pytestmark = pytest.mark.verification

SPAN = 500.0  # m
#: Wave-forced run [s], shorter than the wave ramp so the forcing is smooth (C-infinity).
DURATION = 18.0
RAMP = 27.0


def _wave_case(alpha: float, step: float) -> Case:
    # riser alone: no contact; current + 3 m / 9 s wave; Rayleigh damping kept (linear).
    # Newton tolerance 1e-10 (the residual test alone) so that the iteration error stays far
    # below the time error.
    return with_overrides(Case(), {
        "water_depth": SPAN, "drillstring.enabled": False, "mesh.elements": 25,
        "time.hht_alpha": alpha, "time.step": step, "environment.wave.ramp_time": RAMP,
        "time.tolerance": 1e-10, "time.newton_error_fraction": 0.0})


def _final_displacement(alpha: float, step: float) -> np.ndarray:
    twin = Twin(_wave_case(alpha, step))
    for _ in range(int(round(DURATION / step))):
        twin.step(step)
    s = twin.structure
    return np.concatenate([twin.state.u[s.dof(RISER, c, DISP)] for c in (X, Y)])


@pytest.mark.parametrize("alpha", [0.0, -0.05, -0.3])
def test_time_step_convergence_is_second_order(alpha):
    """Riser displacement at t = 18 s for dt = 0.4, 0.2, 0.1 s vs a dt = 0.1/16 s reference.

    Newmark average acceleration (alpha = 0) and HHT-alpha are second-order accurate; the
    forcing (drag with relative velocity, a cosine-ramped Airy wave within its ramp) is
    smooth. Asserted slope 2 +/- 0.3 (the reference's own error is 1/256 of the finest run's).
    dt = 0.8 s is left out: it is not yet in the asymptotic range (error 36x that at 0.4 s).
    """
    ref = _final_displacement(alpha, 0.1 / 16)
    steps = np.array([0.4, 0.2, 0.1])
    errors = [np.abs(_final_displacement(alpha, dt) - ref).max() for dt in steps]
    slope = np.polyfit(np.log(steps), np.log(errors), 1)[0]
    assert slope == pytest.approx(2.0, abs=0.3)


def _linear_free_vibration(alpha: float):
    """Undamped, load-free riser (no drag, no added mass, no current, no wave, no contact)."""
    case = with_overrides(Case(), {
        "water_depth": SPAN, "drillstring.enabled": False, "mesh.elements": 25,
        "fluids.drag_coefficient": 0.0, "fluids.inertia_coefficient": 1.0,
        "environment.current.surface_speed": 0.0, "environment.wind.speed": 0.0,
        "environment.wave.height": 0.0, "damping.ratio": 0.0, "time.hht_alpha": alpha})
    s = assemble(case)
    solver = HHTIntegrator(s, force_model(case, s), (0.0, 0.0), alpha=alpha)
    zeros = np.zeros((s.nodes, 2))

    def flow(t: float):
        return zeros, zeros

    # initial shape: half sine in x plus a full sine in y, with consistent slopes
    u = np.zeros(s.ndof)
    z = s.z
    u[s.dof(RISER, X, DISP)] = 2.0 * np.sin(math.pi * z / SPAN)
    u[s.dof(RISER, X, SLOPE)] = 2.0 * math.pi / SPAN * np.cos(math.pi * z / SPAN)
    u[s.dof(RISER, Y, DISP)] = 0.7 * np.sin(2 * math.pi * z / SPAN)
    u[s.dof(RISER, Y, SLOPE)] = 1.4 * math.pi / SPAN * np.cos(2 * math.pi * z / SPAN)
    # consistent initial acceleration M a = -K u on the free dofs (initial_state() sets a = 0)
    free = s.free
    k = s.stiffness.toarray()
    m = s.mass.toarray()
    a = np.zeros(s.ndof)
    a[free] = sla.solve(m[np.ix_(free, free)], -(k @ u)[free], assume_a="pos")
    v = np.zeros(s.ndof)
    state = State(0.0, u, v, a, solver.history(u, v, np.zeros(s.ndof)))

    def energy(st: State) -> tuple[float, float]:
        return 0.5 * st.v @ (s.mass @ st.v), 0.5 * st.u @ (s.stiffness @ st.u)

    return s, solver, state, flow, energy


def test_newmark_conserves_energy_of_linear_free_vibration():
    """E = 1/2 v^T M v + 1/2 u^T K u stays constant to 1e-10 relative over 1000 steps.

    The trapezoidal rule (HHT alpha = 0) conserves this quadratic invariant exactly for an
    undamped linear system; what remains is round-off accumulated over the steps (measured
    ~1e-13). 1000 steps of 0.1 s span more than one period of the first mode (~67 s), and
    the kinetic share must reach at least half of E, so energy really is exchanged.
    """
    s, solver, state, flow, energy = _linear_free_vibration(0.0)
    presc = np.zeros(s.prescribed.size)
    ke0, pe0 = energy(state)
    e0 = ke0 + pe0
    worst, kin_max = 0.0, 0.0
    for _ in range(1000):
        state, info = solver.step(state, 0.1, presc, flow)
        ke, pe = energy(state)
        worst = max(worst, abs(ke + pe - e0) / e0)
        kin_max = max(kin_max, ke / e0)
    assert worst <= 1e-10
    assert kin_max >= 0.5


def test_hht_alpha_dissipates_energy():
    """With alpha = -0.05 the same free vibration loses energy (the scheme's numerical
    damping of the higher modes). Asserted: a loss of more than 1e-4 of E after 1000 steps,
    a bound six orders above the round-off drift of the alpha = 0 run."""
    s, solver, state, flow, energy = _linear_free_vibration(-0.05)
    presc = np.zeros(s.prescribed.size)
    e0 = sum(energy(state))
    for _ in range(1000):
        state, _ = solver.step(state, 0.1, presc, flow)
    assert sum(energy(state)) < (1 - 1e-4) * e0
