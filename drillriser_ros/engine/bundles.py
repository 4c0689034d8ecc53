"""The compiled kernels' arguments, in named bundles.

Every kernel of the stepping path takes its arrays and constants in a few of these tuples
instead of long positional lists, so a kernel's signature says what it works on (the
structure's matrices, the load constants, the force outputs, one LU slot, ...) and a new array
is added in one place. They are ``typing.NamedTuple`` classes, which numba compiles as
heterogeneous named tuples: a field is read as ``bundle.name`` inside a kernel at no cost (the
tuple is unpacked at compile time), and building one from Python costs a few microseconds per
call. The integrator and the twin build the long-lived bundles once per structure; the ones
that change per step (:class:`Predictor`, :class:`Unknowns`, :class:`Flow`) are built per call.
numba's dispatcher types every argument of every call, which for the substep loop's nested
bundles costs ~20 µs a step; :class:`CompiledCall` looks the compiled overload up once.

No ROS, file or plotting imports (``drillriser_ros/engine`` is physics only).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numba
from numpy.typing import NDArray


class Matrices(NamedTuple):
    """The structure's constant matrices and dof sets (:class:`.integrator.HHTIntegrator`)."""

    #: The shared pattern of K and M as padded rows (:func:`.banded.paired_rows`): its
    #: width as a tuple's length and the column indices [ndof, width].
    width: tuple
    cols: NDArray
    #: Stiffness and mass values on that pattern [ndof, width] [N/m, kg].
    kv: NDArray
    mv: NDArray
    #: Half bandwidth [dofs] and the same as a tuple's length (:func:`.banded.band_shape`).
    bw: int
    band: tuple
    #: Translational dofs per node [n, m], as numbered and in the reversed dof order.
    tr: NDArray
    tr_rev: NDArray
    #: Free dofs [ndof] (bool) and the prescribed dof indices [k].
    free: NDArray
    presc: NDArray
    #: Per node [n, m, m]: 1 where both dofs of a tangent block entry are free.
    blk_mask: NDArray
    #: diag(M) on the free dofs, 0 on the prescribed [kg] (the static fallback's shift).
    mdiag: NDArray
    #: The twisted dof order's middle block [twist, twist_end) (both 0: no twisted order;
    #: :func:`.integrator.twist_block`).
    twist: int
    twist_end: int


class Loads(NamedTuple):
    """Constants of the nonlinear loads (:class:`.forces.ForceModel`) as the kernels take them."""

    #: Translational dofs per node [n, 2 or 4].
    tr: NDArray
    #: 1/2 rho C_d D_h and rho C_m A_h times the tributary length per node [kg/m, kg].
    drag_coef: NDArray
    inertia_coef: NDArray
    #: Per contact unit: stiffness [N/m], radial gap [m], normal damping [N s/m].
    stiffness: NDArray
    gap: NDArray
    damping: NDArray
    #: Coulomb friction coefficient [-], regularising slip speed [m/s], the drillstring's
    #: surface speed [m/s] and the switch's rounding [m].
    friction: float
    slip_velocity: float
    surface_speed: float
    smoothing: float


class ForceOut(NamedTuple):
    """Outputs and work arrays of :func:`.forces.forces_kernel` (:class:`.forces.ForceWork`)."""

    #: Force vector [ndof] and per-node tangent blocks df/du, df/dv [n, m, m].
    f: NDArray
    jd: NDArray
    jv: NDArray
    #: Lumped hydrodynamic force per riser node [n, 2] [N].
    load: NDArray
    #: Relative displacement and velocity riser - drillstring per unit [n, 2] (work).
    rel_d: NDArray
    rel_v: NDArray
    #: Per contact unit: force [n, 2] [N], normal force [n] [N], closed [n] (bool), and the
    #: tangents dF/dd, dF/dd_dot [n, 2, 2].
    c_force: NDArray
    c_normal: NDArray
    c_active: NDArray
    c_jd: NDArray
    c_jv: NDArray


class Flow(NamedTuple):
    """Water particle velocity and acceleration at the riser nodes [n, 2] [m/s, m/s^2]."""

    vel: NDArray
    acc: NDArray


class Scheme(NamedTuple):
    """HHT-alpha constants: beta, gamma, alpha [-] and the Rayleigh coefficients a0 [1/s],
    a1 [s]."""

    beta: float
    gamma: float
    alpha: float
    a0: float
    a1: float


class Coefficients(NamedTuple):
    """The HHT constants of one step length h (:func:`.integrator.coefficients`)."""

    #: 1 / (beta h^2) [1/s^2]: a = (u - u*) c_a.
    c_a: float
    #: gamma h [s]: v = v* + gdt a.
    gdt: float
    #: 1 + alpha [-].
    op: float
    alpha: float
    a0: float
    a1: float
    #: gamma / (beta h) [1/s]: the velocity tangent's weight.
    cv: float


