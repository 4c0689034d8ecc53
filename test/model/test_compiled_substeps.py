"""The compiled substep loop gives the Python loop's numbers to the last bit.

``Twin.step`` takes the substeps of a step in one compiled call (``stepper.substep_loop``)
while their fast Newton converges, and hands over to the Python loop (robust Newton,
halvings) at the first one that does not. Both run the same operations in the same order, so
the states must be *equal*, not close: displacements, velocities, accelerations and history
vectors, the clocks and the applied offset, the step-averaged contact force, the last forces,
the substep and iteration counts and the LU counters. Cases: the rattling 2000 m cell (0.5 m/s
current, offset target stepped to 5 % of the depth), the same with so few Newton iterations
allowed that fast Newton fails and the Python loop takes over inside steps, the 1000 m case
with vessel wave motion and the drill bit, and the riser alone. (The multi-rate steps,
test_multirate.py, are compiled only: these twins take the whole structure's substeps.)
"""

from __future__ import annotations

import numpy as np
import pytest

from drillriser_ros.engine import Twin
from drillriser_ros.io.case_file import load_case

RATTLE = {"environment.current.surface_speed": 0.5, "environment.current.wind_factor": 0.0}


def _run(case_file: str, overrides: dict, compiled: bool, duration: float,
         offset: float, max_iterations: int | None = None) -> tuple[Twin, list, int]:
    twin = Twin(load_case(case_file, overrides))
    twin.compiled_substeps = compiled
    twin.multirate = False  # the whole structure's substeps: the loop both paths share
    if max_iterations is not None:
        twin.integrator.max_iterations = max_iterations
    robust = 0
    step = twin.integrator.step

    def counting_step(*args, **kwargs):
        nonlocal robust
        robust += bool(kwargs.get("robust", False))
        return step(*args, **kwargs)

    twin.integrator.step = counting_step
    twin.set_inputs(vessel_offset=(offset, 0.0))
    record = []
    for _ in range(int(round(duration / twin.case.time.step))):
        twin.step()
        scf = twin.step_contact_force
        record.append((twin.last_substeps, twin.last_iterations, twin.last_error,
                       None if scf is None else scf.copy()))
    return twin, record, robust


def _assert_equal(a: Twin, b: Twin, ra: list, rb: list) -> None:
    for key in ("u", "v", "a", "g"):
        assert np.array_equal(getattr(a.state, key), getattr(b.state, key)), key
    assert a.state.t == b.state.t
    da, db = a._dynamics, b._dynamics
    assert da._phase == db._phase and da._elapsed == db._elapsed and da._calm == db._calm
    assert np.array_equal(a.applied_offset, b.applied_offset)
    assert np.array_equal(a.applied_offset_velocity, b.applied_offset_velocity)
    assert len(ra) == len(rb)
    for (sa, ia, ea, ca), (sb, ib, eb, cb) in zip(ra, rb, strict=True):
        assert (sa, ia, ea) == (sb, ib, eb)
        assert (ca is None) == (cb is None)
        if ca is not None:
            assert np.array_equal(ca, cb)
    fa, fb = a.last_forces, b.last_forces
    assert np.array_equal(fa.vector, fb.vector)
    assert np.array_equal(fa.riser_load, fb.riser_load)
    assert (fa.contact is None) == (fb.contact is None)
    if fa.contact is not None:
        assert np.array_equal(fa.contact.normal, fb.contact.normal)
        assert np.array_equal(fa.contact.force, fb.contact.force)
        assert np.array_equal(fa.contact.active, fb.contact.active)
    assert a.last_info.iterations == b.last_info.iterations
    assert a.last_info.residual == b.last_info.residual
    assert a.integrator.factorizations == b.integrator.factorizations
    assert a.integrator.partial_factorizations == b.integrator.partial_factorizations
    assert np.array_equal(a.snapshot().contact_force, b.snapshot().contact_force)


def test_rattling_cell_equal_to_the_python_loop() -> None:
    case = "config/cases/paper_2000m.yaml"
    a, ra, _ = _run(case, RATTLE, True, 12.0, 100.0)
    b, rb, _ = _run(case, RATTLE, False, 12.0, 100.0)
    assert max(r[0] for r in ra) >= 2  # the cell does take substeps
    _assert_equal(a, b, ra, rb)


def test_hand_over_to_robust_newton_equal_to_the_python_loop() -> None:
    case = "config/cases/paper_2000m.yaml"
    a, ra, robust_a = _run(case, RATTLE, True, 6.0, 100.0, max_iterations=3)
    b, rb, robust_b = _run(case, RATTLE, False, 6.0, 100.0, max_iterations=3)
    assert robust_a > 0  # fast Newton failed inside steps and the Python loop took over
    assert robust_a == robust_b
    _assert_equal(a, b, ra, rb)


@pytest.mark.parametrize("case, overrides, offset", [
    ("config/cases/paper_1000m.yaml", {"vessel.wave_motion_amplitude": 1.5}, 30.0),
    ("config/cases/paper_2000m.yaml", {"drillstring.enabled": False}, 100.0),
])
def test_other_cases_equal_to_the_python_loop(case: str, overrides: dict,
                                              offset: float) -> None:
    a, ra, _ = _run(case, overrides, True, 6.0, offset)
    b, rb, _ = _run(case, overrides, False, 6.0, offset)
    _assert_equal(a, b, ra, rb)


def test_slots_prepared_before_the_first_step_change_nothing() -> None:
    """``Twin.prepare_steps`` makes the factor slots of the whole structure and the fine
    regions before the first step (a live engine's first step then costs what every step
    costs): the steps keep those slots, and the numbers are those of a twin that made them
    in its first step, multi-rate steps included (1.5 m surge at 9 s, 1.2 m/s along it)."""
    def run(prepare: bool) -> tuple[Twin, list, int]:
        twin = Twin(load_case("config/cases/paper_2000m.yaml"))
        integrators = twin._dynamics.integrators()
        if prepare:
            twin.prepare_steps()
        slots = [i._slots for i in integrators]
        whole_and_regions = 1 + len(twin._dynamics._fine.regions)
        assert [s is not None for s in slots[:whole_and_regions]] == [prepare] * \
            whole_and_regions
        twin.set_inputs(vessel_offset=(10.0, 2.0), current_velocity=(1.2, 0.0),
                        wave=(3.0, 9.0, 0.0))
        twin.resync()
        t0 = twin.time
        record, multirate = [], 0
        for _ in range(150):
            tau = twin.time - t0
            twin.set_inputs(vessel_offset=(10.0 + 0.05 * tau + 1.5 * np.sin(2 * np.pi * tau
                                                                            / 9.0), 2.0))
            twin.step()
            multirate += twin._dynamics.last_multirate
            record.append((twin.last_substeps, twin.last_iterations, twin.last_error,
                           twin.step_contact_force.copy()))
        if prepare:  # kept, not made again
            assert all(i._slots is s for i, s in zip(integrators, slots, strict=True)
                       if s is not None)
        return twin, record, multirate

    a, ra, multirate = run(True)
    b, rb, _ = run(False)
    assert multirate > 0  # the regions stepped too
    _assert_equal(a, b, ra, rb)
