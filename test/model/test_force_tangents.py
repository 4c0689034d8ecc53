"""Tangents of the nonlinear loads against central finite differences.

Drag (:func:`morison.drag_force`), contact with friction and rotation
(:func:`contact.contact_forces`, both ``d_disp`` and ``d_vel``, in the sharp and rounded
parts of the switch), and the assembled per-node blocks of :func:`forces.evaluate`. The
Newton iteration counts of real steps are checked as an indirect test of the assembled tangent.
"""

from __future__ import annotations

import numpy as np
import pytest

from drillriser_ros.case import Case, with_overrides
from drillriser_ros.engine import Twin
from drillriser_ros.engine.assembly import assemble
from drillriser_ros.engine.contact import ContactUnits, contact_forces
from drillriser_ros.engine.forces import evaluate, force_model
from drillriser_ros.engine.morison import drag_force

#: Central differences with a relative step 1e-6: truncation ~ step^2 ~ 1e-12 relative and
#: round-off ~ 1e-16 / 1e-6 = 1e-10 relative, so 1e-6 relative to the tangent's magnitude
#: leaves four orders of margin while still catching any wrong term (which is O(1)).
FD_STEP = 1e-6
RTOL = 1e-6

GAP = 0.173  # m, the paper's annulus gap


def _fd_jacobian(fun, x: np.ndarray, step: float) -> np.ndarray:
    """J[..., i, j] = d fun(x)[..., i] / d x[..., j] for x [n, k], by central differences."""
    n, k = x.shape
    cols = []
    for j in range(k):
        dx = np.zeros_like(x)
        dx[:, j] = step
        cols.append((fun(x + dx) - fun(x - dx)) / (2 * step))
    return np.stack(cols, axis=-1)


def test_drag_tangent_matches_finite_differences():
    """d f / d w of f = c |w| w for random relative velocities (magnitudes 0.05-2 m/s)."""
    rng = np.random.default_rng(7)
    n = 12
    coef = rng.uniform(50.0, 400.0, n)  # 1/2 rho C_d D l [kg/m]
    w = rng.normal(size=(n, 2)) * rng.uniform(0.05, 2.0, (n, 1))
    _, jac = drag_force(coef, w)
    fd = _fd_jacobian(lambda ww: drag_force(coef, ww)[0], w, FD_STEP * 0.01)
    np.testing.assert_allclose(jac, fd, rtol=0, atol=RTOL * np.abs(jac).max())
    # and the force itself is 1/2 rho C_d D |w| w (exact formula)
    f, _ = drag_force(coef, w)
    np.testing.assert_allclose(f, coef[:, None] * np.hypot(w[:, 0], w[:, 1])[:, None] * w,
                               rtol=1e-15)


def test_drag_at_zero_relative_velocity_is_finite_and_zero():
    """|w| w is differentiable at 0 with derivative 0: no NaN from w / |w|."""
    f, jac = drag_force(np.array([100.0]), np.zeros((1, 2)))
    assert np.all(f == 0) and np.all(jac == 0)


def _units(n: int, smoothing: float, friction: float = 0.3, surface: float = 0.47,
           damping: float = 0.0) -> ContactUnits:
    rng = np.random.default_rng(11)
    return ContactUnits(stiffness=rng.uniform(1e7, 5e7, n), gap=GAP, friction=friction,
                        slip_velocity=0.05, surface_speed=surface, smoothing=smoothing,
                        damping=damping)