class NewtonOptions(NamedTuple):
    """The Newton iteration's settings (:class:`.integrator.HHTIntegrator` attributes)."""

    #: Convergence: max|r| <= tol (max|f| + 1) [-].
    tol: float
    #: Or: a correction of at most du_tol [m] that is at most half the one before
    #: (contracting, so the remaining error is below du_tol); 0 turns this off.
    du_tol: float
    max_it: int
    #: Refactorise when an iteration reduces the residual by less than this factor.
    refactor_ratio: float
    on_contact_change: bool
    limit_steps: bool
    partial: bool
    #: The fast path solves with split factors (:mod:`.split`; the pipe pair only).
    split: bool
    #: Or (fast path, with ``du_tol``): a first correction of at most du_tol ends the
    #: iteration when the substep before (of the same step) contracted by at most half
    #: (``NewtonWork.out[2]``), no contact unit changed and the correction was not cut.
    carry: bool


class Factors(NamedTuple):
    """One LU slot of :func:`.integrator._refactor`, kept between steps of one length."""

    #: Band factors [ndof, 3 bw + 1] and row interchanges [ndof] (split factors: both pipes'
    #: factors and the solve's work vectors in F's storage, :func:`.split._views`).
    F: NDArray
    piv: NDArray
    #: (factors valid, factorisations, upper, order, partial factorisations, dofs redone,
    #: the drillstring's order); order 3 is split factors (:mod:`.split`), whose partial
    #: factorisations are the drillstring's alone and count its dofs redone, and whose
    #: drillstring is held as numbered (0) or twisted (2).
    state: NDArray
    #: (largest diagonal of the last full factorisation, mean refactorised length as
    #: numbered, reversed, twisted, as fractions of ndof; of the drillstring's dofs with
    #: split factors).
    scales: NDArray
    #: Closed contact units at factorisation [n] (bool) and the node blocks it holds
    #: [n, m, m].
    active: NDArray
    blocks: NDArray
    #: The twisted order's other end, in the reversed dof order [ndof, 3 bw + 1], and its
    #: middle block's factorised Schur complement [w, w] (:func:`.banded.twisted_schur`).
    G: NDArray
    S: NDArray


class IterationMatrix(NamedTuple):
    """The constant part of one step length's iteration matrix."""

    #: On K's padded pattern [ndof, width], unconstrained (:func:`.integrator._residual`).
    keff: NDArray
    #: Column band, constrained, as numbered and reversed [ndof, 2 bw + 1].
    band: NDArray
    band_rev: NDArray


class Slots(NamedTuple):
    """:class:`Factors` and :class:`IterationMatrix` of the substep lengths dt / 2^k,
    stacked along a first axis k (:meth:`.integrator.HHTIntegrator.substep_slots`)."""

    factors: NDArray
    pivots: NDArray
    lu_state: NDArray
    lu_scales: NDArray
    lu_active: NDArray
    lu_blocks: NDArray
    keff: NDArray
    band: NDArray
    band_rev: NDArray
    factors_rev: NDArray
    schur: NDArray


class Predictor(NamedTuple):
    """What a step knows before its Newton iteration."""

    #: Newmark predictors u*, v* [ndof] and the history g_n of the step's start [N].
    u_star: NDArray
    v_star: NDArray
    g_n: NDArray
    #: Velocity and acceleration of the prescribed dofs at the step's end [k] (read only
    #: with ``has_pv``; else they follow from the Newmark relations).
    pv: NDArray
    pa: NDArray
    has_pv: bool


class Unknowns(NamedTuple):
    """The state a step solves for [ndof]: u (in: the initial guess), v, a and g."""

    u: NDArray
    v: NDArray
    a: NDArray
    g: NDArray


class NewtonWork(NamedTuple):
    """Work arrays of :func:`.integrator.newton_kernel` [ndof], and ``out`` [3]:
    (iterations, residual / load scale, the contraction of the last substep of this step
    that took two corrections or more: its last correction over the one before; 1 when
    unknown)."""

    r: NDArray
    du: NDArray
    tmp1: NDArray
    tmp2: NDArray
    u_try: NDArray
    u0: NDArray
    base: NDArray
    lin: NDArray
    kdu: NDArray
    u_star: NDArray
    v_star: NDArray
    out: NDArray


class StaticWork(NamedTuple):
    """Work arrays of :func:`.integrator.static_kernel` [ndof] (``zero_v``: zeros), and ``out``
    [2]: (iterations, last max|r| [N])."""

    zero_v: NDArray
    r: NDArray
    r_try: NDArray
    du: NDArray
    u_try: NDArray
    out: NDArray


class Target(NamedTuple):
    """The vessel-offset target as Taylor coefficients about its sample time
    (:class:`.vessel.TargetSample`): time [s], position [m], velocity [m/s], acceleration
    [m/s^2] and jerk [m/s^3], east and north."""

    time: float
    x: float
    y: float
    vx: float
    vy: float
    ax: float
    ay: float
    jx: float
    jy: float


