"""Refactorising only the stretch a contact change reaches gives the same motion.

The Newton iteration of a step keeps its LU between steps and, when contact units open or
close, refactorises only the stretch of the iteration matrix the change reaches, in the dof
order (bottom-up, top-down, or twisted: from both ends towards a middle block) where that
stretch is shortest (``integrator._refactor``); a slow iteration with no unit changed does
the same over the closed units whose tangents moved by more than ``TANGENT_CHANGE`` of
their node's constant diagonal, so in a rattling cell nearly every refactorisation is partial.
Modified Newton then runs on factors whose untouched blocks hold older drag and contact
tangents; the converged steps must not notice. Paper 2000 m case in a rattling cell (0.5 m/s
current, offset target stepped to 5 % of the depth), 12 s of model time, with and without
it: flex-joint angles within 1e-4 deg, displacements within 1e-6 of their largest value, the
step-averaged contact force within 0.5 % of its peak, and the Newton iterations within 10 %
(the count of work, not a time); and every substep of both runs ends with its residual
within the Newton tolerance (these runs on the residual test alone). The same cell with the
twisted order and without it meets the same bounds; the default displacement test against
the residual test alone takes fewer iterations for the same motion, its contact within the
honest-step bound of 5 % of the peak.

The tests of the partial refactorisation run on the pair's factors. With split factors (the
default for the whole structure), the fast Newton iteration solves with P, the iteration
matrix with the riser's block taken without the contact and no coupling of the riser to the
drillstring (``engine/split.py``). Checked below:

* the solve is P^-1 exactly: against a dense solve of P assembled in numpy from the constant
  iteration matrix and the node blocks the factors hold (``Factors.blocks``), to 1e-9 of
  the solution's largest entry, in a rattling state with units closed;
* the motion is the pair's: the rattling cell (residual test alone) with split factors
  against the pair's factors, within the same bounds (flex-joint angles 1e-4 deg,
  displacements 1e-6 of their largest value, contact 0.5 % of its peak, every accepted
  substep's residual within the tolerance); the Newton iterations within 15 % (measured
  804 against 733 for the pair's);
* a contact change refactorises the drillstring alone: most factorisations in that cell
  are the drillstring's, counted as partial (measured 558 of 585; the test asks for half);
* the drillstring's factors may be held twisted about its middle (eliminated from both ends
  towards a middle block), as the pair's are: in that cell its partial refactorisations
  then redo less of it for the same motion, and the solve is P^-1 in both its orders;
* the multi-rate steps' fine regions take split factors too, their coarse step the pair's.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from drillriser_ros.engine import Twin
from drillriser_ros.engine.integrator import _solve_factors
from drillriser_ros.engine.split import PIPE_BW, PIPE_WIDTH, SPLIT, TWISTED, _assemble_pipe
from drillriser_ros.io.case_file import load_case

DURATION = 12.0


def _run(partial: bool, twisted: bool = True, newton_error_fraction: float = 0.0,
         split: bool = False) -> dict:
    # the residual test alone by default, so that every substep's residual can be held to
    # the tolerance (the displacement test has its own test below)
    case = load_case("config/cases/paper_2000m.yaml", {
        "environment.current.surface_speed": 0.5, "environment.current.wind_factor": 0.0,
        "time.newton_error_fraction": newton_error_fraction})
    twin = Twin(case)
    twin.integrator.partial_refactor = partial
    twin.integrator.twisted_order = twisted
    # the pair's factors (the orders and their partial refactorisations) unless asked for
    # the split ones (the split-factor tests below)
    twin.integrator.split_factors = split
    twin.set_inputs(vessel_offset=(0.05 * case.water_depth, 0.0))
    accepted: list[float] = []  # residual / load scale of every converged substep
    step = twin.integrator.step

    def recording_step(*args, **kwargs):
        state, info = step(*args, **kwargs)
        accepted.append(info.residual)
        return state, info

    twin.integrator.step = recording_step
    twin.compiled_substeps = False  # every substep through integrator.step, recorded
    upper, lower, contact, u = [], [], [], []
    its = 0
    for _ in range(int(round(DURATION / case.time.step))):
        twin.step()
        its += twin.last_iterations
        snap = twin.snapshot()
        upper.append(math.degrees(snap.upper_joint_angle))
        lower.append(math.degrees(snap.lower_joint_angle))
        contact.append(snap.contact_force.copy())
        u.append(twin.state.u.copy())
    lus = [lu[2] for lu in twin.integrator._lu.values()]
    return {"upper": np.array(upper), "lower": np.array(lower), "contact": np.array(contact),
            "u": np.array(u), "its": its, "partial": sum(int(s[4]) for s in lus),
            "redone": sum(int(s[5]) for s in lus) / twin.integrator.s.ndof,
            "orders": {int(s[3]) for s in lus}, "pipe_orders": {int(s[6]) for s in lus},
            "factorisations": twin.integrator.factorizations, "accepted": np.array(accepted),
            "tol": case.time.tolerance}


def _same_motion(part: dict, full: dict, same_newton: bool = True, u_rtol: float = 1e-6,
                 contact_rtol: float = 5e-3) -> None:
    """The motion bounds (displacements within ``u_rtol`` of their largest value, the
    step-averaged contact force within ``contact_rtol`` of its peak); with
    ``same_newton`` (both runs on one Newton test) also the iterations within 10 % and every
    substep's residual within the tolerance."""
    for key in ("upper", "lower"):
        assert np.abs(part[key] - full[key]).max() <= 1e-4
    assert np.abs(part["u"] - full["u"]).max() <= u_rtol * np.abs(full["u"]).max()
    peak = full["contact"].max()
    assert peak > 0.0
    assert np.abs(part["contact"] - full["contact"]).max() <= contact_rtol * peak
    if same_newton:
        assert abs(part["its"] - full["its"]) <= 0.1 * full["its"]
    # no substep passes on the round-off stop with its residual above the tolerance (a
    # correction cut by the contact step limit, or stale factors, must not end the iteration)
    for run in (part, full) if same_newton else ():
        assert run["accepted"].max() <= run["tol"] * (1 + 1e-9)


