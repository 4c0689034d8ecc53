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
within the Newton tolerance. The same cell with the twisted order and without it meets the
same bounds.
"""

from __future__ import annotations

import math

import numpy as np

from drillriser_ros.engine import Twin
from drillriser_ros.io.case_file import load_case

DURATION = 12.0


def _run(partial: bool, twisted: bool = True) -> dict:
    case = load_case("config/cases/paper_2000m.yaml", {"environment.current.surface_speed": 0.5,
                                                       "environment.current.wind_factor": 0.0})
    twin = Twin(case)
    twin.integrator.partial_refactor = partial
    twin.integrator.twisted_order = twisted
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
            "orders": {int(s[3]) for s in lus},
            "factorisations": twin.integrator.factorizations, "accepted": np.array(accepted),
            "tol": case.time.tolerance}


def _same_motion(part: dict, full: dict) -> None:
    for key in ("upper", "lower"):
        assert np.abs(part[key] - full[key]).max() <= 1e-4
    assert np.abs(part["u"] - full["u"]).max() <= 1e-6 * np.abs(full["u"]).max()
    peak = full["contact"].max()
    assert peak > 0.0
    assert np.abs(part["contact"] - full["contact"]).max() <= 5e-3 * peak
    assert abs(part["its"] - full["its"]) <= 0.1 * full["its"]
    # no substep passes on the round-off stop with its residual above the tolerance (a
    # correction cut by the contact step limit, or stale factors, must not end the iteration)
    for run in (part, full):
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


def test_the_twisted_order_can_be_switched_off_between_steps():
    """Switching the twisted order off while the factors are held in it: the next
    refactorisation starts again as numbered (or reversed), and the steps go on."""
    case = load_case("config/cases/paper_2000m.yaml", {"environment.current.surface_speed": 0.5,
                                                       "environment.current.wind_factor": 0.0})
    twin = Twin(case)
    twin.set_inputs(vessel_offset=(0.05 * case.water_depth, 0.0))
    twin.compiled_substeps = False
    for _ in range(120):
        twin.step()
    orders = {int(lu.state[3]) for lu in twin.integrator._lu.values()}
    assert 2 in orders
    twin.integrator.twisted_order = False
    assert not twin.integrator.twisted_order
    for _ in range(30):
        twin.step()
    assert all(int(lu.state[3]) != 2 for lu in twin.integrator._lu.values())
    assert np.isfinite(twin.state.u).all()
