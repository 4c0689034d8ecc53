"""Multi-rate steps (engine/multirate.py): the whole structure at once, the top in substeps.

* The interface node's motion over a step is the cubic Hermite interpolant of its end
  displacements and velocities (exact for a cubic), the acceleration linear.
* The fine regions are the top and the bottom quarter of the water depth, both pipes, as rows
  and columns of the whole structure; the riser alone has none.
* In the surging sea where the drillstring rattles (paper 2000 m, 1.5 m / 9 s surge, 1.2 m/s
  along it), the multi-rate steps give the whole structure's answer: flex-joint angles within
  0.005 deg at every step, the largest step-averaged contact force and its mean within 1 %.
* With 2 m/s, whose contact in the stack's bores opens and closes, the steps take both
  regions and give the whole structure's answer as closely.
* In a 3 m surge at 8 s, whose rattle reaches below the top region's interface, the steps
  take the deep top region and give the whole structure's answer as closely.
* No multi-rate step within 2 s of a start, a resync, or a contact unit of the slow middle
  opening or closing (the bit-driven 1000 m case, where that contact is intermittent); a
  change below the riser's foot or just below the top region's interface chooses the
  bottom or the deep top region instead.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from drillriser_ros.engine import Twin
from drillriser_ros.engine.bundles import Interface
from drillriser_ros.engine.multirate import DEEP_FRACTION, FINE_FRACTION, RETRY_AFTER
from drillriser_ros.engine.stepper import fill_interface
from drillriser_ros.io.case_file import load_case

CASE = "config/cases/paper_2000m.yaml"
START, DRIFT, SURGE, PERIOD = (10.0, 2.0), 0.05, 1.5, 9.0
CURRENT, WAVE = (1.2, 0.0), (3.0, 9.0, 0.0)


def test_interface_motion_is_the_cubic_hermite_interpolant() -> None:
    rng = np.random.default_rng(3)
    c = rng.normal(size=(4, 5))  # u(t) = c0 + c1 t + c2 t^2 + c3 t^3 per dof
    t0, dt = 2.0, 0.1

    def u(t: float) -> np.ndarray:
        return c[0] + c[1] * t + c[2] * t**2 + c[3] * t**3

    def v(t: float) -> np.ndarray:
        return c[1] + 2 * c[2] * t + 3 * c[3] * t**2

    a0, a1 = rng.normal(size=5), rng.normal(size=5)
    idx = np.array([4, 0, 2, 6, 1], dtype=np.int64)
    iface = Interface(idx, u(t0), v(t0), a0, u(t0 + dt), v(t0 + dt), a1, t0, dt)
    out = np.full((3, 8), 7.0)
    for s in (0.0, 0.25, 0.5, 1.0):
        t = t0 + s * dt
        fill_interface(out, iface, t)
        np.testing.assert_allclose(out[0, idx], u(t), rtol=0, atol=1e-12)
        np.testing.assert_allclose(out[1, idx], v(t), rtol=0, atol=1e-10)
        np.testing.assert_allclose(out[2, idx], (1 - s) * a0 + s * a1, rtol=0, atol=1e-14)
    assert np.all(out[:, [3, 5, 7]] == 7.0)  # the other prescribed dofs untouched


def test_fine_regions_are_the_two_ends_as_rows_and_columns_of_the_whole() -> None:
    twin = Twin(load_case(CASE))
    dyn = twin._dynamics
    mr, s = dyn._fine, twin.structure
    assert mr is not None and mr.both is not None
    top, bottom = mr.top, mr.both.regions[1]
    assert mr.both.regions[0] is top and mr.top_only.regions == [top]
    depth = twin.case.water_depth
    z_top, z_foot = s.z[s.riser_last % s.nodes], s.z[s.riser_first % s.nodes]
    assert (top.lo, top.hi, top.edge) == (top.lo, s.nodes - 1, top.lo)
    assert s.z[top.lo] >= z_top - FINE_FRACTION * depth > s.z[top.lo - 1]
    assert (bottom.lo, bottom.edge) == (0, bottom.hi)
    assert s.z[bottom.hi] >= z_foot + FINE_FRACTION * depth > s.z[bottom.hi - 1]
    foot = s.riser_first % s.nodes
    assert mr.slow == slice(foot, top.lo + 1) and mr.bottom == slice(0, foot)
    assert mr.both.checked == slice(bottom.hi, top.lo + 1)
    assert mr.deep is not None
    (deep,) = mr.deep.regions
    assert (deep.hi, deep.edge) == (s.nodes - 1, deep.lo)
    assert s.z[deep.lo] >= z_top - DEEP_FRACTION * depth > s.z[deep.lo - 1]
    assert mr.band == slice(deep.lo + 1, top.lo + 1)
    assert mr.deep.checked == slice(0, deep.lo + 1)
    assert deep.lo - bottom.hi >= 8  # the middle between the deep and the bottom region
    assert [id(r) for r in mr.regions] == [id(top), id(bottom), id(deep)]
    dpn = s.dofs_per_node
    for r in (top, bottom, deep):
        d = r.dofs
        assert d == slice(r.lo * dpn, (r.hi + 1) * dpn)
        assert (r.structure.stiffness != s.stiffness[d, d]).nnz == 0
        assert (r.structure.mass != s.mass[d, d]).nnz == 0
        inside = s.prescribed[(s.prescribed >= d.start) & (s.prescribed < d.stop)] - d.start
        edge = (r.edge - r.lo) * dpn
        assert set(r.structure.prescribed) == set(range(edge, edge + dpn)) | set(inside)
    # the vessel moves the same dofs in the top region as in the whole structure, the bit
    # the same in the bottom one
    vessel, bit = dyn.inputs.support_index
    assert np.array_equal(top.structure.prescribed[top.vessel_idx] + top.dofs.start,
                          s.prescribed[vessel])
    assert bit is not None and bit.size
    assert np.array_equal(bottom.structure.prescribed[bottom.bit_idx],
                          s.prescribed[np.asarray(bit).reshape(-1, 2)])
    assert top.bit_idx.size == 0 and bottom.vessel_idx.size == 0
    riser_alone = Twin(load_case(CASE, {"drillstring.enabled": False}))
    assert riser_alone._dynamics._fine is None


def _surging(multirate: bool, duration: float, current: tuple[float, float] = CURRENT,
             surge: tuple[float, float] = (SURGE, PERIOD)
             ) -> tuple[np.ndarray, np.ndarray, list]:
    """(flex-joint angles [deg], step-averaged contact forces [N], per step (time since the
    resync [s], multi-rate, the regions taken: top, both or deep)); ``surge`` (amplitude [m],
    period [s]) with 3 m waves at its period."""
    twin = Twin(load_case(CASE))
    twin.multirate = multirate
    mr = twin._dynamics._fine
    amplitude, period = surge
    twin.set_inputs(vessel_offset=START, current_velocity=current,
                    wave=(WAVE[0], period, WAVE[2]))
    twin.resync()
    t0 = twin.time
    angles, forces, used = [], [], []
    for _ in range(int(round(duration / 0.1))):
        tau = twin.time - t0
        twin.set_inputs(vessel_offset=(START[0] + DRIFT * tau +
                                       amplitude * math.sin(2 * math.pi * tau / period),
                                       START[1]))
        twin.step()
        snap = twin.snapshot()
        angles.append((math.degrees(snap.upper_joint_angle),
                       math.degrees(snap.lower_joint_angle)))
        forces.append(twin.step_contact_force.copy())
        kind = "" if not twin.last_multirate else {
            id(mr.top_only): "top", id(mr.both): "both", id(mr.deep): "deep"}[id(mr.last_mode)]
        used.append((twin.time - t0, twin.last_multirate, kind))
    return np.array(angles), np.array(forces), used


@pytest.mark.verification
def test_interface_history_rows_are_their_definition_to_the_bit() -> None:
    """The interface node's rows of the joined history vector, a0 M v + K (u + a1 v) - f, from
    the compiled kernel equal the scipy products of the same rows exactly (the joined state
    is bit for bit what it was with them)."""
    mr = Twin(load_case(CASE))._dynamics._fine
    rng = np.random.default_rng(11)
    for region in mr.regions:
        n = region.k_rows.shape[1]
        u, v, f = (rng.normal(scale=s, size=n) for s in (1.0, 0.3, 1e5))
        g = rng.normal(size=n)
        g_ref = g.copy()
        ii = region.interface_dofs
        a0, a1 = region.integrator.a0, region.integrator.a1
        g_ref[ii] = a0 * (region.m_rows @ v) + region.k_rows @ (u + a1 * v) - f[ii]
        region.interface_history(g, u, v, f)
        assert np.array_equal(g, g_ref)


def test_multirate_steps_give_the_whole_structures_answer_in_a_surging_sea() -> None:
    whole_angles, whole_forces, whole_used = _surging(False, 30.0)
    angles, forces, used = _surging(True, 30.0)
    assert not any(u for _, u, _ in whole_used)
    assert not any(u for tau, u, _ in used if tau <= RETRY_AFTER + 1e-9)  # none after a resync
    assert sum(u for _, u, _ in used) >= 0.8 * len(used)
    assert np.abs(angles - whole_angles).max() <= 0.005
    assert forces.max() == pytest.approx(whole_forces.max(), rel=0.01)
    assert forces.mean() == pytest.approx(whole_forces.mean(), rel=0.01)


@pytest.mark.verification
def test_the_bottom_region_takes_the_rattle_in_the_stack_bores() -> None:
    """2 m/s along the surge presses the drillstring into the stack's and the well's bores,
    where its contact opens and closes from about 19 s after the resync on (below the riser's
    foot): the steps then take both regions (measured: 114 of the 300 steps, 273 multi-rate
    in all) and give the whole structure's answer."""
    whole_angles, whole_forces, _ = _surging(False, 30.0, (2.0, 0.0))
    angles, forces, used = _surging(True, 30.0, (2.0, 0.0))
    assert sum(1 for _, _, k in used if k == "both") >= 0.3 * len(used)
    assert np.abs(angles - whole_angles).max() <= 0.005
    assert forces.max() == pytest.approx(whole_forces.max(), rel=0.01)
    assert forces.mean() == pytest.approx(whole_forces.mean(), rel=0.01)


