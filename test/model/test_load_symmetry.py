"""Symmetry and equilibrium of the coupled model.

Mirrored and rotated load cases give mirrored and rotated responses; the contact force is
zero while the gap is open; the reactions at the prescribed dofs balance the applied loads.
All on a coupled 500 m riser (25 elements) with contact, friction and drillstring rotation.
"""

from __future__ import annotations

import numpy as np
import pytest

from drillriser_ros.case import Case, with_overrides
from drillriser_ros.engine import Twin
from drillriser_ros.engine.assembly import DISP, DRILLSTRING, RISER, X, Y
from drillriser_ros.engine.forces import evaluate

#: Symmetry tolerance, relative to the largest value of each quantity. The Newton tolerance
#: is tightened to 1e-10 (and the displacement test turned off) so that differences in the
#: iteration paths of the two solves stay far below it (measured: positions ~1e-13, contact
#: forces ~5e-11, since N = K x penetration amplifies the position round-off by K / N_max).
SYM_RTOL = 1e-8
STEPS = 20  # dynamic steps after the static start (2 s with waves and bit excitation)

BASE = {
    "water_depth": 500.0, "mesh.elements": 25, "time.tolerance": 1e-10,
    "time.newton_error_fraction": 0.0,
    "vessel.offset_x": 8.0, "vessel.offset_y": 3.0,
    "environment.current.direction": 20.0, "environment.wind.direction": 35.0,
    "environment.wave.direction": -30.0, "environment.wave.ramp_time": 5.0,
    "drillstring.bit_direction": 50.0, "contact.friction": 0.2,
}


def _case(over: dict | None = None) -> Case:
    return with_overrides(Case(), {**BASE, **(over or {})})


def _directions(case: Case) -> dict[str, float]:
    env = case.environment
    return {"environment.current.direction": env.current.direction,
            "environment.wind.direction": env.wind.direction,
            "environment.wave.direction": env.wave.direction,
            "drillstring.bit_direction": case.drillstring.bit_direction}


def _mirror_x(case: Case) -> Case:
    """Reflect x -> -x: offsets and directions mirrored, and the rotary speed reversed (a
    reflection turns counter-clockwise rotation into clockwise)."""
    over = {k: 180.0 - v for k, v in _directions(case).items()}
    over.update({"vessel.offset_x": -case.vessel.offset_x, "drillstring.rpm":
                 -case.drillstring.rpm})
    return with_overrides(case, over)


def _rotate(case: Case, degrees: float) -> Case:
    """Rotate the whole load case about z (a rotation keeps the sense of rotation)."""
    c, s = np.cos(np.radians(degrees)), np.sin(np.radians(degrees))
    ox, oy = case.vessel.offset_x, case.vessel.offset_y
    over = {k: v + degrees for k, v in _directions(case).items()}
    over.update({"vessel.offset_x": c * ox - s * oy, "vessel.offset_y": s * ox + c * oy})
    return with_overrides(case, over)


def _run(case: Case) -> list:
    twin = Twin(case)
    snaps = [twin.snapshot()]
    for _ in range(STEPS):
        twin.step()
    snaps.append(twin.snapshot())
    return snaps


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-300))


def _assert_transformed(snaps_a, snaps_b, matrix: np.ndarray) -> None:
    """Responses b = matrix applied to responses a (vectors), scalars equal."""
    for a, b in zip(snaps_a, snaps_b, strict=True):
        assert np.count_nonzero(a.contact_force) >= 5  # the check includes contact
        for pa, pb in ((a.riser, b.riser), (a.drillstring, b.drillstring)):
            assert _rel(pb.position, pa.position @ matrix.T) <= SYM_RTOL
            assert _rel(pb.slope, pa.slope @ matrix.T) <= SYM_RTOL
            assert _rel(pb.moment_magnitude, pa.moment_magnitude) <= SYM_RTOL
            assert _rel(pb.deflection, pa.deflection) <= SYM_RTOL
        assert _rel(b.contact_force, a.contact_force) <= SYM_RTOL
        assert b.upper_joint_angle == pytest.approx(a.upper_joint_angle, rel=SYM_RTOL)
        assert b.lower_joint_angle == pytest.approx(a.lower_joint_angle, rel=SYM_RTOL)
        assert _rel(b.riser_load, a.riser_load @ matrix.T) <= SYM_RTOL


#: Load sets for the mirror test: offset alone (current, wind and wave off), current and
#: wind alone (no offset, no wave), and everything at once.
LOAD_SETS = {
    "offset-only": {"vessel.offset_x": 12.0, "vessel.offset_y": 0.0,
                    "environment.current.surface_speed": 0.0, "environment.wind.speed": 0.0,
                    "environment.wave.height": 0.0},
    "current-only": {"vessel.offset_x": 0.0, "vessel.offset_y": 0.0,
                     "environment.current.direction": 0.0, "environment.wind.direction": 0.0,
                     "environment.wave.height": 0.0},
    "combined": {},
}


