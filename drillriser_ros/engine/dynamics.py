"""The twin's state and its stepping: structure, integrator, adaptive substeps.

:class:`Dynamics` owns the discretised structure of the present operating point, the
integrator and the dynamic state (displacements, velocities, accelerations, the wave phase,
the ramp clock and the applied offset), and advances it under the motion and flow
:class:`.inputs.TwinInputs` prescribes: static starts, resynchronisation, and steps taken as
adaptive substeps (docs/model.md, "Adaptive substeps"), in one compiled call while the fast
Newton converges (:func:`.stepper.substep_loop`). No ROS, file or plotting imports.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..case.schema import Case
from .assembly import Structure, assemble
from .bundles import CompiledCall, Interface, LoopState, LoopWork, StepControl
from .contact import ContactResult
from .forces import ForceModel, Forces, evaluate, force_model
from .inputs import TwinInputs
from .integrator import (
    HHTIntegrator,
    State,
    StepFailed,
    StepInfo,
    max_abs_difference,
    rayleigh_coefficients,
)
from .multirate import RETRY_AFTER, RETRY_FIRST, Mode, MultiRate, multirate_regions
from .stepper import NEWTON_FAILED, loop_arrays, substep_loop

#: How many times a failing substep is retried with its size halved, beyond the finest
#: substep the error control may choose (``time.max_substeps``).
MAX_STEP_HALVINGS = 4
#: Steps that start directly with robust Newton after one that needed it. 0: only the
#: substep whose fast Newton failed is taken again robustly; the next goes back to the
#: compiled loop. Fifty (the former value) kept a surging sea in the Python loop with a full
#: factorisation every iteration for most of its steps: 1.5 m / 9 s with 1.2 m/s along it,
#: 602 of 900 steps, 12.7 LU per step, 15x real time against 27x with 0 (docs/model.md,
#: Design notes).
ROBUST_STICKY_STEPS = 0
#: Model time [s] of consecutive substeps with a local error below :data:`CALM_FRACTION` of
#: the tolerance before the substeps are made twice as long again. Two seconds (20 steps)
#: as the step-level rule before; coarsening after four calm substeps was measured to be
#: 1.2 times as fast in the rattling cells and wrong where the rattle is intermittent (the
#: 1000 m bit-driven case of test_adaptive_substeps.py: lower-joint range 0.0139 deg
#: against 0.0096 deg converged).
CALM_TIME = 2.0
#: See :data:`CALM_TIME`.
CALM_FRACTION = 0.125


#: No interface dofs (:class:`.bundles.Interface`): the whole structure's substeps.
NO_INTERFACE = Interface(np.zeros(0, dtype=np.int64), *(np.zeros(0) for _ in range(6)), 0.0,
                         1.0)


@dataclass(frozen=True)
class TwinState:
    """Everything needed to resume the twin exactly (see :meth:`Dynamics.save_state`)."""

    integrator: State
    #: Wave phase omega t accumulated over input changes [rad].
    phase: float
    #: Applied vessel offset and its rate (east, north) [m], [m/s].
    offset: NDArray
    offset_rate: NDArray
    #: Time since the start of the run, for the wave ramp [s].
    elapsed: float


@dataclass(frozen=True)
class OperatingPoint:
    """Top tensions and weight on bit the structure is built for (see
    :meth:`.twin.Twin.set_operating`): ratios of the submerged weight [-] or newtons [N];
    None: the case's."""

    riser_ratio: float | None = None
    drillstring_ratio: float | None = None
    weight_on_bit: float | None = None
    riser_tension: float | None = None
    drillstring_tension: float | None = None