class FollowerLimits(NamedTuple):
    """The vessel follower's bounds: speed [m/s], drive acceleration [m/s^2] and the wave
    acceleration passed on [m/s^2]."""

    max_speed: float
    max_acceleration: float
    max_wave_acceleration: float


class Sea(NamedTuple):
    """What the flow at the nodes needs (:class:`.environment.SeaField`)."""

    #: Current velocity per node [n, 2] [m/s] and the waves' depth attenuation [n].
    current: NDArray
    attenuation: NDArray
    #: Wave direction of travel (east, north) [-], angular frequency [rad/s], height [m] and
    #: the ramp time [s].
    wave_dx: float
    wave_dy: float
    omega: float
    wave_height: float
    ramp_time: float


class Excitation(NamedTuple):
    """The prescribed support motion besides the applied offset: the vessel's wave motion and
    the drill-bit excitation."""

    #: Vessel wave-motion amplitude [m]; positions in ``prescribed`` of the (x, y) dofs that
    #: move with the vessel [k, 2].
    vessel_amp: float
    vessel_idx: NDArray
    #: Positions of the drill-bit dofs [k, 2], amplitude [m], angular frequency [rad/s] and
    #: direction (east, north).
    bit_idx: NDArray
    bit_amp: float
    bit_omega: float
    bit_dx: float
    bit_dy: float


class Interface(NamedTuple):
    """Prescribed dofs that follow another solution over one step (the fine region's bottom
    node, from the coarse step; engine/multirate.py): displacement and velocity as the cubic
    Hermite interpolant of their values and rates at the step's ends, acceleration linear
    between its end values. Empty arrays: none (the whole structure's own steps)."""

    #: Positions in ``prescribed`` of the interface dofs [k].
    idx: NDArray
    #: Displacement, velocity and acceleration at the step's start and end [k] each.
    u0: NDArray
    v0: NDArray
    a0: NDArray
    u1: NDArray
    v1: NDArray
    a1: NDArray
    #: Time [s] of the step's start and its length [s].
    t0: float
    dt: float


class StepControl(NamedTuple):
    """One twin step's substep control (docs/model.md, "Adaptive substeps")."""

    #: Step [s]; substeps at the start; the finest substep count; positions per step.
    dt: float
    n0: int
    finest: int
    units: int
    #: Local error tolerance [m]; the calm time [s] and fraction that coarsen the substeps.
    err_tol: float
    calm_time: float
    calm_fraction: float
    #: Free translational dofs where the error estimate is measured.
    error_dofs: NDArray
    #: Whether contact units exist (the impulse is integrated).
    contact: bool


class LoopState(NamedTuple):
    """The substep loop's state, in and out (:func:`.stepper.substep_loop`)."""

    #: (u, v, a, g) twice [2, 4, ndof].
    sb: NDArray
    #: (t [s], wave phase [rad], ramp clock [s], applied offset x, y [m], its rate x, y
    #: [m/s], calm time [s]).
    clock: NDArray
    #: The offset target (:class:`Target`'s fields) [9].
    target: NDArray
    #: Contact impulse of the step per unit [N s] and the normal force of the last accepted
    #: substep [N].
    impulse: NDArray
    prev_normal: NDArray
    #: Integer and float results (see :func:`.stepper.substep_loop`).
    ires: NDArray
    fres: NDArray


class LoopWork(NamedTuple):
    """Work arrays of :func:`.stepper.substep_loop`, and the forces of the last accepted
    substep (``acc_*``)."""

    #: Prescribed displacement, velocity, acceleration [3, k]; applied offset [3, 2].
    pv: NDArray
    top: NDArray
    flow_vel: NDArray
    flow_acc: NDArray
    acc_f: NDArray
    acc_load: NDArray
    acc_cf: NDArray
    acc_cn: NDArray
    acc_ca: NDArray


class CompiledCall:
    """A compiled kernel called again and again with arguments of the same types.

    The first call goes through numba's dispatcher (which compiles, or loads from the cache,
    and types the arguments); later calls go straight to the overload it chose, which only
    unboxes them (5 µs instead of 21 µs for :func:`.stepper.substep_loop`'s bundles, a
    twentieth of a calm step). The caller keeps one per structure and makes a new one when
    the structure (and so any array's shape, dtype or the band's length) is rebuilt; every
    argument must keep its type from call to call, as the bundles built by the integrator
    and the twin do (floats as ``float``, counts as ``int``, arrays of fixed dtype).
    """

    def __init__(self, kernel: Any) -> None:
        self.kernel = kernel
        self._entry: Any = None
        self._arity = -1

    def __call__(self, *args: Any) -> Any:
        if self._entry is not None and len(args) == self._arity:
            return self._entry(*args)
        result = self.kernel(*args)
        signature = tuple(numba.typeof(a) for a in args)
        self._entry = self.kernel.overloads[signature].entry_point
        self._arity = len(args)
        return result
