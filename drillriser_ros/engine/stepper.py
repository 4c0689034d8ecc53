"""The substeps of one twin step in one compiled call (the fast path of :meth:`Twin.step`).

:meth:`Twin.step` takes a step as substeps of dt / n, n a power of two adapted to the local
error estimate (docs/model.md, "Adaptive substeps"). Each substep used to cost ~60 µs of
Python around its Newton kernel (the vessel follower, the prescribed support motion, the flow
at the nodes, the predictor, the error estimate, the contact impulse, six kernel dispatches):
15 % of the time where the drillstring rattles and the error estimate asks for 5-16 substeps
per step. :func:`substep_loop` runs that loop — the same operations in the same order, so the
same numbers to the last bit — for every substep whose fast (modified) Newton converges. At
the first one that does not, it stops with the state of the last accepted substep, and the
Python loop of :meth:`Twin.step` goes on from there with robust Newton and halvings, as it
always did. No ROS, file or plotting imports (``drillriser_ros/model`` is physics only).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from .bundles import (
    Excitation,
    Factors,
    Flow,
    FollowerLimits,
    ForceOut,
    Interface,
    IterationMatrix,
    Loads,
    LoopState,
    LoopWork,
    Matrices,
    NewtonOptions,
    NewtonWork,
    Predictor,
    Scheme,
    Sea,
    Slots,
    StepControl,
    Target,
    Unknowns,
)
from .environment import flow_kernel
from .integrator import (
    CONVERGED,
    NON_FINITE,
    coefficients,
    max_abs_difference,
    newton_kernel,
    predict,
)
from .vessel import follow_kernel
from .waves import ramp

#: :func:`substep_loop` status: every substep of the step done.
DONE = 0
#: :func:`substep_loop` status: the fast Newton of a substep failed (the Python loop takes
#: it again with robust Newton).
NEWTON_FAILED = 1


@njit(cache=True, nogil=True)
def ramped_sine(amplitude: float, omega: float, phase: float, elapsed: float,
                ramp_time: float) -> tuple[float, float, float]:
    """x = A r(t) sin(phase) with the cosine ramp r, and its first two time derivatives.

    ``omega`` [rad/s] is d(phase)/dt; ``elapsed`` [s] the ramp clock. (The vessel's wave
    motion and the drill-bit excitation, in the Python and the compiled substep loop.)
    """
    if amplitude == 0.0:
        return 0.0, 0.0, 0.0
    sn, cs = math.sin(phase), math.cos(phase)
    if ramp_time > 0 and elapsed < ramp_time:
        q = math.pi / ramp_time
        r = 0.5 * (1 - math.cos(q * elapsed)) if elapsed > 0 else 0.0
        r1 = 0.5 * q * math.sin(q * elapsed) if elapsed > 0 else 0.0
        r2 = 0.5 * q * q * math.cos(q * elapsed) if elapsed > 0 else 0.0
    else:
        r, r1, r2 = 1.0, 0.0, 0.0
    x = amplitude * r * sn
    v = amplitude * (r1 * sn + r * omega * cs)
    a = amplitude * (r2 * sn + 2 * r1 * omega * cs - r * omega * omega * sn)
    return x, v, a


@njit(cache=True, nogil=True)
def fill_prescribed(out, vessel_idx, top, wx, wv, wa, dx, dy, bit_idx, bx, bv, ba, ex,
                     ey) -> None:
    """Fill ``out`` [3, m] (displacement, velocity, acceleration of the prescribed dofs): zero,
    then at the positions ``vessel_idx`` [k, 2] (x, y) the applied offset ``top`` [3, 2] plus
    the vessel's wave motion (wx, wv, wa) along the wave direction (dx, dy), and at
    ``bit_idx`` the drill-bit motion (bx, bv, ba) along (ex, ey)."""
    for q in range(3):
        for j in range(out.shape[1]):
            out[q, j] = 0.0
    w = (wx, wv, wa)
    b = (bx, bv, ba)
    for q in range(3):
        px = top[q, 0] + w[q] * dx
        py = top[q, 1] + w[q] * dy
        for k in range(vessel_idx.shape[0]):
            out[q, vessel_idx[k, 0]] = px
            out[q, vessel_idx[k, 1]] = py
        for k in range(bit_idx.shape[0]):
            out[q, bit_idx[k, 0]] = b[q] * ex
            out[q, bit_idx[k, 1]] = b[q] * ey


def loop_arrays(structure_ndof: int, n_prescribed: int, n_units: int
                ) -> tuple[LoopWork, tuple[NDArray, NDArray, NDArray, NDArray, NDArray]]:
    """The work arrays of :func:`substep_loop` (:class:`.bundles.LoopWork`) and its state
    buffers (``sb`` [2, 4, ndof], ``clock`` [8], ``target`` [9], ``ires`` [7], ``fres`` [2];
    see :class:`.bundles.LoopState`) for a structure of ``structure_ndof`` dofs,
    ``n_prescribed`` prescribed dofs and ``n_units`` node levels."""
    work = LoopWork(np.zeros((3, n_prescribed)), np.zeros((3, 2)), np.zeros((n_units, 2)),
                    np.zeros((n_units, 2)), np.zeros(structure_ndof), np.zeros((n_units, 2)),
                    np.zeros((n_units, 2)), np.zeros(n_units), np.zeros(n_units, dtype=np.bool_))
    buffers = (np.zeros((2, 4, structure_ndof)), np.zeros(8), np.zeros(9),
               np.zeros(7, np.int64), np.zeros(2))
    return work, buffers


@njit(cache=True, nogil=True)
def fill_interface(out, iface: Interface, t: float) -> None:
    """Set the interface dofs of ``out`` [3, m] at time t [s] (see :class:`.bundles.Interface`):
    the cubic Hermite interpolant of the end displacements and velocities, its derivative,
    and the accelerations interpolated linearly."""
    T = iface.dt
    s = (t - iface.t0) / T
    s2 = s * s
    s3 = s2 * s
    h00 = 2.0 * s3 - 3.0 * s2 + 1.0
    h10 = s3 - 2.0 * s2 + s
    h01 = -2.0 * s3 + 3.0 * s2
    h11 = s3 - s2
    d00 = (6.0 * s2 - 6.0 * s) / T
    d10 = 3.0 * s2 - 4.0 * s + 1.0
    d01 = (-6.0 * s2 + 6.0 * s) / T
    d11 = 3.0 * s2 - 2.0 * s
    for j in range(iface.idx.shape[0]):
        q = iface.idx[j]
        u0, v0, u1, v1 = iface.u0[j], iface.v0[j], iface.u1[j], iface.v1[j]
        out[0, q] = h00 * u0 + h10 * T * v0 + h01 * u1 + h11 * T * v1
        out[1, q] = d00 * u0 + d10 * v0 + d01 * u1 + d11 * v1
        out[2, q] = (1.0 - s) * iface.a0[j] + s * iface.a1[j]


@njit(cache=True, nogil=True)
def substep_loop(mat: Matrices, loads: Loads, scheme: Scheme, opts: NewtonOptions,
                 slots: Slots, work: NewtonWork, fo: ForceOut, sea: Sea, motion: Excitation,
                 limits: FollowerLimits, control: StepControl, state: LoopState,
                 lw: LoopWork, iface: Interface) -> None:
    """Substeps of one step of ``control.dt`` [s] from position 0 (in ``control.units`` per
    step) with ``control.n0`` substeps, as the loop of :meth:`Twin.step` takes them, until the
    step is done or a fast Newton fails.

    The first seven arguments are the integrator's (:meth:`HHTIntegrator.substep_arguments`),
    the rest the twin's. State: ``state.sb`` [2, 4, ndof] holds (u, v, a, g) twice;
    ``state.ires[6]`` on entry says which is the state at the step's start, on return which
    is the last accepted one. The twin's clocks ``state.clock`` [8]: (t [s], wave phase
    [rad], ramp clock [s], applied offset x, y [m] and its rate x, y [m/s], calm time [s]), in
    and out. ``state.target`` [9]: the offset target (:class:`.bundles.Target`). Per accepted
    substep the contact impulse (trapezoidal, from ``state.prev_normal``) adds into
    ``state.impulse`` and the forces are kept in ``lw.acc_*``.

    ``state.ires`` out: (position reached, n, accepted substeps, Newton iterations, status
    (:data:`DONE` or :data:`NEWTON_FAILED`), iterations of the last accepted substep, the
    state index); ``state.fres``: (largest error estimate [m], the last accepted substep's
    residual / load scale).

    ``iface``: prescribed dofs that follow another solution (:class:`.bundles.Interface`;
    empty for the whole structure), set after the support motion at every substep.
    """
    sb, clock, target, ires, fres = state.sb, state.clock, state.target, state.ires, state.fres
    impulse, prev_normal = state.impulse, state.prev_normal
    pv, top, flow_vel, flow_acc = lw.pv, lw.top, lw.flow_vel, lw.flow_acc
    acc_f, acc_load, acc_cf, acc_cn, acc_ca = lw.acc_f, lw.acc_load, lw.acc_cf, lw.acc_cn, \
        lw.acc_ca
    f, load, cf, cn, ca = fo.f, fo.load, fo.c_force, fo.c_normal, fo.c_active
    beta, gamma = scheme.beta, scheme.gamma
    omega, ramp_time = sea.omega, sea.ramp_time
    dt, units, finest = control.dt, control.units, control.finest
    err_tol, calm_time, calm_fraction = control.err_tol, control.calm_time, control.calm_fraction
    flow = Flow(flow_vel, flow_acc)
    goal = Target(target[0], target[1], target[2], target[3], target[4], target[5],
                  target[6], target[7], target[8])
    c = ires[6]
    t, phase, elapsed = clock[0], clock[1], clock[2]
    ox, oy, orx, ory, calm = clock[3], clock[4], clock[5], clock[6], clock[7]
    cbeta = abs(beta - 1.0 / 6.0)
    pos = 0
    n = control.n0
    count = 0
    iterations = 0
    worst = 0.0
    last_its = 0
    last_rel = 0.0
    status = DONE
    while pos < units:
        span = units // n
        h = dt / n
        k = 0
        while (1 << k) < n:
            k += 1
        # the vessel follower (vessel.follow)
        px, py, vx, vy, ax, ay = follow_kernel(ox, oy, orx, ory, goal, t, h, limits)
        top[0, 0], top[0, 1] = px, py
        top[1, 0], top[1, 1] = vx, vy
        top[2, 0], top[2, 1] = ax, ay
        phase1 = phase + omega * h
        t1 = t + h
        el1 = elapsed + h
        # the prescribed motion at t1 (TwinInputs.prescribed)
        wx, wv, wa = ramped_sine(motion.vessel_amp, omega, phase1, el1, ramp_time) \
            if motion.vessel_amp != 0.0 else (0.0, 0.0, 0.0)
        bit_omega = motion.bit_omega
        bx, bv, ba = ramped_sine(motion.bit_amp, bit_omega, bit_omega * t1, el1, ramp_time) \
            if motion.bit_idx.shape[0] > 0 else (0.0, 0.0, 0.0)
        fill_prescribed(pv, motion.vessel_idx, top, wx, wv, wa, sea.wave_dx, sea.wave_dy,
                        motion.bit_idx, bx, bv, ba, motion.bit_dx, motion.bit_dy)
        if iface.idx.shape[0] > 0:
            fill_interface(pv, iface, t1)
        # the flow at t1 (TwinInputs.flow_fn and SeaField.flow)
        scale = ramp(elapsed + t1 - t, ramp_time)
        ph = phase + omega * (t1 - t)
        amp_u = omega * sea.wave_height / 2 * scale
        flow_kernel(sea.current, sea.attenuation, sea.wave_dx, sea.wave_dy,
                    amp_u * math.cos(ph), -amp_u * omega * math.sin(ph), flow_vel, flow_acc)
        # the step (HHTIntegrator.step)
        src = sb[c]
        dst = sb[1 - c]
        predict(src[0], src[1], src[2], h, beta, gamma, mat.presc, pv[0], work.u_star,
                work.v_star, dst[0])
        code = newton_kernel(
            mat, loads, flow, coefficients(scheme, h), opts, False,
            Factors(slots.factors[k], slots.pivots[k], slots.lu_state[k], slots.lu_scales[k],
                    slots.lu_active[k], slots.lu_blocks[k], slots.factors_rev[k],
                    slots.schur[k]),
            IterationMatrix(slots.keff[k], slots.band[k], slots.band_rev[k]),
            Predictor(work.u_star, work.v_star, src[3], pv[1], pv[2], True),
            Unknowns(dst[0], dst[1], dst[2], dst[3]), work, fo)
        if code == NON_FINITE:
            slots.lu_state[k, 0] = 0
        finite = True
        if code == CONVERGED:
            total = 0.0
            for i in range(dst.shape[1]):
                total += dst[0, i]
            finite = math.isfinite(total)
        if code != CONVERGED or not finite:
            status = NEWTON_FAILED
            break
        its = int(work.out[0])
        err = cbeta * h * h * max_abs_difference(dst[2], src[2], control.error_dofs)
        iterations += its
        if err_tol > 0 and err > err_tol and n < finest:
            n *= 2  # undone: taken again as two of half the length
            calm = 0.0
            continue
        # accepted
        if control.contact:
            half = 0.5 * h
            for p in range(impulse.shape[0]):
                impulse[p] = impulse[p] + half * (prev_normal[p] + cn[p])
                prev_normal[p] = cn[p]
        for i in range(f.shape[0]):
            acc_f[i] = f[i]
        for p in range(load.shape[0]):
            acc_load[p, 0] = load[p, 0]
            acc_load[p, 1] = load[p, 1]
            acc_cf[p, 0] = cf[p, 0]
            acc_cf[p, 1] = cf[p, 1]
            acc_cn[p] = cn[p]
            acc_ca[p] = ca[p]
        c = 1 - c
        t, phase, elapsed = t1, phase1, el1
        ox, oy, orx, ory = px, py, vx, vy
        pos += span
        count += 1
        if err > worst:
            worst = err
        last_its = its
        last_rel = work.out[1]
        if err_tol > 0 and n > 1 and err < calm_fraction * err_tol:
            calm += dt / n
            if calm >= calm_time and pos % (2 * span) == 0:
                n //= 2
                calm = 0.0
        else:
            calm = 0.0
    clock[0], clock[1], clock[2] = t, phase, elapsed
    clock[3], clock[4], clock[5], clock[6], clock[7] = ox, oy, orx, ory, calm
    ires[0], ires[1], ires[2], ires[3] = pos, n, count, iterations
    ires[4], ires[5], ires[6] = status, last_its, c
    fres[0], fres[1] = worst, last_rel