@pytest.mark.verification
def test_the_deep_top_region_takes_the_rattle_below_the_top_interface() -> None:
    """A 3 m surge at 8 s (1.2 m/s along it) makes the contact open and close 500-750 m
    below the riser's top as well, below the top region's interface, from about 26 s after
    the resync on: the steps then take the deep top region (measured: 201 of the 600 steps,
    579 multi-rate in all; the angles within 0.0016 deg of the whole structure's, the
    contact peak within 0.001 % and the mean within 0.015 %)."""
    whole_angles, whole_forces, _ = _surging(False, 60.0, surge=(3.0, 8.0))
    angles, forces, used = _surging(True, 60.0, surge=(3.0, 8.0))
    assert sum(1 for _, _, k in used if k == "deep") >= 0.25 * len(used)
    assert sum(1 for _, u, _ in used if u) >= 0.8 * len(used)
    assert np.abs(angles - whole_angles).max() <= 0.005
    assert forces.max() == pytest.approx(whole_forces.max(), rel=0.01)
    assert forces.mean() == pytest.approx(whole_forces.mean(), rel=0.01)


def test_contact_changes_choose_the_regions_by_where_they_are() -> None:
    """A contact change below the riser's foot has the next 2 s take the bottom region, one
    between the deep and the top region's interfaces the deep top region; neither counts as
    a change of the slow middle. Two changes in the slow middle less than 2 s apart hold the
    steps whole for 2 s."""
    mr = Twin(load_case(CASE))._dynamics._fine
    assert mr.deep is not None and mr.both is not None
    mr.reset(0.0)
    units = mr.slow.stop
    closed = np.zeros(units, dtype=bool)
    mr.watch(closed, 10.0)  # the first look: nothing to compare with
    assert mr.mode(10.0) is mr.top_only

    def change(levels: slice, t: float) -> None:
        closed[levels.start] = not closed[levels.start]
        mr.watch(closed, t)

    change(mr.band, 10.1)
    assert mr.deep_until == pytest.approx(10.1 + RETRY_AFTER)
    assert mr.mode(11.0) is mr.deep and mr.mode(12.2) is mr.top_only
    change(mr.bottom, 10.2)
    assert mr.bottom_until == pytest.approx(10.2 + RETRY_AFTER)
    assert mr.mode(11.0) is mr.both  # the bores first
    assert mr.refused["contact changed in the middle"] == 0
    assert mr.retry_at == pytest.approx(RETRY_AFTER)  # from the reset
    middle = slice(mr.band.start - 1, mr.band.start)  # the deep region's interface level
    change(middle, 20.0)  # isolated: no hold
    assert mr.retry_at == pytest.approx(RETRY_AFTER)
    change(middle, 21.0)  # 1 s after the last: intermittent
    assert mr.retry_at == pytest.approx(21.0 + RETRY_AFTER)
    assert mr.refused["contact changed in the middle"] == 2


