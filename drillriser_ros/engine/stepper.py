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

from numba import njit

from .environment import flow_kernel
from .integrator import CONVERGED, NON_FINITE, max_abs_difference, newton_kernel, predict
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


@njit(cache=True, nogil=True)
def substep_loop(
        # the integrator (HHTIntegrator.substep_arguments)
        kmp, kmi, kv_, mv_, bw, band, tr, tr_rev, free, presc, blk_mask, beta, gamma, alpha,
        ra0, ra1, newton_tol, max_it, refactor_ratio, on_contact_change, limit_steps, partial,
        drag_coef, inertia_coef, ck, cgap, cdamp, mu, v_eps, ss, sm, F3, piv3, st3, f3, act3,
        blk3, cT3, cTr3, keff3, r, du, tmp1, tmp2, u_try, u0b, base, lin, kdu, u_star, v_star,
        f, jd, jv, load, rel_d, rel_v, cf, cn, ca, cjd, cjv, out,
        # the twin
        contact, sb, pv, top, flow_vel, flow_acc, error_dofs, acc_f, acc_load, acc_cf, acc_cn,
        acc_ca, impulse, prev_normal, current, attenuation, wave_dx, wave_dy, omega,
        wave_height, ramp_time, vessel_amp, vessel_idx, bit_idx, bit_amp, bit_omega, bit_dx,
        bit_dy, target, vmax, amax, awave, clock, dt, n0, finest, units, err_tol, calm_time,
        calm_fraction, ires, fres) -> None:
    """Substeps of one step of ``dt`` [s] from position 0 (in ``units`` per step) with n0
    substeps, as the loop of :meth:`Twin.step` takes them, until the step is done or a fast
    Newton fails.

    State: ``sb`` [2, 4, ndof] holds (u, v, a, g) twice; ``ires[6]`` on entry says which is
    the state at the step's start, on return which is the last accepted one. The twin's
    clocks ``clock`` [8]: (t [s], wave phase [rad], ramp clock [s], applied offset x, y [m]
    and its rate x, y [m/s], calm time [s]), in and out. ``target`` [9]: the offset target's
    (sample time, position, velocity, acceleration, jerk) (:class:`vessel.TargetSample`).
    Per accepted substep the contact impulse (trapezoidal, from ``prev_normal``) adds into
    ``impulse`` and the forces are kept in ``acc_*``.

    ``ires`` out: (position reached, n, accepted substeps, Newton iterations, status
    (:data:`DONE` or :data:`NEWTON_FAILED`), iterations of the last accepted substep, the
    state index); ``fres``: (largest error estimate [m], the last accepted substep's residual
    / load scale).
    """
    c = ires[6]
    t, phase, elapsed = clock[0], clock[1], clock[2]
    ox, oy, orx, ory, calm = clock[3], clock[4], clock[5], clock[6], clock[7]
    t0, tx, ty, tvx, tvy = target[0], target[1], target[2], target[3], target[4]
    tax, tay, tjx, tjy = target[5], target[6], target[7], target[8]
    cbeta = abs(beta - 1.0 / 6.0)
    pos = 0
    n = n0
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
        px, py, vx, vy, ax, ay = follow_kernel(ox, oy, orx, ory, t0, tx, ty, tvx, tvy, tax,
                                               tay, tjx, tjy, t, h, vmax, amax, awave)
        top[0, 0], top[0, 1] = px, py
        top[1, 0], top[1, 1] = vx, vy
        top[2, 0], top[2, 1] = ax, ay
        phase1 = phase + omega * h
        t1 = t + h
        el1 = elapsed + h
        # the prescribed motion at t1 (Twin._prescribed)
        wx, wv, wa = ramped_sine(vessel_amp, omega, phase1, el1, ramp_time) \
            if vessel_amp != 0.0 else (0.0, 0.0, 0.0)
        bx, bv, ba = ramped_sine(bit_amp, bit_omega, bit_omega * t1, el1, ramp_time) \
            if bit_idx.shape[0] > 0 else (0.0, 0.0, 0.0)
        fill_prescribed(pv, vessel_idx, top, wx, wv, wa, wave_dx, wave_dy, bit_idx, bx, bv,
                         ba, bit_dx, bit_dy)
        # the flow at t1 (Twin._flow_fn and SeaField.flow)
        scale = ramp(elapsed + t1 - t, ramp_time)
        ph = phase + omega * (t1 - t)
        amp_u = omega * wave_height / 2 * scale
        flow_kernel(current, attenuation, wave_dx, wave_dy, amp_u * math.cos(ph),
                     -amp_u * omega * math.sin(ph), flow_vel, flow_acc)
        # the step (HHTIntegrator.step)
        src = sb[c]
        dst = sb[1 - c]
        predict(src[0], src[1], src[2], h, beta, gamma, presc, pv[0], u_star, v_star, dst[0])
        code = newton_kernel(
            kmp, kmi, kv_, mv_, keff3[k], cT3[k], cTr3[k], bw, band, tr, tr_rev, free, presc,
            blk_mask, u_star, v_star, src[3], pv[1], pv[2], True, 1.0 / (beta * h * h),
            gamma * h, 1.0 + alpha, alpha, ra0, ra1, gamma / (beta * h), drag_coef,
            inertia_coef, ck, cgap, cdamp, mu, v_eps, ss, sm, flow_vel, flow_acc, newton_tol,
            max_it, False, refactor_ratio, on_contact_change, limit_steps, partial, F3[k],
            piv3[k], st3[k], f3[k], act3[k], blk3[k], dst[0], dst[1], dst[2], dst[3], r, du,
            tmp1, tmp2, u_try, u0b, base, lin, kdu, f, jd, jv, load, rel_d, rel_v, cf, cn, ca,
            cjd, cjv, out)
        if code == NON_FINITE:
            st3[k, 0] = 0
        finite = True
        if code == CONVERGED:
            total = 0.0
            for i in range(dst.shape[1]):
                total += dst[0, i]
            finite = math.isfinite(total)
        if code != CONVERGED or not finite:
            status = NEWTON_FAILED
            break
        its = int(out[0])
        err = cbeta * h * h * max_abs_difference(dst[2], src[2], error_dofs)
        iterations += its
        if err_tol > 0 and err > err_tol and n < finest:
            n *= 2  # undone: taken again as two of half the length
            calm = 0.0
            continue
        # accepted
        if contact:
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
        last_rel = out[1]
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