class Dynamics:
    """The structure of one operating point and its state, stepped under ``inputs``."""

    def __init__(self, case: Case, inputs: TwinInputs, operating: OperatingPoint) -> None:
        self.case = case
        self.inputs = inputs
        self._robust_left = 0
        self._substeps = 1
        #: Take the substeps of a step in one compiled call while their fast Newton
        #: converges (:func:`stepper.substep_loop`; the same numbers as the Python loop,
        #: which takes over at the first substep that needs robust Newton). False: always
        #: the Python loop (for tests that look at each substep).
        self.compiled_substeps = True
        self._loop_work: LoopWork | None = None
        self._calm = 0.0
        self._substep_error = 0.0
        #: Newton iterations of the last step, over its substeps (undone ones included).
        self.last_iterations = 0
        self._impulse: NDArray | float = 0.0
        #: Contact force per unit averaged over the last step, impulse / step [N].
        self.step_contact_force: NDArray | None = None
        #: Local error estimate of the last step [m] and the substeps it took.
        self.last_error = 0.0
        self.last_substeps = 1
        #: Take multi-rate steps where the substeps are needed only at the top
        #: (engine/multirate.py; with the compiled substeps only). False: the whole
        #: structure's substeps always.
        self.multirate = True
        #: Whether the last step was a multi-rate one.
        self.last_multirate = False
        self.build(operating)

    # ------------------------------------------------------------------ set-up
    def build(self, operating: OperatingPoint) -> None:
        """(Re)build the structure, loads and integrator for ``operating`` (the state is
        left as it is; see :meth:`rebuild`)."""
        c = self.case
        self._loop_work = None  # sized by the structure (Dynamics._compiled_substeps)
        self._substep_loop = CompiledCall(substep_loop)  # the argument types of this structure
        self.structure: Structure = assemble(c, operating.riser_ratio,
                                             operating.drillstring_ratio,
                                             operating.weight_on_bit, operating.riser_tension,
                                             operating.drillstring_tension)
        s = self.structure
        #: free translational dofs, where the local error estimate is measured
        tr = s.translational().ravel()
        self._error_dofs = tr[s.free[tr]]
        self.inputs.attach(s)
        self.forces_model: ForceModel = force_model(c, s)
        self.integrator = HHTIntegrator(
            s, self.forces_model,
            rayleigh_coefficients(c.damping.ratio, c.damping.frequency_low,
                                  c.damping.frequency_high),
            alpha=c.time.hht_alpha, tolerance=c.time.tolerance,
            max_iterations=c.time.max_iterations,
            displacement_tolerance=c.time.newton_error_fraction * c.time.error_tolerance)
        self._fine: MultiRate | None = multirate_regions(
            s, self.forces_model, self.integrator, self.inputs.support_index[0],
            self.inputs.support_index[1], c.water_depth)
        #: each integrator's reset of the carried Newton contraction, once per step
        self._forget_contractions = [g.forget_contraction for g in self.integrators()]

    def prepare_steps(self, dt: float | None = None) -> None:
        """Make the compiled loop's factor slots for steps of ``dt`` [s] (default
        ``case.time.step``) now, for the whole structure and the fine regions, instead of in
        the first step (10-30 ms of allocation and constant band matrices): for a live
        engine, whose first step should cost what every step costs. A static or modal use
        never needs them."""
        dt = self.case.time.step if dt is None else float(dt)
        levels = self._finest().bit_length()
        for integrator in [self.integrator] + ([r.integrator for r in self._fine.regions]
                                               if self._fine is not None else []):
            integrator.substep_slots(dt, levels)

    def _finest(self) -> int:
        """The finest substep count of a step: ``time.max_substeps`` rounded down to a power
        of two."""
        return 1 << (max(1, self.case.time.max_substeps).bit_length() - 1)

    def rebuild(self, case: Case, operating: OperatingPoint) -> None:
        """A new case or operating point with the state kept: the stiffness changes, so the
        history vector is recomputed for the present state."""
        self.case = case
        old = self.state
        self.build(operating)
        fv, fa = self.inputs.flow_fn(old.t, self._phase, self._elapsed)(old.t)
        f = evaluate(self.forces_model, old.u, old.v, fv, fa, self.structure.ndof)
        self.state = State(old.t, old.u, old.v, old.a,
                           self.integrator.history(old.u, old.v, f.vector))

    def reset(self, start_static: bool = True) -> None:
        """Restart at t = 0: from the static equilibrium, or straight and at rest (Eq. 10)."""
        s = self.structure
        offset = self.inputs.hold(0.0)
        self._offset = offset
        self._offset_rate = np.zeros(2)
        self._phase = 0.0
        self._elapsed = 0.0
        u = np.zeros(s.ndof)
        presc = self.inputs.prescribed_at_rest(offset)
        if start_static:
            u, _, _ = self.integrator.static(u, presc, self.inputs.sea.current)
        else:
            u[s.prescribed] = presc
        flow = self.inputs.flow_fn(0.0, 0.0, 0.0)
        self.state = self.integrator.initial_state(0.0, u, flow)
        self.last_forces: Forces | None = evaluate(self.forces_model, self.state.u,
                                                   self.state.v, *flow(0.0), s.ndof)
        self.last_info: StepInfo | None = None
        self.step_contact_force = None
        self._reset_fine()

    def resync(self) -> int:
        """Jump to the static equilibrium at the present inputs, keeping the model clock (see
        :meth:`.twin.Twin.resync`). Returns the static solve's Newton iterations.

        Raises
        ------
        StepFailed
            If no static equilibrium is found (the state is then left as it was).
        """
        s = self.structure
        t = self.state.t
        offset = self.inputs.offset_target.copy()
        presc = self.inputs.prescribed_at_rest(offset)
        current = self.inputs.sea.current
        guess = self.state.u if np.all(np.isfinite(self.state.u)) else np.zeros(s.ndof)
        try:
            u, _, its = self.integrator.static(guess, presc, current)
        except StepFailed:
            u, _, its = self.integrator.static(np.zeros(s.ndof), presc, current)
        self._offset = self.inputs.hold(t)
        self._offset_rate = np.zeros(2)
        self._elapsed = 0.0
        flow = self.inputs.flow_fn(t, self._phase, 0.0)
        self.state = self.integrator.initial_state(t, u, flow)
        self.last_forces = evaluate(self.forces_model, self.state.u, self.state.v, *flow(t),
                                    s.ndof)
        self.last_info = None
        self.step_contact_force = None
        self._substeps = 1
        self._calm = 0.0
        self._robust_left = 0
        self._reset_fine()
        return its

    def _reset_fine(self) -> None:
        if self._fine is not None:
            self._fine.reset(self.state.t)

    # ------------------------------------------------------------------ state
    def integrators(self) -> list[HHTIntegrator]:
        """Every integrator stepping this structure: the whole structure's, and with a fine
        regions (engine/multirate.py) theirs and the coarse step's."""
        out = [self.integrator]
        if self._fine is not None:
            fine = self._fine
            out += [r.integrator for r in fine.regions]
            out += [m.coarse for m in fine.modes]
        return out

    @property
    def applied_offset(self) -> NDArray:
        """Offset of the riser top the model applies now (east, north) [m] (a copy)."""
        return self._offset.copy()

    @property
    def applied_offset_velocity(self) -> NDArray:
        """Velocity of the applied riser-top offset (east, north) [m/s] (a copy)."""
        return self._offset_rate.copy()

    def save_state(self) -> TwinState:
        """A copy of the full dynamic state."""
        return TwinState(self.state.copy(), self._phase, self._offset.copy(),
                         self._offset_rate.copy(), self._elapsed)

    def restore_state(self, saved: TwinState) -> None:
        """Return to a state from :meth:`save_state` (same structure assumed)."""
        self.state = saved.integrator.copy()
        self._phase = saved.phase
        self._offset = saved.offset.copy()
        self._offset_rate = saved.offset_rate.copy()
        self._elapsed = saved.elapsed

    # ------------------------------------------------------------------ stepping
    def _advance(self, dt: float, robust: bool = False) -> StepInfo:
        st = self.state
        top = self.inputs.follow(self._offset, self._offset_rate, st.t, dt)
        offset, yd = top[0].copy(), top[1].copy()
        phase1 = self._phase + self.inputs.sea.omega * dt
        presc = self.inputs.prescribed(st.t + dt, top, phase1, self._elapsed + dt)
        new, info = self.integrator.step(st, dt, presc,
                                         self.inputs.flow_fn(st.t, self._phase, self._elapsed),
                                         robust=robust)
        if not math.isfinite(float(np.add.reduce(new.u))):  # one pass: any NaN/inf shows
            raise StepFailed(f"non-finite displacement at t = {new.t:.3f} s")
        # Zienkiewicz-Xie local error estimate of Newmark: |beta - 1/6| dt^2 |a1 - a0| [m]
        self._substep_error = abs(self.integrator.beta - 1.0 / 6.0) * dt * dt * \
            max_abs_difference(new.a, st.a, self._error_dofs)
        self.state = new
        self._offset, self._offset_rate = offset, yd
        self._phase = phase1
        self._elapsed += dt
        if info.forces.contact is not None and self.last_forces is not None and \
                self.last_forces.contact is not None:
            # impulse of the contact units over the substep (trapezoidal, as Newmark's
            # average acceleration transmits it) [N s]
            self._impulse = self._impulse + (0.5 * dt) * (self.last_forces.contact.normal +
                                                          info.forces.contact.normal)
        self.last_forces = info.forces
        self.last_info = info
        return info

    def _rollback(self, mark: tuple) -> None:
        """Undo the substeps taken since ``mark`` (see :meth:`_mark`); the state arrays are
        never modified in place, so references suffice."""
        (self.state, self._phase, self._offset, self._offset_rate, self._elapsed,
         self.last_forces, self.last_info, self._impulse) = mark

    def _mark(self) -> tuple:
        return (self.state, self._phase, self._offset, self._offset_rate, self._elapsed,
                self.last_forces, self.last_info, self._impulse)

    def _substep(self, h: float, robust_first: bool, mark: tuple) -> StepInfo | None:
        """One substep of h [s] from the state ``mark`` (:meth:`_mark`, taken now): fast
        Newton (unless ``robust_first``), then robust Newton; None (rolled back to ``mark``)
        if both fail."""
        for robust in ((True,) if robust_first else (False, True)):
            try:
                info = self._advance(h, robust)
                if robust and self._robust_left == 0:
                    self._robust_left = ROBUST_STICKY_STEPS
                return info
            except (StepFailed, np.linalg.LinAlgError, FloatingPointError, ValueError):
                self._rollback(mark)
        return None

    def step(self, dt: float | None = None) -> StepInfo:
        """Advance one step of ``dt`` [s] (default ``case.time.step``); see
        :meth:`.twin.Twin.step`."""
        dt = self.case.time.step if dt is None else float(dt)
        if not (dt > 0 and math.isfinite(dt)):
            raise ValueError(f"time step must be a positive number of seconds, got {dt!r}")
        # the contraction of a substep before carries within a step only
        # (NewtonOptions.carry): a step's result depends on its start, not on the substeps
        # of the steps before, so a replay that takes a sample a step apart from the live
        # engine comes back to the same numbers
        for forget in self._forget_contractions:
            forget()
        tol = self.case.time.error_tolerance
        finest = self._finest()
        units = finest << MAX_STEP_HALVINGS  # positions within the step, in dt / units
        fine = self._fine
        # substeps wanted: by a region (its count after a multi-rate step), or by the whole
        # structure after a step of its own; a multi-rate step whose regions took one
        # substep each is followed by a whole step, which is cheaper where one substep does
        wanted = fine is not None and (fine.n > 1 if self.last_multirate else
                                       max(self._substeps, fine.n) > 1)
        self.last_multirate = False
        if wanted and self.multirate and self.compiled_substeps and tol > 0 and \
                finest > 1 and self._robust_left == 0 and self.state.t >= fine.retry_at:
            info = self._multirate_step(fine, fine.mode(self.state.t), dt, finest, units, tol)
            if info is not None:
                fine.backoff = RETRY_FIRST
                return info
            # refused: the whole structure's substeps, and a try again after a wait that
            # doubles while the tries keep failing
            fine.retry_at = self.state.t + fine.backoff
            fine.backoff = min(2.0 * fine.backoff, RETRY_AFTER)
            for region in fine.regions:
                region.n, region.calm = 1, 0.0
        start = self._mark()
        n = min(self._substeps, finest)
        robust_first = self._robust_left > 0
        if robust_first:
            self._robust_left -= 1
        self._impulse = 0.0
        pos = count = iterations = 0
        worst = 0.0
        info = None
        resume_robust = False
        if self.compiled_substeps and not robust_first:
            pos, n, count, iterations, worst, info, resume_robust = \
                self._compiled_substeps(dt, n, finest, units, tol)
        while pos < units:
            span = units // n
            mark = self._mark()
            sub = self._substep(dt / n, robust_first or resume_robust, mark)
            resume_robust = False
            if sub is None:  # failed even with robust Newton: halve the substep
                if n >= units:
                    self._rollback(start)
                    raise StepFailed(f"step of {dt} s failed even in {units} substeps at "
                                     f"t = {self.state.t:.3f} s")
                n *= 2
                self._calm = 0.0
                continue
            err = self._substep_error
            iterations += sub.iterations
            if tol > 0 and err > tol and n < finest:
                self._rollback(mark)
                n *= 2
                self._calm = 0.0
                continue
            info = sub
            pos += span
            count += 1
            worst = max(worst, err)
            if tol > 0 and n > 1 and err < CALM_FRACTION * tol:
                self._calm += dt / n
                if self._calm >= CALM_TIME and pos % (2 * span) == 0:
                    n //= 2
                    self._calm = 0.0
            else:
                self._calm = 0.0
        assert info is not None
        self._substeps = min(n, finest)
        self.last_substeps = count
        self.last_iterations = iterations
        self.last_error = worst
        self.step_contact_force = self._impulse / dt if np.ndim(self._impulse) else None
        if fine is not None:
            self._watch_slow_contact(fine)
        return info

    def _watch_slow_contact(self, fine: MultiRate) -> None:
        """After a step: the contact changes that decide the next multi-rate steps
        (:meth:`.multirate.MultiRate.watch`)."""
        c = self.last_forces.contact if self.last_forces is not None else None
        if c is not None:
            fine.watch(c.active, self.state.t, fine.last_mode if self.last_multirate else None)

    def _start_loop(self, buffers: tuple, dofs: slice, calm: float, goal: NDArray) -> None:
        """Set a compiled substep loop's buffers (:func:`stepper.loop_arrays`) to the state
        now on ``dofs`` (the whole structure's, or a fine region's), the follower's clock,
        ``calm`` [s] and the offset target ``goal``."""
        sb, clock, target, ires, _ = buffers
        st = self.state
        sb[0, 0], sb[0, 1], sb[0, 2], sb[0, 3] = st.u[dofs], st.v[dofs], st.a[dofs], \
            st.g[dofs]
        clock[:] = (st.t, self._phase, self._elapsed, self._offset[0], self._offset[1],
                    self._offset_rate[0], self._offset_rate[1], calm)
        target[:] = goal
        ires[6] = 0

    def _compiled_substeps(self, dt: float, n: int, finest: int, units: int,
                           tol: float) -> tuple[int, int, int, int, float, StepInfo | None,
                                                bool]:
        """The substeps of a step from its start in :func:`stepper.substep_loop`, until the
        step is done or a fast Newton fails; the state is left at the last accepted
        substep. Returns (position, n, accepted substeps, iterations, largest error [m], the
        last accepted substep's info or None, whether a fast Newton failed)."""
        s = self.structure
        levels = finest.bit_length()
        slots = self.integrator.substep_slots(dt, levels)
        lw = self._loop_work
        n_units = self.forces_model.translational.shape[0]
        if lw is None:
            lw, self._loop_buffers = loop_arrays(s.ndof, s.prescribed.size, n_units)
            self._loop_work = lw
        sb, clock, target, ires, fres = self._loop_buffers
        self._start_loop(self._loop_buffers, slice(None), self._calm, self.inputs.target.kernel())
        contact = self.last_forces is not None and self.last_forces.contact is not None
        impulse = np.zeros(n_units)
        prev_normal = self.last_forces.contact.normal.copy() if contact else np.zeros(n_units)
        self._substep_loop(
            *self.integrator.substep_arguments(slots), self.inputs.sea_bundle(),
            self.inputs.excitation(), self.inputs.limits(),
            StepControl(float(dt), int(n), int(finest), int(units), float(tol), CALM_TIME,
                        CALM_FRACTION, self._error_dofs, bool(contact)),
            LoopState(sb, clock, target, impulse, prev_normal, ires, fres), lw, NO_INTERFACE)
        pos, n, count, iterations, status, last_its, cur = ires.tolist()
        info = None
        if count:
            k = cur
            self.state = State(float(clock[0]), sb[k, 0].copy(), sb[k, 1].copy(),
                               sb[k, 2].copy(), sb[k, 3].copy())
            self._phase, self._elapsed = float(clock[1]), float(clock[2])
            self._offset = clock[3:5].copy()
            self._offset_rate = clock[5:7].copy()
            model = self.forces_model
            res = None
            if model.contact is not None:
                res = ContactResult(lw.acc_cf.copy(), lw.acc_cn.copy(), lw.acc_ca.copy(), None,
                                    None)
            forces = Forces(lw.acc_f.copy(), None, None, res,
                            lw.acc_load / model.tributary[:, None])
            info = StepInfo(True, last_its, float(fres[1]), forces)
            self.last_forces = forces
            self.last_info = info
            if contact:
                self._impulse = impulse
        self._calm = float(clock[7])
        return pos, n, count, iterations, float(fres[0]), info, status == NEWTON_FAILED

    def _multirate_step(self, fine: MultiRate, mode: Mode, dt: float, finest: int,
                        units: int, tol: float) -> StepInfo | None:
        """One multi-rate step (engine/multirate.py) with the regions of ``mode``: the coarse
        step of the whole structure, checked outside the regions, then each region's
        substeps in one compiled call, joined. None (nothing changed) when the coarse step
        fails, its error where it is checked exceeds ``tol`` or a contact unit there opens or
        closes, or a fast Newton of a region fails: the caller takes the step with the whole
        structure's substeps. Where the top region alone is refused for what happens below
        the bottom region's interface only, the step is taken again with both regions."""
        st = self.state
        t0 = st.t
        inputs = self.inputs
        top = inputs.follow(self._offset, self._offset_rate, t0, dt)
        phase1 = self._phase + inputs.sea.omega * dt
        presc = inputs.prescribed(t0 + dt, top, phase1, self._elapsed + dt)
        flow = inputs.flow_fn(t0, self._phase, self._elapsed)
        coarse = None
        iterations = 0
        for robust in (False, True):
            try:
                coarse, cinfo = mode.coarse.step(st, dt, presc, flow, robust=robust)
                iterations += cinfo.iterations
                break
            except (StepFailed, np.linalg.LinAlgError, FloatingPointError, ValueError):
                coarse = None
        if coarse is None or not math.isfinite(float(np.add.reduce(coarse.u))):
            return fine.refuse("coarse Newton")
        beta = abs(self.integrator.beta - 1.0 / 6.0)
        last = self.last_forces.contact if self.last_forces is not None else None
        now = cinfo.forces.contact

        def error(dofs: NDArray) -> float:
            """The coarse step's local error estimate over ``dofs`` [m]."""
            return beta * dt * dt * max_abs_difference(coarse.a, st.a, dofs)

        flips = last.active != now.active if last is not None and now is not None else None

        def changed_on(levels: slice) -> bool:
            """Whether a contact unit of ``levels`` opened or closed in the coarse step."""
            return flips is not None and bool(flips[levels].any())

        slow_error = error(mode.error_dofs)
        # no contact unit where the coarse step is checked may open or close within it: the
        # error estimate does not see an impact a whole step hides (docs/model.md)
        checked = mode.checked
        changed = changed_on(checked)
        if changed or not slow_error <= tol:
            both, deep = fine.both, fine.deep
            # refused for what happens below the riser's foot alone? then both regions take
            # this step
            if mode is fine.top_only and both is not None and \
                    (slow_error <= tol or error(both.error_dofs) <= tol) and \
                    not (changed and changed_on(fine.slow)):
                fine.bottom_until = t0 + RETRY_AFTER
                return self._multirate_step(fine, both, dt, finest, units, tol)
            # for what happens just below the top region's interface alone? then the deep
            # top region takes it
            if mode is fine.top_only and deep is not None and \
                    error(deep.error_dofs) <= tol and not changed_on(deep.checked):
                fine.deep_until = t0 + RETRY_AFTER
                return self._multirate_step(fine, deep, dt, finest, units, tol)
            return fine.refuse("contact change in the middle" if changed else
                               "error in the middle")
        # each fine region's substeps, its interface node following the coarse step
        levels = finest.bit_length()
        n_nodes = self.structure.nodes
        # (read only: the regions' loops get copies of their levels)
        prev_all = last.normal if last is not None else np.zeros(n_nodes)
        impulse = np.zeros(n_nodes)
        sea, motion, limits = inputs.sea_bundle(), inputs.excitation(), inputs.limits()
        goal = inputs.target.kernel()
        lead = fine.last[0] if fine.last else None
        if lead is not None and lead is not mode.regions[0]:
            # the top region changed (top and deep): the new one starts at the old one's
            # substeps
            mode.regions[0].n, mode.regions[0].calm = lead.n, 0.0
        done = []  # (region, its last substep's row in its buffers)
        substeps = region_its = 0
        for region in mode.regions:
            lv = slice(region.lo, region.hi + 1)
            slots = region.integrator.substep_slots(dt, levels)
            sb, clock, target, ires, fres = region.buffers
            self._start_loop(region.buffers, region.dofs, region.calm, goal)
            impulse_region = np.zeros(region.hi + 1 - region.lo)
            region.loop(
                *region.integrator.substep_arguments(slots), region.sea(sea),
                region.excitation(motion), limits,
                StepControl(float(dt), int(max(region.n, 1)), int(finest), int(units),
                            float(tol), CALM_TIME, CALM_FRACTION, region.error_dofs, True),
                LoopState(sb, clock, target, impulse_region, prev_all[lv].copy(), ires, fres),
                region.work, region.interface(st.u, st.v, st.a, coarse.u, coarse.v, coarse.a,
                                              t0, dt))
            pos, n, count, its, status, _, cur = ires.tolist()
            if status == NEWTON_FAILED or pos < units:
                return fine.refuse("fine Newton")  # the caller resets every region's n
            region.n, region.calm = int(n), float(clock[7])
            substeps, region_its = max(substeps, int(count)), region_its + int(its)
            done.append((region, int(cur)))
            impulse[region.own] = impulse_region[region.own_local]
        # join, in place (the coarse state's arrays are its step's own): each region beyond
        # its interface node, the coarse state in the middle
        u, v, a, g = coarse.u, coarse.v, coarse.a, coarse.g
        for region, cur in done:
            sb, own, local = region.buffers[0], region.own_dofs, region.own_local_dofs
            u[own], v[own], a[own] = sb[cur, 0, local], sb[cur, 1, local], sb[cur, 2, local]
            g[own] = sb[cur, 3, local]
        forces = fine.joined_forces(mode, cinfo.forces)
        # the history vector: each side's own on its free rows; the interface nodes' rows
        # couple both sides and are formed again from their definition
        for region in mode.regions:
            region.interface_history(g, u, v, forces.vector)
        self.state = State(t0 + dt, u, v, a, g)
        self._phase = phase1
        self._elapsed += dt
        _, top_clock, _, top_ires, top_fres = mode.regions[0].buffers
        self._offset = top_clock[3:5].copy()  # the vessel follower is the top region's
        self._offset_rate = top_clock[5:7].copy()
        # contact impulse: trapezoidal over the step in the middle, the regions' substeps'
        if forces.contact is not None:
            impulse[checked] = 0.5 * dt * (prev_all[checked] + forces.contact.normal[checked])
        info = StepInfo(True, int(top_ires[5]), float(top_fres[1]), forces)
        self.last_forces = forces
        self.last_info = info
        self.step_contact_force = impulse / dt
        self.last_substeps = substeps
        self.last_iterations = iterations + region_its
        self.last_error = max([float(slow_error)] + [float(r.buffers[4][0]) for r in mode.regions])
        self.last_multirate = True
        fine.last_mode = mode
        self._watch_slow_contact(fine)  # unchanged in the middle: the check above
        return info