@pytest.mark.parametrize("load", list(LOAD_SETS))
def test_mirrored_load_case_gives_mirrored_response(load):
    """Offset +x vs -x, current/wind/wave/bit directions theta vs 180 - theta, rpm reversed:
    x components change sign, y components do not (static start and 20 dynamic steps)."""
    case = _case(LOAD_SETS[load])
    _assert_transformed(_run(case), _run(_mirror_x(case)), np.diag([-1.0, 1.0]))


def test_mirror_without_reversing_rotation_is_not_a_symmetry():
    """Friction from drillstring rotation breaks the mirror symmetry: without reversing rpm
    the mirrored case differs (guards that the test above really exercises the rotation
    term). The difference must exceed the symmetry tolerance by orders (measured ~1e-3)."""
    case = _case()
    mirrored = with_overrides(_mirror_x(case), {"drillstring.rpm": case.drillstring.rpm})
    a, b = _run(case)[0], _run(mirrored)[0]
    flip = np.diag([-1.0, 1.0])
    assert _rel(b.drillstring.position, a.drillstring.position @ flip.T) > 1e3 * SYM_RTOL


def test_current_direction_180_is_a_point_reflection():
    """Current, wind, wave and bit reversed (theta + 180) with the offset reversed: a
    rotation by 180 degrees, rpm unchanged; every vector response changes sign."""
    case = _case()
    _assert_transformed(_run(case), _run(_rotate(case, 180.0)), -np.eye(2))


@pytest.mark.parametrize("degrees", [90.0, -37.0])
def test_rotated_load_case_rotates_the_response(degrees):
    """Rotating offset and every direction by theta rotates positions, slopes and loads by
    theta and leaves magnitudes (deflection, moment, contact force, joint angles) unchanged."""
    case = _case()
    c, s = np.cos(np.radians(degrees)), np.sin(np.radians(degrees))
    _assert_transformed(_run(case), _run(_rotate(case, degrees)), np.array([[c, -s], [s, c]]))


def test_contact_force_is_zero_while_the_gap_is_open():
    """No current, wind, wave or offset: only the 0.02 m bit excitation (gap 0.173 m) moves
    the drillstring, so every unit stays open and the contact force is exactly zero."""
    case = with_overrides(_case(), {
        "vessel.offset_x": 0.0, "vessel.offset_y": 0.0,
        "environment.current.surface_speed": 0.0, "environment.wind.speed": 0.0,
        "environment.wave.height": 0.0})
    twin = Twin(case)
    assert np.all(twin.snapshot().contact_force == 0.0)
    moved = 0.0
    for _ in range(STEPS):
        twin.step()
        snap = twin.snapshot()
        assert np.all(snap.contact_force == 0.0)
        rel = snap.riser.position - snap.drillstring.position
        assert np.hypot(rel[:, 0], rel[:, 1]).max() < twin.structure.gap
        moved = max(moved, float(snap.drillstring.deflection.max()))
    assert moved > 1e-3  # the drillstring did move


@pytest.mark.parametrize("drillstring", [True, False], ids=["coupled", "riser-alone"])
def test_static_reactions_balance_applied_loads(drillstring):
    """Sum over the prescribed translational dofs of (K u - f) equals minus the sum of the
    applied lateral loads (drag; contact is internal and cancels), per direction.

    K annihilates a rigid lateral translation (bending, tension and flex-joint springs act on
    differences and slopes), so summing K u - f over all translational rows leaves -sum f;
    the free rows are zero to the Newton tolerance. With the tolerance 1e-10 of the largest
    nodal load, the balance holds to 1e-6 relative to the total load with margin.
    """
    case = with_overrides(_case(), {"drillstring.enabled": drillstring})
    twin = Twin(case)
    s = twin.structure
    u = twin.state.u
    f = evaluate(twin.forces_model, u, np.zeros_like(u), twin.sea.current,
                 np.zeros_like(twin.sea.current), s.ndof)
    r = s.stiffness @ u - f.vector
    presc = set(s.prescribed.tolist())
    pipes = (RISER, DRILLSTRING) if drillstring else (RISER,)
    for comp in (X, Y):
        rows = np.concatenate([s.dof(p, comp, DISP) for p in pipes])
        applied = float(f.vector[rows].sum())
        reaction = float(sum(r[i] for i in rows if i in presc))
        total = float(np.abs(f.vector[rows]).sum())
        assert abs(reaction + applied) <= 1e-6 * total
        if drillstring:  # the drillstring carries only contact forces
            fc = f.contact.force
            assert float(f.vector[s.dof(DRILLSTRING, comp, DISP)].sum()) == pytest.approx(
                float(fc[:, comp].sum()), rel=1e-12)
