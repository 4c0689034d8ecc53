"""What a real sea costs the stepper, in counts: substeps, Newton iterations, factorisations.

Paper 2000 m case on a coarse 50 m mesh (about a second of CPU), from a resync at an offset
of (10, 2) m: the offset target drifts east at 0.05 m/s with a surge of 1.5 m amplitude at a
9 s period along x (a new sample every step), waves 3 m / 9 s and a current of 1.2 m/s along
x; 120 s of model time. The upper drillstring rattles against the riser through half of every
surge cycle and the error control takes up to 16 substeps there (docs/model.md "Real seas:
what the substeps resolve").

Measured per 0.1 s step: substeps mean 10.34, max 16; Newton iterations (over the substeps,
undone ones included) mean 17.34, max 39; LU factorisations (both pipes' or the drillstring's
alone, full and partial) mean 8.17 (with two corrections always, ``contraction_stop`` off:
10.43, 22.04, max 41, and 10.27; with ``time.newton_error_fraction`` 0.01 instead of the
default 0.02 as well: 9.85, 21.89, max 49, and 10.41; with the residual test alone, 0: 10.26,
28.29 and 12.44). On the pair's factors (``split_factors`` False) the same run took 10.53, 21.35
(max 44) and 6.85 LU of the pair at a fraction of 0.01, at the same speed (165-168x against
162-165x per CPU second, two runs each). The
bounds are 25 % above the means and the largest iteration count (the substeps' max is the
error control's own limit, ``time.max_substeps``; more means failed substeps halved): a change
that made the engine take twice the substeps or iterations fails here. Counts only, never
times (benchmarks/envelope.py measures the speed).
"""

from __future__ import annotations

import math

import numpy as np

from drillriser_ros.engine import Twin
from drillriser_ros.io.case_file import load_case

CASE = "config/cases/paper_2000m.yaml"
STEPS = 1200
#: Measured means (substeps, iterations, LU per step) and largest iteration count, and the
#: margin of the bounds.
SUBSTEPS_MEAN, ITERATIONS_MEAN, LU_MEAN, ITERATIONS_MAX = 10.34, 17.34, 8.17, 39
MARGIN = 1.25


def _start(twin: Twin) -> float:
    """The cell's sea, current and first offset, and a resync there; returns the model time
    of the resync [s]."""
    twin.set_inputs(vessel_offset=(10.0, 2.0), current_velocity=(1.2, 0.0),
                    wave=(3.0, 9.0, 0.0))
    twin.resync()
    return twin.time


def _surge_offset(twin: Twin, t0: float) -> None:
    """The offset target now: drifting east at 0.05 m/s from 10 m, surging 1.5 m at 9 s, from
    the resync at ``t0`` [s]."""
    tau = twin.time - t0
    twin.set_inputs(vessel_offset=(10.0 + 0.05 * tau + 1.5 * math.sin(2 * math.pi * tau / 9.0),
                                   2.0))


def _coarse_surge(contraction_stop: bool = True, newton_error_fraction: float | None = None,
                  steps: int = 600) -> dict:
    """The cell above on the coarse 50 m mesh, the whole structure's steps, for ``steps``
    steps, every integrator's one-correction stop on or off: substeps and Newton iterations
    of each step, LU factorisations per step, flex-joint angles [deg] and step-averaged
    contact forces [N] per step, and the case's ``time.max_substeps``."""
    over: dict = {"mesh.element_length": 50.0}
    if newton_error_fraction is not None:
        over["time.newton_error_fraction"] = newton_error_fraction
    case = load_case(CASE, over)
    twin = Twin(case)
    twin.multirate = False  # the whole structure's counts (multi-rate: test_multirate.py)
    for integrator in twin._dynamics.integrators():
        integrator.contraction_stop = contraction_stop
    t0 = _start(twin)
    factorizations = twin.integrator.factorizations
    substeps, iterations, upper, lower, contact = [], [], [], [], []
    for _ in range(steps):
        _surge_offset(twin, t0)
        assert twin.step().converged
        substeps.append(twin.last_substeps)
        iterations.append(twin.last_iterations)
        snap = twin.snapshot()
        upper.append(math.degrees(snap.upper_joint_angle))
        lower.append(math.degrees(snap.lower_joint_angle))
        contact.append(twin.step_contact_force.copy())
    return {"substeps": substeps, "iterations": iterations, "its": sum(iterations),
            "lu": (twin.integrator.factorizations - factorizations) / steps,
            "upper": np.array(upper), "lower": np.array(lower), "contact": np.array(contact),
            "max_substeps": case.time.max_substeps}