def test_no_multirate_step_while_contact_below_the_interface_is_intermittent() -> None:
    """The bit-driven 1000 m case (paper ends, 10 m mesh; test_adaptive_substeps.py): two
    contact changes below the interface less than 2 s apart hold the steps whole for 2 s
    after the second (an isolated change does not)."""
    case = load_case("config/cases/paper_1000m.yaml",
                     {"drillstring.end_condition": "paper", "mesh.joint_element_fraction": 1.0,
                      "time.step": 0.1})
    twin = Twin(case)
    mr = twin._dynamics._fine
    assert mr.both is None  # the paper's ends: no drillstring below the riser's foot
    k0 = mr.top.lo
    changes = [0.0]  # the start counts as a change
    taken = []
    last = None
    for _ in range(300):
        twin.step()
        closed = twin.last_forces.contact.active[:k0 + 1].copy()
        if twin.last_multirate:
            taken.append(twin.time - 0.1)
        if last is not None and not np.array_equal(closed, last):
            changes.append(twin.time)
        last = closed
    assert len(changes) > 10  # the bit does open and close units there
    blocked = [(c2, c2 + RETRY_AFTER) for c1, c2 in zip(changes, changes[1:], strict=False)
               if c2 - c1 < RETRY_AFTER]
    for start in taken:
        assert not any(b0 <= start + 1e-9 < b1 - 1e-9 for b0, b1 in blocked), start
    assert len(taken) < 0.2 * 300