def test_the_twisted_order_gives_the_same_motion_with_shorter_refactorisations():
    """The rattle's changes are spread along the string: the twisted order is taken, and it
    redoes less of the matrix per partial refactorisation than the two one-way orders
    (measured 0.46 against 0.51 of it), for the same motion."""
    twisted, one_way = _run(True), _run(True, twisted=False)
    share = {k: r["redone"] / r["partial"] for k, r in (("twisted", twisted),
                                                         ("one way", one_way))}
    print(f"dofs redone per partial LU, fraction of the matrix: {share}")
    assert 2 in twisted["orders"] and 2 not in one_way["orders"]
    assert share["twisted"] < 0.95 * share["one way"]
    _same_motion(twisted, one_way)


def test_partial_refactorisation_gives_the_same_motion():
    part, full = _run(True), _run(False)
    print(f"partial: {part['partial']} of {part['factorisations']} LU, {part['its']} its; "
          f"full: {full['factorisations']} LU, {full['its']} its")
    # the cell does exercise it: nearly every refactorisation is partial
    assert part["partial"] > 0.9 * part["factorisations"]
    assert full["partial"] == 0
    _same_motion(part, full)


def _rattling_twin(steps: int = 60, split: bool = True) -> Twin:
    """The rattling cell (0.5 m/s current, offset target at 5 % of the depth) after
    ``steps`` steps of the Python substep loop (its per-length factors in
    ``integrator._lu``), on split factors or the pair's."""
    case = load_case("config/cases/paper_2000m.yaml", {
        "environment.current.surface_speed": 0.5, "environment.current.wind_factor": 0.0})
    twin = Twin(case)
    twin.integrator.split_factors = split
    twin.set_inputs(vessel_offset=(0.05 * case.water_depth, 0.0))
    twin.compiled_substeps = False
    for _ in range(steps):
        twin.step()
    return twin


def test_the_twisted_order_can_be_switched_off_between_steps():
    """Switching the twisted order off while the factors are held in it: the next
    refactorisation starts again as numbered (or reversed), and the steps go on."""
    twin = _rattling_twin(120, split=False)  # the pair's factors, in their orders
    orders = {int(lu.state[3]) for lu in twin.integrator._lu.values()}
    assert 2 in orders
    twin.integrator.twisted_order = False
    assert not twin.integrator.twisted_order
    for _ in range(30):
        twin.step()
    assert all(int(lu.state[3]) != 2 for lu in twin.integrator._lu.values())
    assert np.isfinite(twin.state.u).all()


