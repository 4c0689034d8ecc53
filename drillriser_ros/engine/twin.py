"""The twin: a small live API over the inputs, the dynamics and the snapshots.

    twin = Twin(case)
    twin.set_inputs(vessel_offset=(12.0, -3.0), wave=(4.0, 10.0, 30.0))
    info = twin.step()          # one time step of case.time.step seconds
    snap = twin.snapshot()      # engineering results at the current time

Three parts with one job each: :class:`.inputs.TwinInputs` (the live inputs, the vessel
follower and the supports' prescribed motion), :class:`.dynamics.Dynamics` (the structure of
the operating point, its state and its stepping) and :class:`.postpro.Snapshots` (engineering
results of a state). :class:`Twin` validates and forwards, and owns the operating point
(:meth:`Twin.set_operating`). No file, plot or ROS code lives here: callers render the
results.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

from numpy.typing import NDArray

from ..case.schema import Case
from .assembly import Structure
from .dynamics import (
    CALM_FRACTION,
    CALM_TIME,
    MAX_STEP_HALVINGS,
    ROBUST_STICKY_STEPS,
    Dynamics,
    OperatingPoint,
    TwinState,
)
from .environment import SeaField, SeaInputs
from .forces import ForceModel, Forces
from .inputs import TwinInputs
from .integrator import HHTIntegrator, State, StepFailed, StepInfo
from .plausibility import check_physics
from .postpro import Snapshot, Snapshots
from .slip import twin_slip_speeds

__all__ = ["CALM_FRACTION", "CALM_TIME", "MAX_STEP_HALVINGS", "ROBUST_STICKY_STEPS", "Twin",
           "TwinState", "fill_kernel_cache", "warm_up_kernels"]


class Twin:
    """Live pipe-in-pipe model of ``case``: set inputs, step, read snapshots."""

    def __init__(self, case: Case, start_static: bool | None = None) -> None:
        check_physics(case)
        self.case = case
        #: top tensions and weight on bit in force (see set_operating)
        self._operating = OperatingPoint()
        self._inputs = TwinInputs(case)
        self._dynamics = Dynamics(case, self._inputs, self._operating)
        self._snapshots = Snapshots()
        start_static = case.time.start_from_static if start_static is None else start_static
        self.reset(start_static)

    # ------------------------------------------------------------------ set-up
    def reset(self, start_static: bool = True) -> None:
        """Restart at t = 0: from the static equilibrium, or straight and at rest (Eq. 10)."""
        self._dynamics.reset(start_static)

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
        return self._dynamics.resync()

    def _prescribed0(self, offset: NDArray) -> NDArray:
        """Displacements of the prescribed dofs [m] for the riser top held at ``offset``."""
        return self._inputs.prescribed_at_rest(offset)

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
        self._inputs.set(self._dynamics.state.t, vessel_offset=vessel_offset,
                         current_velocity=current_velocity,
                         current_profile=current_profile, wave=wave,
                         wind_velocity=wind_velocity)

    @property
    def inputs(self) -> SeaInputs:
        """The sea state, current and wind in force."""
        return self._inputs.inputs

    @property
    def sea(self) -> SeaField:
        """The flow field at the riser nodes for the inputs in force."""
        return self._inputs.sea

    @property
    def offset_target(self) -> NDArray:
        """The latest vessel-offset target (east, north) [m]."""
        return self._inputs.offset_target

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
        old_bit = self._inputs.bit_motion()[1:3]
        c = self.case
        if rotary_speed is not None and rotary_speed != c.drillstring.rpm:
            c = replace(c, drillstring=replace(c.drillstring, rpm=float(rotary_speed)))
        if mud_density is not None and mud_density != c.fluids.mud_density:
            c = replace(c, fluids=replace(c.fluids, mud_density=float(mud_density)))
        self.case = self._inputs.case = c
        op = self._operating
        if riser_top_tension_ratio is not None:
            op = replace(op, riser_ratio=riser_top_tension_ratio, riser_tension=None)
        if riser_top_tension:
            op = replace(op, riser_ratio=None, riser_tension=riser_top_tension)
        if drillstring_top_tension_ratio is not None:
            op = replace(op, drillstring_ratio=drillstring_top_tension_ratio,
                         drillstring_tension=None)
        if drillstring_top_tension:
            op = replace(op, drillstring_ratio=None, drillstring_tension=drillstring_top_tension)
        if weight_on_bit is not None:
            op = replace(op, weight_on_bit=weight_on_bit)
        self._operating = op
        self._dynamics.rebuild(c, op)
        if self._inputs.bit_motion()[1:3] != old_bit and old_bit[0] > 0:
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
        return self._dynamics.step(dt)

    def prepare_steps(self, dt: float | None = None) -> None:
        """Make now what the first step of ``dt`` [s] (default ``case.time.step``) would
        otherwise make (the compiled loop's factor slots): a live engine calls it before it
        starts and after a rebuild, so its first step costs what every step costs. The
        results do not change."""
        self._dynamics.prepare_steps(dt)

    @property
    def structure(self) -> Structure:
        """The discretised structure of the operating point in force."""
        return self._dynamics.structure

    @property
    def forces_model(self) -> ForceModel:
        """The nonlinear load model of :attr:`structure`."""
        return self._dynamics.forces_model

    @property
    def integrator(self) -> HHTIntegrator:
        """The time integrator of :attr:`structure`."""
        return self._dynamics.integrator

    @property
    def state(self) -> State:
        """The integrator state (t, u, v, a, g) now."""
        return self._dynamics.state

    @state.setter
    def state(self, value: State) -> None:
        self._dynamics.state = value

    @property
    def compiled_substeps(self) -> bool:
        """Take the substeps of a step in one compiled call while their fast Newton converges
        (the same numbers as the Python loop); False: always the Python loop (for tests that
        look at each substep)."""
        return self._dynamics.compiled_substeps

    @compiled_substeps.setter
    def compiled_substeps(self, value: bool) -> None:
        self._dynamics.compiled_substeps = bool(value)

    @property
    def multirate(self) -> bool:
        """Take multi-rate steps (the whole structure at once, the top region in substeps;
        engine/multirate.py, docs/model.md "Multi-rate steps") where only the top needs the
        substeps; False: the whole structure's substeps always."""
        return self._dynamics.multirate

    @multirate.setter
    def multirate(self, value: bool) -> None:
        self._dynamics.multirate = bool(value)

    @property
    def factorizations(self) -> int:
        """LU factorisations so far by every integrator of the twin (the whole structure's,
        the fine region's and the coarse step's; for benchmarks)."""
        return sum(i.factorizations for i in self._dynamics.integrators())

    @property
    def partial_factorizations(self) -> tuple[int, int]:
        """(how many of :attr:`factorizations` were partial, the dofs they redid in all)."""
        parts = [i.partial_factorizations for i in self._dynamics.integrators()]
        return sum(p[0] for p in parts), sum(p[1] for p in parts)

    @property
    def last_multirate(self) -> bool:
        """Whether the last step was a multi-rate one."""
        return self._dynamics.last_multirate

    @property
    def last_forces(self) -> Forces | None:
        """Forces at the last accepted substep (instantaneous)."""
        return self._dynamics.last_forces

    @property
    def last_info(self) -> StepInfo | None:
        """What the last accepted substep's Newton iteration did (None after a reset)."""
        return self._dynamics.last_info

    @property
    def step_contact_force(self) -> NDArray | None:
        """Contact force per unit averaged over the last step, impulse / step [N] (see
        :meth:`snapshot`); None before the first step."""
        return self._dynamics.step_contact_force

    @property
    def last_substeps(self) -> int:
        """Substeps the last step took."""
        return self._dynamics.last_substeps

    @property
    def last_iterations(self) -> int:
        """Newton iterations of the last step, over its substeps (undone ones included)."""
        return self._dynamics.last_iterations

    @property
    def last_error(self) -> float:
        """Largest local error estimate of the last step's substeps [m]."""
        return self._dynamics.last_error

    @property
    def time(self) -> float:
        """Model time [s]."""
        return self._dynamics.state.t

    @property
    def applied_offset(self) -> NDArray:
        """Offset of the riser top the model applies now (east, north) [m] (a copy)."""
        return self._dynamics.applied_offset

    @property
    def applied_offset_velocity(self) -> NDArray:
        """Velocity of the applied riser-top offset (east, north) [m/s] (a copy)."""
        return self._dynamics.applied_offset_velocity

    def save_state(self) -> TwinState:
        """A copy of the full dynamic state."""
        return self._dynamics.save_state()

    def restore_state(self, saved: TwinState) -> None:
        """Return to a state from :meth:`save_state` (same structure assumed)."""
        self._dynamics.restore_state(saved)

    # ------------------------------------------------------------------ results
    def snapshot(self) -> Snapshot:
        """Engineering results at the current time.

        The contact force of each unit is its average over the last step, impulse / step
        (docs/model.md, "Contact force reported"): a drillstring impact lasts a few
        milliseconds, far below any output rate, and its impulse, not its instantaneous peak,
        is what a step resolves and what wear integrates. Before the first step (and after
        :meth:`resync`) it is the force of the static state.
        """
        d = self._dynamics
        return self._snapshots.take(self.case, d.structure, d.state.t, d.state.u,
                                    d.last_forces, d.step_contact_force)


def warm_up_kernels(case: Case) -> float:
    """Compile, or load from numba's on-disk cache, the stepping kernels for ``case``: one
    step of a throwaway twin (straight start, so nothing else is solved) in the compiled
    substep loop, and one in the Python loop, whose Newton kernel robust retries and the
    multi-rate steps' coarse step call, and the slip-speed kernel the live wear check calls
    after every step. Returns the time it took [s]. A live node calls it
    before its engine starts, so its first step, and its first multi-rate step, cost what
    every step costs (with an empty cache the kernels compile for about 40 s on the 2-core
    VM, and loading them from the cache takes about half a second, both holding the GIL; left
    to the engine, the Python loop's kernel stalled the first multi-rate step for 5 s)."""
    t0 = time.perf_counter()
    twin = Twin(case, start_static=False)
    for compiled in (True, False):
        twin.compiled_substeps = compiled
        try:
            twin.step()
        except StepFailed:
            pass  # the kernels are compiled all the same
    twin_slip_speeds(twin)  # the live monitor's wear-energy kernel, on every step
    return time.perf_counter() - t0


def fill_kernel_cache(case: Case) -> float:
    """Compile (or load) the kernels a run of ``case`` calls: its static solve, the stepping
    kernels (:func:`warm_up_kernels`) and a snapshot's. Returns the time it took [s].
    ``make venv`` runs it for the paper case, so the first script or CLI run after the
    install does not spend its first steps compiling (about 30 s on the 2-core VM); the
    cache (``drillriser_ros.kernel_cache``) then holds until the engine's sources change."""
    t0 = time.perf_counter()
    twin = Twin(case)  # the static solve
    warm_up_kernels(case)
    twin.snapshot()
    return time.perf_counter() - t0
