"""The twin: composes structure, loads and integrator behind a small live API.

    twin = Twin(case)
    twin.set_inputs(vessel_offset=(12.0, -3.0), wave=(4.0, 10.0, 30.0))
    info = twin.step()          # one time step of case.time.step seconds
    snap = twin.snapshot()      # engineering results at the current time

No file, plot or ROS code lives here: callers render the results.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from ..case.schema import Case
from .assembly import DISP, DRILLSTRING, RISER, Structure, X, Y, assemble
from .bundles import Excitation, FollowerLimits, LoopState, LoopWork, Sea, StepControl
from .contact import ContactResult
from .environment import SeaField, SeaInputs
from .forces import ForceModel, Forces, evaluate, force_model
from .integrator import (
    HHTIntegrator,
    State,
    StepFailed,
    StepInfo,
    max_abs_difference,
    rayleigh_coefficients,
)
from .plausibility import check_physics
from .postpro import Snapshot, snapshot
from .stepper import NEWTON_FAILED, fill_prescribed, ramped_sine, substep_loop
from .vessel import TargetSample, follow, new_sample, still_target
from .waves import ramp

#: How many times a failing substep is retried with its size halved, beyond the finest
#: substep the error control may choose (``time.max_substeps``).
MAX_STEP_HALVINGS = 4
#: Steps that start directly with robust Newton after one that needed it.
ROBUST_STICKY_STEPS = 50
#: Model time [s] of consecutive substeps with a local error below :data:`CALM_FRACTION` of
#: the tolerance before the substeps are made twice as long again. Two seconds (20 steps)
#: as the step-level rule before; coarsening after four calm substeps was measured to be
#: 1.2 times as fast in the rattling cells and wrong where the rattle is intermittent (the
#: 1000 m bit-driven case of test_adaptive_substeps.py: lower-joint range 0.0139 deg
#: against 0.0096 deg converged).
CALM_TIME = 2.0
#: See :data:`CALM_TIME`.
CALM_FRACTION = 0.125


@dataclass(frozen=True)
class TwinState:
    """Everything needed to resume the twin exactly (see :meth:`Twin.save_state`)."""

    integrator: State
    #: Wave phase omega t accumulated over input changes [rad].
    phase: float
    #: Applied vessel offset and its rate (east, north) [m], [m/s].
    offset: NDArray
    offset_rate: NDArray
    #: Time since the start of the run, for the wave ramp [s].
    elapsed: float


class Twin:
    """Live pipe-in-pipe model of ``case``: set inputs, step, read snapshots."""

    def __init__(self, case: Case, start_static: bool | None = None) -> None:
        check_physics(case)
        self.case = case
        self._ttr_riser: float | None = None
        self._ttr_ds: float | None = None
        #: top tensions set in newtons (win over the ratios; see set_operating)
        self._tt_riser: float | None = None
        self._tt_ds: float | None = None
        self._wob: float | None = None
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
        self.last_iterations = 0
        self._impulse: NDArray | float = 0.0
        self.step_contact_force: NDArray | None = None
        #: Local error estimate of the last step [m] and the substeps it took.
        self.last_error = 0.0
        self.last_substeps = 1
        self.inputs = SeaInputs.from_case(case)
        self.offset_target = np.array([case.vessel.offset_x, case.vessel.offset_y], float)
        self._target: TargetSample = still_target(self.offset_target, 0.0)
        self._build()
        self.sea = SeaField(case, self.structure.z, self.inputs)
        start_static = case.time.start_from_static if start_static is None else start_static
        self.reset(start_static)

    # ------------------------------------------------------------------ set-up
    def _build(self) -> None:
        c = self.case
        self._loop_work = None  # sized by the structure (Twin._compiled_substeps)
        self.structure: Structure = assemble(c, self._ttr_riser, self._ttr_ds, self._wob,
                                             self._tt_riser, self._tt_ds)
        s = self.structure
        pos = {int(d): i for i, d in enumerate(s.prescribed)}
        n = s.nodes - 1

        def where(pipe: int, nodes: range | list[int]) -> NDArray:
            """Positions in ``prescribed`` of the (x, y) displacement dofs [k, 2]."""
            return np.array([[pos[int(s.dof(pipe, comp, DISP)[node])] for comp in (X, Y)]
                             for node in nodes], int).reshape(-1, 2)
        #: free translational dofs, where the local error estimate is measured
        tr = s.translational().ravel()
        self._error_dofs = tr[s.free[tr]]
        #: positions in ``prescribed`` of the (x, y) dofs that move with the vessel (riser at
        #: the upper flex joint and the housings above it, the drillstring's top end) and of
        #: the drill-bit excitation (the drillstring's lower end) [k, 2]
        vessel = [where(RISER, range(s.riser_last % s.nodes, s.nodes))]
        bit = None
        if s.pipes == 2:
            vessel.append(where(DRILLSTRING, [n]))
            bit = where(DRILLSTRING, [0])
        self._presc_index = (np.concatenate(vessel), bit)
        self.forces_model: ForceModel = force_model(c, self.structure)
        self.integrator = HHTIntegrator(
            self.structure, self.forces_model,
            rayleigh_coefficients(c.damping.ratio, c.damping.frequency_low,
                                  c.damping.frequency_high),
            alpha=c.time.hht_alpha, tolerance=c.time.tolerance,
            max_iterations=c.time.max_iterations)

    def reset(self, start_static: bool = True) -> None:
        """Restart at t = 0: from the static equilibrium, or straight and at rest (Eq. 10)."""
        s = self.structure
        offset = self.offset_target.copy()
        self._target = still_target(offset, 0.0)
        self._offset = offset
        self._offset_rate = np.zeros(2)
        self._phase = 0.0
        self._elapsed = 0.0
        u = np.zeros(s.ndof)
        if start_static:
            u, _, _ = self.integrator.static(u, self._prescribed0(offset), self.sea.current)
        else:
            u[s.prescribed] = self._prescribed0(offset)
        flow = self._flow_fn(0.0, 0.0, 0.0)
        self.state = self.integrator.initial_state(0.0, u, flow)
        self.last_forces: Forces | None = evaluate(self.forces_model, self.state.u,
                                                   self.state.v, *flow(0.0), s.ndof)
        self.last_info: StepInfo | None = None
        self.step_contact_force = None

    def resync(self) -> int:
        """Jump to the static equilibrium at the present inputs, keeping the model clock.

        For inputs the model should not integrate across (the first vessel-offset sample, a
        position-reference jump, a state that went absurd): the applied offset is set to the
        target at rest, the wave and drill-bit excitation ramp up again from zero over
        ``case.environment.wave.ramp_time`` (so stepping resumes without a shock), and the
        displacements come from a static solve with the present current. Returns the static
        solve's Newton iterations.

        Raises
        ------
        StepFailed
            If no static equilibrium is found (the state is then left as it was).
        """
        s = self.structure
        t = self.state.t
        offset = self.offset_target.copy()
        presc = self._prescribed0(offset)
        guess = self.state.u if np.all(np.isfinite(self.state.u)) else np.zeros(s.ndof)
        try:
            u, _, its = self.integrator.static(guess, presc, self.sea.current)
        except StepFailed:
            u, _, its = self.integrator.static(np.zeros(s.ndof), presc, self.sea.current)
        self._target = still_target(offset, t)
        self._offset = offset
        self._offset_rate = np.zeros(2)
        self._elapsed = 0.0
        flow = self._flow_fn(t, self._phase, 0.0)
        self.state = self.integrator.initial_state(t, u, flow)
        self.last_forces = evaluate(self.forces_model, self.state.u, self.state.v, *flow(t),
                                    s.ndof)
        self.last_info = None
        self.step_contact_force = None
        self._substeps = 1
        self._calm = 0.0
        self._robust_left = 0
        return its

    def _prescribed0(self, offset: NDArray) -> NDArray:
        top = np.zeros((3, 2))
        top[0] = offset
        return self._prescribed(0.0, top, 0.0, 0.0)[0]

    # ------------------------------------------------------------------ inputs
    def set_inputs(self, *, vessel_offset: tuple[float, float] | NDArray | None = None,
                   current_velocity: tuple[float, float] | None = None,
                   current_profile: NDArray | tuple | None = None,
                   wave: tuple[float, float, float] | None = None,
                   wind_velocity: tuple[float, float] | None = None) -> None:
        """Change live inputs; nothing is rebuilt except the sea field when the sea changes.

        Parameters
        ----------
        vessel_offset
            Target horizontal offset of the riser top (east, north) [m], a sample at the
            present model time. The applied offset follows the samples with the vessel's
            bounded speed and acceleration (``case.vessel.max_speed``, ``max_acceleration``;
            see :mod:`drillriser_ros.engine.vessel`): wave-frequency motion passes, a jump
            becomes a drift. Call it once per new sample (repeating an old sample tells the
            follower the vessel stood still); :meth:`resync` jumps instead.
        current_velocity
            Surface velocity of the tidal/background current (east, north) [m/s].
        current_profile
            Rows (depth below surface [m], east, north [m/s]); an empty table returns to the law.
        wave
            (height [m], period [s], direction of travel [deg]).
        wind_velocity
            Wind at 10 m (east, north) [m/s].
        """
        if vessel_offset is not None:
            off = np.asarray(vessel_offset, float)
            if off.shape != (2,) or not np.all(np.isfinite(off)):
                raise ValueError(f"vessel_offset must be 2 finite numbers, got {vessel_offset!r}")
            self.offset_target = off.copy()
            vessel = self.case.vessel
            t_now = self.state.t if hasattr(self, "state") else 0.0
            self._target = new_sample(self._target, (float(off[0]), float(off[1])), t_now,
                                      vessel.max_speed, vessel.max_wave_acceleration)
        new = self.inputs
        if current_velocity is not None:
            new = replace(new, current_velocity=_pair(current_velocity, "current_velocity"))
        if wind_velocity is not None:
            new = replace(new, wind_velocity=_pair(wind_velocity, "wind_velocity"))
        if current_profile is not None:
            rows = tuple(tuple(float(c) for c in r) for r in np.asarray(current_profile, float)
                         .reshape(-1, 3)) if len(current_profile) else ()
            new = replace(new, current_profile=rows)
        if wave is not None:
            h, p, d = (float(x) for x in wave)
            if not (math.isfinite(h) and math.isfinite(p) and math.isfinite(d)) or h < 0 or p <= 0:
                raise ValueError(f"wave must be (height >= 0 m, period > 0 s, direction deg), "
                                 f"got {wave!r}")
            new = replace(new, wave_height=h, wave_period=p, wave_direction=d)
        if new != self.inputs:
            self.inputs = new
            self.sea.set(new)

    def set_operating(self, *, riser_top_tension_ratio: float | None = None,
                      drillstring_top_tension_ratio: float | None = None,
                      weight_on_bit: float | None = None,
                      riser_top_tension: float | None = None,
                      drillstring_top_tension: float | None = None,
                      rotary_speed: float | None = None,
                      mud_density: float | None = None) -> None:
        """Change top tensions or weight on bit [N]: rebuilds the stiffness, keeps the state.

        Each string's top tension is given as a ratio of its submerged weight or in newtons
        (``riser_top_tension`` [N]; ``drillstring_top_tension``, the hook load off bottom
        [N]), not both; a value in newtons of 0 counts as not given. The form given last
        stays in force until the other is given.

        ``rotary_speed`` [rev/min] and ``mud_density`` [kg/m^3] replace the case's
        ``drillstring.rpm`` and ``fluids.mud_density`` (friction surface speed; internal
        fluid weight and mass) in the same rebuild. A rotary speed that changes the drill-bit
        excitation's frequency (``drillstring.bit_frequency`` 0: rpm / 60, with a bit
        amplitude) also resynchronises the twin (:meth:`resync`): the excitation's phase
        would jump, so it ramps again from zero.

        Raises
        ------
        ValueError
            For a negative or non-finite value, or both forms of one string at once.
        """
        for name, v in (("riser_top_tension_ratio", riser_top_tension_ratio),
                        ("drillstring_top_tension_ratio", drillstring_top_tension_ratio),
                        ("weight_on_bit", weight_on_bit),
                        ("riser_top_tension", riser_top_tension),
                        ("drillstring_top_tension", drillstring_top_tension)):
            if v is not None and (not math.isfinite(v) or v < 0):
                raise ValueError(f"{name} must be finite and >= 0, got {v!r}")
        for pipe, ratio, newtons in (("riser", riser_top_tension_ratio, riser_top_tension),
                                     ("drillstring", drillstring_top_tension_ratio,
                                      drillstring_top_tension)):
            if ratio is not None and newtons:
                raise ValueError(f"give {pipe}_top_tension_ratio or {pipe}_top_tension [N], "
                                 f"not both (got {ratio!r} and {newtons!r})")
        for name, v in (("rotary_speed", rotary_speed), ("mud_density", mud_density)):
            if v is not None and not math.isfinite(v):
                raise ValueError(f"{name} must be finite, got {v!r}")
        old_bit = self._bit_motion()[1:3]
        c = self.case
        if rotary_speed is not None and rotary_speed != c.drillstring.rpm:
            c = replace(c, drillstring=replace(c.drillstring, rpm=float(rotary_speed)))
        if mud_density is not None and mud_density != c.fluids.mud_density:
            c = replace(c, fluids=replace(c.fluids, mud_density=float(mud_density)))
        self.case = c
        if riser_top_tension_ratio is not None:
            self._ttr_riser, self._tt_riser = riser_top_tension_ratio, None
        if riser_top_tension:
            self._ttr_riser, self._tt_riser = None, riser_top_tension
        if drillstring_top_tension_ratio is not None:
            self._ttr_ds, self._tt_ds = drillstring_top_tension_ratio, None
        if drillstring_top_tension:
            self._ttr_ds, self._tt_ds = None, drillstring_top_tension
        if weight_on_bit is not None:
            self._wob = weight_on_bit
        old = self.state
        self._build()
        # the history vector depends on K: recompute it for the current state
        fv, fa = self._flow_fn(old.t, self._phase, self._elapsed)(old.t)
        f = evaluate(self.forces_model, old.u, old.v, fv, fa, self.structure.ndof)
        self.state = State(old.t, old.u, old.v, old.a,
                           self.integrator.history(old.u, old.v, f.vector))
        if self._bit_motion()[1:3] != old_bit and old_bit[0] > 0:
            self.resync()

    @property
    def riser_top_tension(self) -> float:
        """Riser top effective tension in use [N]."""
        return self.structure.riser_tension.top_tension

    @property
    def riser_top_tension_ratio(self) -> float:
        """Riser top tension in use / the riser's total submerged weight [-]."""
        return self.structure.riser_tension.top_tension_ratio

    @property
    def drillstring_top_tension_ratio(self) -> float:
        """Drillstring hook load off bottom / its submerged weight [-] (NaN without one)."""
        t = self.structure.drillstring_tension
        return t.top_tension_ratio if t is not None else math.nan

    @property
    def drillstring_top_tension(self) -> float:
        """Drillstring top effective tension in use [N] (0 without drillstring)."""
        t = self.structure.drillstring_tension
        return t.top_tension if t is not None else 0.0

    # ------------------------------------------------------------------ stepping
    def _prescribed(self, t: float, offset: NDArray, phase: float,
                    elapsed: float) -> tuple[NDArray, NDArray, NDArray]:
        """Displacement, velocity and acceleration of the prescribed dofs at time t, for the
        applied vessel offset's displacement, velocity and acceleration ``offset`` [3, 2]
        (east, north) [m, m/s, m/s^2].

        Given analytically (vessel offset from its filter, vessel wave motion and drill-bit
        motion as ramped sines) so the moving supports do not inject the spurious
        acceleration noise that Newmark's relations produce for a prescribed history.
        """
        c = self.case
        ramp_time = c.environment.wave.ramp_time
        amp = c.vessel.wave_motion_amplitude
        wave = ramped_sine(amp, self.sea.omega, phase, elapsed, ramp_time) if amp else \
            (0.0, 0.0, 0.0)
        vessel_idx = self._presc_index[0]
        bit_idx, bit_amp, bit_omega, bx, by = self._bit_motion()
        bit = ramped_sine(bit_amp, bit_omega, bit_omega * t, elapsed, ramp_time)
        wd = self.sea.wave_dir
        out = np.zeros((3, self.structure.prescribed.size))
        fill_prescribed(out, vessel_idx, np.asarray(offset, float), wave[0], wave[1],
                         wave[2], float(wd[0]), float(wd[1]), bit_idx, bit[0], bit[1], bit[2],
                         bx, by)
        return out[0], out[1], out[2]

    def _bit_motion(self) -> tuple[NDArray, float, float, float, float]:
        """Positions in ``prescribed`` of the drill-bit dofs [k, 2] (none without a
        drillstring), the bit's lateral amplitude [m] and angular frequency [rad/s], and
        its direction (east, north)."""
        bit_idx = self._presc_index[1]
        if bit_idx is None:
            return _NO_INDEX, 0.0, 0.0, 0.0, 0.0
        ds = self.case.drillstring
        f_bit = ds.bit_frequency or abs(ds.rpm) / 60.0
        r = math.radians(ds.bit_direction)
        return bit_idx, float(ds.bit_amplitude), 2 * math.pi * f_bit, math.cos(r), math.sin(r)

    def _flow_fn(self, t_ref: float, phase_ref: float, elapsed_ref: float):
        """Flow at time t for a wave phase and ramp clock known at t_ref."""
        omega = self.sea.omega
        ramp_time = self.case.environment.wave.ramp_time

        def flow(t: float) -> tuple[NDArray, NDArray]:
            scale = ramp(elapsed_ref + t - t_ref, ramp_time)
            return self.sea.flow(phase_ref + omega * (t - t_ref), scale)
        return flow

    def _advance(self, dt: float, robust: bool = False) -> StepInfo:
        st = self.state
        vessel = self.case.vessel
        x1, v1, a1 = follow((float(self._offset[0]), float(self._offset[1])),
                            (float(self._offset_rate[0]), float(self._offset_rate[1])),
                            self._target, st.t, dt, vessel.max_speed, vessel.max_acceleration,
                            vessel.max_wave_acceleration)
        top = np.array((x1, v1, a1))  # [3, 2]: displacement, velocity, acceleration
        offset, yd = top[0].copy(), top[1].copy()
        phase1 = self._phase + self.sea.omega * dt
        presc = self._prescribed(st.t + dt, top, phase1, self._elapsed + dt)
        new, info = self.integrator.step(st, dt, presc,
                                         self._flow_fn(st.t, self._phase, self._elapsed),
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
        """Advance one step of ``dt`` [s] (default ``case.time.step``).

        The step is taken as substeps of dt / n, n a power of two adapted substep by substep
        so that the local error estimate of every substep stays below
        ``case.time.error_tolerance`` [m]: a substep over the tolerance is undone and taken
        again as two of half the length (down to dt / ``case.time.max_substeps``, rounded
        down to a power of two), and after :data:`CALM_TIME` of substeps below
        :data:`CALM_FRACTION` of the tolerance the substeps grow twice as long again; n carries
        over to the next step. This refines the step where the drillstring rattles against
        the riser, only for as long as it rattles, and leaves smooth conditions at one
        substep. A substep that fails is rolled back and retried with robust Newton (full
        tangent and a line search), then halved (up to ``MAX_STEP_HALVINGS`` times below the
        finest substep); if it still fails the state of the step's start is restored and
        :class:`StepFailed` is raised.
        """
        dt = self.case.time.step if dt is None else float(dt)
        if not (dt > 0 and math.isfinite(dt)):
            raise ValueError(f"time step must be a positive number of seconds, got {dt!r}")
        start = self._mark()
        tol = self.case.time.error_tolerance
        finest = 1 << (max(1, self.case.time.max_substeps).bit_length() - 1)
        units = finest << MAX_STEP_HALVINGS  # positions within the step, in dt / units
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
        #: Newton iterations of the last step, over its substeps (undone ones included).
        self.last_iterations = iterations
        self.last_error = worst
        #: Contact force per unit averaged over the last step, impulse / step [N] (see
        #: :meth:`snapshot`).
        self.step_contact_force = self._impulse / dt if np.ndim(self._impulse) else None
        return info

    def _compiled_substeps(self, dt: float, n: int, finest: int, units: int,
                           tol: float) -> tuple[int, int, int, int, float, StepInfo | None,
                                                bool]:
        """The substeps of a step from its start in :func:`stepper.substep_loop`, until the
        step is done or a fast Newton fails; the twin's state is left at the last accepted
        substep. Returns (position, n, accepted substeps, iterations, largest error [m], the
        last accepted substep's info or None, whether a fast Newton failed)."""
        c = self.case
        s = self.structure
        levels = finest.bit_length()
        slots = self.integrator.substep_slots(dt, levels)
        lw = self._loop_work
        n_units = self.forces_model.translational.shape[0]
        if lw is None:
            ndof = s.ndof
            lw = self._loop_work = LoopWork(
                np.zeros((3, s.prescribed.size)), np.zeros((3, 2)), np.zeros((n_units, 2)),
                np.zeros((n_units, 2)), np.zeros(ndof), np.zeros((n_units, 2)),
                np.zeros((n_units, 2)), np.zeros(n_units), np.zeros(n_units, dtype=np.bool_))
            self._loop_buffers = (np.zeros((2, 4, s.ndof)), np.zeros(8), np.zeros(9),
                                  np.zeros(7, np.int64), np.zeros(2))
        sb, clock, target, ires, fres = self._loop_buffers
        st = self.state
        sb[0, 0], sb[0, 1], sb[0, 2], sb[0, 3] = st.u, st.v, st.a, st.g
        contact = self.last_forces is not None and self.last_forces.contact is not None
        impulse = np.zeros(n_units)
        prev_normal = self.last_forces.contact.normal.copy() if contact else np.zeros(n_units)
        clock[:] = (st.t, self._phase, self._elapsed, self._offset[0], self._offset[1],
                    self._offset_rate[0], self._offset_rate[1], self._calm)
        target[:] = self._target.kernel()
        vessel = c.vessel
        bit_idx, bit_amp, bit_omega, bx, by = self._bit_motion()
        sea = self.sea
        ires[6] = 0
        substep_loop(
            *self.integrator.substep_arguments(slots),
            Sea(np.ascontiguousarray(sea.current, float),
                np.ascontiguousarray(sea.attenuation, float), float(sea.wave_dir[0]),
                float(sea.wave_dir[1]), float(sea.omega), float(sea.inputs.wave_height),
                float(c.environment.wave.ramp_time)),
            Excitation(float(vessel.wave_motion_amplitude), self._presc_index[0], bit_idx,
                       bit_amp, bit_omega, bx, by),
            FollowerLimits(float(vessel.max_speed), float(vessel.max_acceleration),
                           float(vessel.max_wave_acceleration)),
            StepControl(float(dt), n, finest, units, float(tol), CALM_TIME, CALM_FRACTION,
                        self._error_dofs, contact),
            LoopState(sb, clock, target, impulse, prev_normal, ires, fres), lw)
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

    @property
    def time(self) -> float:
        """Model time [s]."""
        return self.state.t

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

    # ------------------------------------------------------------------ results
    def snapshot(self) -> Snapshot:
        """Engineering results at the current time.

        The contact force of each unit is its average over the last step, impulse / step
        (docs/model.md, "Contact force reported"): a drillstring impact lasts a few
        milliseconds, far below any output rate, and its impulse, not its instantaneous peak,
        is what a step resolves and what wear integrates. Before the first step (and after
        :meth:`resync`) it is the force of the static state.
        """
        if getattr(self, "_post_structure", None) is not self.structure:
            self._post_cache: dict = {}
            self._post_structure = self.structure
        return snapshot(self.case, self.structure, self.state.t, self.state.u,
                        self.last_forces, self._post_cache, self.step_contact_force)


def warm_up_kernels(case: Case) -> float:
    """Compile, or load from numba's on-disk cache, the stepping kernels for ``case``: one
    step of a throwaway twin (straight start, so nothing else is solved). Returns the time it
    took [s]. A live node calls it before its engine starts, so its first step costs what
    every step costs (with an empty cache the kernels compile for about 20 s, and loading
    them from the cache takes about a second, both holding the GIL)."""
    t0 = time.perf_counter()
    twin = Twin(case, start_static=False)
    try:
        twin.step()
    except StepFailed:
        pass  # the kernels are compiled all the same
    return time.perf_counter() - t0


#: An empty [0, 2] index array (no drill-bit dofs).
_NO_INDEX = np.zeros((0, 2), dtype=np.int64)


def _pair(value: tuple[float, float] | NDArray, name: str) -> tuple[float, float]:
    arr = np.asarray(value, float)
    if arr.shape != (2,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be 2 finite numbers, got {value!r}")
    return float(arr[0]), float(arr[1])