def test_the_displacement_test_ends_the_iteration_sooner_for_the_same_motion():
    """The default ``time.newton_error_fraction`` (0.02: the iteration also ends when a
    correction, at most half the one before, is below 2 % of the 2 mm error tolerance)
    against the residual test alone, in the same rattling cell: the flex-joint angles as
    above, the displacements within 1e-5 of their largest value (measured 4.5e-6, the angles
    4e-5 deg), the step-averaged contact force within 5 % of its peak, the honest-step bound
    (measured 3.06 %: the iteration's stop moves the rattle's contact in proportion, 0.28,
    0.44, 1.00, 3.06, 5.85 and 19.9 % at fractions of 0.005, 0.01, 0.015, 0.02, 0.03 and
    0.05; the mean contact +0.07 % at 0.02), and fewer Newton iterations (measured 512
    against 733; the accepted residuals are then up to 3e-2 of the load scale instead of
    1e-4)."""
    fraction = load_case("config/cases/paper_2000m.yaml").time.newton_error_fraction
    assert fraction == 0.02
    both, residual = _run(True, newton_error_fraction=fraction), _run(True)
    print(f"iterations: {both['its']} with the displacement test, {residual['its']} without; "
          f"largest accepted residual / load scale {both['accepted'].max():.2e}")
    _same_motion(both, residual, same_newton=False, u_rtol=1e-5, contact_rtol=0.05)
    assert both["its"] <= 0.9 * residual["its"]
    assert residual["accepted"].max() <= residual["tol"] * (1 + 1e-9)


def test_the_displacement_test_follows_the_error_tolerance_into_every_integrator():
    """2 % of the 2 mm error tolerance in the whole structure's integrator and in every
    multi-rate integrator (coarse step and fine regions); off in a fixed-step run."""
    twin = Twin(load_case("config/cases/paper_2000m.yaml"))
    integrators = twin._dynamics.integrators()
    assert len(integrators) > 1  # the case has multi-rate regions
    assert all(g.displacement_tolerance == pytest.approx(4e-5) for g in integrators)
    assert all(g.options.du_tol == pytest.approx(4e-5) for g in integrators)
    fixed = Twin(load_case("config/cases/paper_2000m.yaml", {"time.error_tolerance": 0.0}))
    assert fixed.integrator.options.du_tol == 0.0


# ---------------------------------------------------------------------- split factors
def _assembled_by_definition(fp: np.ndarray, cp: np.ndarray, start: int, end: int,
                             reverse: bool) -> np.ndarray:
    """``_assemble_pipe`` entry by entry: row j, band column q holds the entry of the rows
    j - PIPE_BW + q in [start, end) (reversed: of the dofs half - 1 - those), the first
    PIPE_BW columns cleared from the pipe's start, everything else kept."""
    out = fp.copy()
    half, width = cp.shape
    if start == 0:
        out[:end, :PIPE_BW] = 0.0
    for j in range(start, end):
        c = half - 1 - j if reverse else j
        for q in range(width):
            if start <= j - PIPE_BW + q < end:
                out[j, PIPE_BW + q] = cp[c, 2 * PIPE_BW - q] if reverse else cp[c, q]
    return out


def test_a_pipes_band_is_assembled_entry_for_entry():
    """The assembly of a pipe's constant band into its factor storage (the rows of a whole
    band row copied in a loop of fixed length, the first and last PIPE_BW rows clipped)
    writes exactly the entries of its definition, for stretches that start and end at
    either end of the pipe, within PIPE_BW of them and in between, shorter than a band and
    empty, in both orders."""
    half = 96
    rng = np.random.default_rng(7)
    cp = rng.standard_normal((half, 2 * PIPE_BW + 1))
    stretches = {(s, e) for s in (0, 1, PIPE_BW - 1, PIPE_BW, 2 * PIPE_BW + 1, 40, half - 3)
                 for e in (s, s + 1, s + PIPE_BW, s + 2 * PIPE_BW + 1, half - 1, half)
                 if s <= e <= half}
    for start, end in sorted(stretches):
        for reverse in (False, True):
            fp = rng.standard_normal((half, PIPE_WIDTH))
            want = _assembled_by_definition(fp, cp, start, end, reverse)
            _assemble_pipe(fp, cp, start, end, reverse)
            assert np.array_equal(fp, want), (start, end, reverse)