def _contact_states(n: int, smoothing: float, penetration: tuple[float, float]
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Random directions, penetrations delta - G in ``penetration``, velocities ~0.3 m/s."""
    rng = np.random.default_rng(3)
    ang = rng.uniform(-np.pi, np.pi, n)
    delta = GAP + rng.uniform(*penetration, n)
    d = np.column_stack([np.cos(ang), np.sin(ang)]) * delta[:, None]
    d_dot = rng.normal(scale=0.3, size=(n, 2))
    return d, d_dot


@pytest.mark.parametrize("smoothing, penetration", [
    (0.0, (1e-3, 3e-2)),       # sharp switch, closed units
    (2e-3, (3e-3, 3e-2)),      # rounded switch, beyond the rounding (linear spring)
    (2e-3, (-1.5e-3, 1.5e-3)),  # rounded switch, inside the quadratic rounding
], ids=["sharp", "rounded-linear", "rounded-ramp"])
@pytest.mark.parametrize("surface", [0.47, -0.47, 0.0], ids=["ccw", "cw", "no-rotation"])
@pytest.mark.parametrize("damping", [0.0, 2e5], ids=["no-dashpot", "dashpot"])
def test_contact_tangents_match_finite_differences(smoothing, penetration, surface, damping):
    """d F / d d and d F / d d_dot with friction 0.3 and drillstring rotation, 16 random units.

    The finite-difference step (1e-6 of the gap, ~1.7e-7 m) stays far from the kinks of the
    piecewise law (states are at least 5e-4 m from them), so the force is smooth over it.
    """
    n = 16
    units = _units(n, smoothing, surface=surface, damping=damping)
    d, d_dot = _contact_states(n, smoothing, penetration)
    if damping:
        # closing (not separating) units, so the dashpot never drives N to its zero clamp
        nrm = d / np.hypot(d[:, 0], d[:, 1])[:, None]
        closing = np.einsum("ij,ij->i", nrm, d_dot)
        d_dot = d_dot + nrm * (np.abs(closing) - closing)[:, None]
    if smoothing > 0:
        pen = np.hypot(d[:, 0], d[:, 1]) - GAP
        assert np.all(np.abs(np.abs(pen) - smoothing) > 4e-4)  # away from the kinks
    res = contact_forces(units, d, d_dot)
    assert np.all(res.active)
    step = FD_STEP * GAP
    fd_disp = _fd_jacobian(lambda x: contact_forces(units, x, d_dot).force, d, step)
    fd_vel = _fd_jacobian(lambda x: contact_forces(units, d, x).force, d_dot, step)
    np.testing.assert_allclose(res.d_disp, fd_disp, rtol=0,
                               atol=RTOL * np.abs(res.d_disp).max())
    np.testing.assert_allclose(res.d_vel, fd_vel, rtol=0,
                               atol=RTOL * max(np.abs(res.d_vel).max(), 1.0))


def test_contact_force_direction_and_friction_sense():
    """Riser centre displaced +x from the drillstring centre: the drillstring touches the bore
    on its own -x side and the wall pushes it along +x with N = K (delta - G) (beyond the
    rounding). Counter-clockwise rotation moves its surface at that point along -y, so the
    wall's friction on the drillstring points +y, with magnitude mu N phi(omega R)."""
    units = _units(1, 0.0, friction=0.2, surface=1.0)
    pen = 0.01
    d = np.array([[GAP + pen, 0.0]])
    res = contact_forces(units, d, np.zeros((1, 2)))
    k = units.stiffness[0]
    assert res.normal[0] == pytest.approx(k * pen, rel=1e-12)
    assert res.force[0, 0] == pytest.approx(k * pen, rel=1e-12)
    # engine convention: -mu N phi(v_s) t with t = +y and v_s = -omega R = -1 m/s
    phi = -1.0 / np.sqrt(1.0 + units.slip_velocity**2)
    assert res.force[0, 1] == pytest.approx(-0.2 * k * pen * phi, rel=1e-12)


def test_open_gap_gives_no_force_and_no_tangent():
    """delta < G - smoothing: every unit open, force and both tangents exactly zero."""
    for smoothing in (0.0, 2e-3):
        units = _units(8, smoothing)
        d, d_dot = _contact_states(8, smoothing, (-0.15, -smoothing - 1e-4))
        res = contact_forces(units, d, d_dot)
        assert not np.any(res.active)
        for arr in (res.force, res.normal, res.d_disp, res.d_vel):
            assert np.all(arr == 0.0)


def test_assembled_force_tangents_match_finite_differences():
    """Per-node blocks d f / d u and d f / d v of :func:`forces.evaluate` (riser and
    drillstring, drag with relative velocity, contact with friction and rotation) against
    central differences of the assembled force vector over the translational dofs."""
    case = with_overrides(Case(), {"water_depth": 100.0, "mesh.elements": 6,
                                   "contact.friction": 0.3})
    s = assemble(case)
    model = force_model(case, s)
    rng = np.random.default_rng(5)
    tr = s.translational()  # [n, 4]: riser x, y, ds x, y
    u = np.zeros(s.ndof)
    v = np.zeros(s.ndof)
    # riser displaced ~1 m, drillstring following to within +/- 0.2 m: most units closed,
    # some open, none within 1e-4 m of a kink of the contact law
    u[tr[:, 0:2].ravel()] = rng.normal(scale=1.0, size=2 * s.nodes)
    rel = rng.normal(size=(s.nodes, 2))
    rel *= (GAP + rng.uniform(-0.05, 0.03, (s.nodes, 1))) / np.hypot(*rel.T)[:, None]
    u[tr[:, 2]] = u[tr[:, 0]] - rel[:, 0]
    u[tr[:, 3]] = u[tr[:, 1]] - rel[:, 1]
    pen = np.hypot(*rel.T) - GAP
    sm = case.contact.smoothing
    assert np.all(np.minimum(np.abs(pen - sm), np.abs(pen + sm)) > 1e-4)
    v[tr.ravel()] = rng.normal(scale=0.3, size=tr.size)
    flow_vel = rng.normal(scale=0.8, size=(s.nodes, 2))
    flow_acc = rng.normal(scale=0.3, size=(s.nodes, 2))
    base = evaluate(model, u, v, flow_vel, flow_acc, s.ndof)
    assert base.contact is not None and np.any(base.contact.active)
    step = FD_STEP * GAP
    m = tr.shape[1]
    for which, tangent in (("u", base.d_disp), ("v", base.d_vel)):
        fd = np.zeros_like(tangent)
        for q in range(m):
            du = np.zeros(s.ndof)
            du[tr[:, q]] = step  # perturb dof q at every node: the blocks are node-local
            if which == "u":
                fp = evaluate(model, u + du, v, flow_vel, flow_acc, s.ndof).vector
                fm = evaluate(model, u - du, v, flow_vel, flow_acc, s.ndof).vector
            else:
                fp = evaluate(model, u, v + du, flow_vel, flow_acc, s.ndof).vector
                fm = evaluate(model, u, v - du, flow_vel, flow_acc, s.ndof).vector
            fd[:, :, q] = ((fp - fm) / (2 * step))[tr]
        np.testing.assert_allclose(tangent, fd, rtol=0, atol=RTOL * np.abs(tangent).max())
    # contact is internal: what the riser gets, the drillstring gets with the opposite sign
    fc = base.contact.force
    f_rx = base.vector[tr[:, 0]]
    drag_x = model.drag_coef * np.hypot(*(flow_vel - v[tr[:, 0:2]]).T) * \
        (flow_vel[:, 0] - v[tr[:, 0]]) + model.inertia_coef * flow_acc[:, 0]
    np.testing.assert_allclose(f_rx, drag_x - fc[:, 0], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(base.vector[tr[:, 2]], fc[:, 0], rtol=1e-15)


def test_newton_iterations_stay_few_with_contact():
    """Indirect check of the assembled tangent: a coupled 500 m riser with contact over most
    of its length, current, 3 m wave and bit excitation converges in a bounded number of
    Newton iterations per step. The engine runs a modified Newton (the LU is reused while
    the residual falls 10x per iteration), so convergence is not quadratic by design and only
    loose bounds are asserted: mean <= 10 and max <= 20 per step (measured: mean 2.5, max 9;
    the engine gives up at 30). A tangent with a wrong sign or a missing friction term stalls
    the iteration and hits the limit. On the residual test alone (``time.newton_error_fraction``
    0): a stalled iteration whose corrections still halve must not pass on their size.
    """
    case = with_overrides(Case(), {"water_depth": 500.0, "mesh.elements": 25,
                                   "environment.wave.ramp_time": 5.0,
                                   "time.newton_error_fraction": 0.0})
    twin = Twin(case)
    assert np.count_nonzero(twin.snapshot().contact_force) >= 5
    its = [twin.step().iterations for _ in range(60)]
    assert np.mean(its) <= 10
    assert max(its) <= 20