def test_surge_from_resync_counts_bounded():
    run = _coarse_surge(steps=STEPS)
    substeps, iterations, lu = run["substeps"], run["iterations"], run["lu"]
    print(f"\nsubsteps mean {np.mean(substeps):.2f} max {max(substeps)}; iterations mean "
          f"{np.mean(iterations):.2f} max {max(iterations)}; LU per step {lu:.2f}")
    assert np.mean(substeps) <= MARGIN * SUBSTEPS_MEAN
    assert max(substeps) <= run["max_substeps"]
    assert np.mean(iterations) <= MARGIN * ITERATIONS_MEAN
    assert max(iterations) <= MARGIN * ITERATIONS_MAX
    assert lu <= MARGIN * LU_MEAN


#: The same sea on the case's 10 m mesh for 60 s: measured LU factorisations per step (full
#: and partial) by every integrator of the twin (the whole structure's and the multi-rate
#: steps') 8.08, of which full 0.55, with the fine regions on split factors (a slow iteration
#: with no contact change refactorises both pipes of a region; their pipes are a third of
#: the structure's; 8.13 and 0.61 with two corrections always, 8.53 and 0.84 with
#: ``time.newton_error_fraction`` 0.01 as well); at 0.01, 6.80
#: and 0.07 with the regions on the pair's factors (6.75 and 0.07 on the pair's factors
#: throughout; 8.62 and 0.40 with the residual test alone, the pair's factors). A fast
#: Newton fails there now and then; the substep is taken again with robust Newton, which
#: refactorises the whole matrix every iteration. When the next 50 steps also started with
#: robust Newton (as the stepper once did), it took 12.7 LU per step, 9.3 of them full.
FINE_LU_MEAN, FINE_FULL_MEAN = 8.08, 0.55


def test_a_failed_fast_newton_is_taken_robustly_for_that_substep_only():
    case = load_case(CASE)
    twin = Twin(case)
    t0 = _start(twin)
    f0, p0 = twin.factorizations, twin.partial_factorizations[0]
    steps = 600
    for _ in range(steps):
        _surge_offset(twin, t0)
        assert twin.step().converged
    lu = (twin.factorizations - f0) / steps
    full = lu - (twin.partial_factorizations[0] - p0) / steps
    print(f"\nLU per step {lu:.2f}, full {full:.2f}")
    assert lu <= MARGIN * FINE_LU_MEAN
    assert full <= MARGIN * FINE_FULL_MEAN  # 9.3 with 50 robust steps after a failure


def test_one_correction_on_the_steps_contraction_takes_fewer_iterations_for_the_same_answer():
    """The displacement test may end the iteration after its first correction when it is
    within the test's length and the substep before, in the same step, contracted by half or
    better (``HHTIntegrator.contraction_stop``). The coarse cell, 60 s, against two
    corrections always: fewer Newton iterations (measured 10403 against 13159); against the
    residual test alone (``time.newton_error_fraction`` 0), the largest flex-joint angles
    within 1e-3 deg (measured 2.8e-5 and 1.3e-6 deg; two corrections 2.6e-5 and 2.2e-4),
    the peak step-averaged contact within 1e-4 of itself (2.7e-5; 2.4e-5) and its mean
    within 1e-3 (1.6e-4; 5e-7). The rattle on this coarse mesh is chaotic: the joint-angle
    histories of both differ from the residual test's by 0.015 and 0.0125 deg, and with a
    fraction of 0.01 by 0.015 deg, so the histories are not compared step by step."""
    one, two = _coarse_surge(), _coarse_surge(False)
    ref = _coarse_surge(False, newton_error_fraction=0.0)
    print(f"\niterations {one['its']} with the one-correction stop, {two['its']} without, "
          f"{ref['its']} on the residual test alone")
    assert one["its"] <= 0.85 * two["its"]
    for key in ("upper", "lower"):
        assert abs(one[key].max() - ref[key].max()) <= 1e-3
    peak = ref["contact"].max()
    assert abs(one["contact"].max() - peak) <= 1e-4 * peak
    mean = ref["contact"].sum()
    assert abs(one["contact"].sum() - mean) <= 1e-3 * mean