def _dense_p(twin: Twin, dt: float) -> np.ndarray:
    """P of the step length ``dt`` [s], from the integrator's constant band and the blocks
    its factors hold."""
    g = twin.integrator
    fac = g._lu[dt]
    cb = g._constant_band(dt).band  # column band: cb[j, bw + i - j] = A[i, j]
    n, bw = cb.shape[0], g._bw
    a = np.zeros((n, n))
    for j in range(n):
        for i in range(max(0, j - bw), min(n, j + bw + 1)):
            a[i, j] = cb[j, bw + i - j]
    op = 1.0 + g.alpha
    tr = g._work.tr
    blocks = fac.blocks
    for p in range(tr.shape[0]):
        for aa in range(4):
            for bb in range(4):
                a[tr[p, aa], tr[p, bb]] -= op * blocks[p, aa, bb]
    # what P leaves out: the riser's coupling to the drillstring
    assert np.all(blocks[:, 0:2, 2:4] == 0.0)
    return a


@pytest.mark.parametrize("steps, pipe_order", [(60, 0), (120, TWISTED)])
def test_the_split_solve_is_the_inverse_of_p(steps: int, pipe_order: int):
    """With the drillstring's factors as numbered (after 60 steps of the rattling cell) and
    twisted about its middle (after 120, once the spread changes made it the shorter)."""
    twin = _rattling_twin(steps)
    assert twin.last_forces is not None and twin.last_forces.contact.active.sum() > 10
    g = twin.integrator
    split = [dt for dt, lu in g._lu.items()
             if int(lu.state[3]) == SPLIT and int(lu.state[6]) == pipe_order]
    assert split, "no split factors in that order were made in the rattling cell"
    rng = np.random.default_rng(3)
    for dt in split:
        fac = g._lu[dt]
        a = _dense_p(twin, dt)
        b = rng.standard_normal(a.shape[0]) * g._free  # prescribed rows: zero
        x = b.copy()
        _solve_factors(g._mat, fac, 1.0 + g.alpha, x)
        ref = np.linalg.solve(a, b)
        assert np.abs(x - ref).max() <= 1e-9 * np.abs(ref).max()


def test_split_factors_give_the_pairs_motion():
    split, pair = _run(True, split=True), _run(True, split=False)
    print(f"split: {split['factorisations']} LU ({split['partial']} of the drillstring "
          f"alone), {split['its']} its; pair: {pair['factorisations']} LU, {pair['its']} its")
    _same_motion(split, pair, same_newton=False)
    for run in (split, pair):
        assert run["accepted"].max() <= run["tol"] * (1 + 1e-9)
    assert abs(split["its"] - pair["its"]) <= 0.15 * pair["its"]
    assert SPLIT in split["orders"] and SPLIT not in pair["orders"]
    # a contact change refactorises the drillstring alone
    assert split["partial"] > 0.5 * split["factorisations"]


def test_the_drillstrings_twisted_order_gives_the_same_motion_with_shorter_refactorisations():
    """Split factors whose drillstring may be held twisted (the default) against the
    drillstring as numbered only: the twisted order is taken, its partial refactorisations
    redo less of the drillstring (measured 0.46 against 0.50 of its dofs), and the motion
    is the same within the bounds above (measured: flex-joint angles 4e-7 deg,
    displacements 1.3e-8 of their largest, the contact 7e-6 of its peak; 805 against 804
    Newton iterations)."""
    twisted, numbered = _run(True, split=True), _run(True, twisted=False, split=True)
    share = {k: r["redone"] / r["partial"] for k, r in (("twisted", twisted),
                                                         ("numbered", numbered))}
    print(f"dofs redone per partial LU, fraction of the pair's dofs: {share}")
    assert TWISTED in twisted["pipe_orders"] and TWISTED not in numbered["pipe_orders"]
    assert twisted["partial"] > 0.5 * twisted["factorisations"]
    assert share["twisted"] < 0.95 * share["numbered"]
    _same_motion(twisted, numbered)


def test_the_fine_regions_take_split_factors_and_the_coarse_step_the_pairs():
    twin = Twin(load_case("config/cases/paper_2000m.yaml"))
    fine = twin._dynamics._fine
    assert fine is not None and fine.regions and fine.modes  # the case has multi-rate steps
    assert twin.integrator.options.split
    assert all(r.integrator.options.split for r in fine.regions)
    assert not any(m.coarse.options.split for m in fine.modes)


def test_the_riser_alone_has_no_split_factors():
    twin = Twin(load_case("config/cases/paper_2000m.yaml", {"drillstring.enabled": False}))
    assert not twin.integrator.options.split
