"""Plain numpy formulas the compiled kernels must equal (kept in the tests, not the package).

Each function computes, vectorised over nodes, what a numba kernel of drillriser_ros.engine
computes in loops: the kernels are checked against these to round-off.
"""

from __future__ import annotations

import numpy as np


def drag(coef: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """f = coef |w| w and df/dw = coef (|w| I + w w^T / |w|)."""
    speed = np.hypot(w[:, 0], w[:, 1])
    f = (coef * speed)[:, None] * w
    outer = w[:, :, None] * w[:, None, :]
    with np.errstate(invalid="ignore", divide="ignore"):
        jac = coef[:, None, None] * (speed[:, None, None] * np.eye(2)
                                     + np.where(speed[:, None, None] > 0,
                                                outer / speed[:, None, None], 0.0))
    return f, jac


def contact(k, gap, c, mu, v_eps, surface_speed, sm, d, d_dot):
    """Spring (rounded switch) + dashpot normal force, regularised friction; see contact.py."""
    n_units = d.shape[0]
    delta = np.hypot(d[:, 0], d[:, 1])
    on = delta > gap - sm if sm > 0 else delta >= gap
    dl = np.where(delta > 0, delta, 1.0)
    n = d / dl[:, None]
    t = np.column_stack([-n[:, 1], n[:, 0]])
    pen = delta - gap
    if sm > 0:
        q = np.clip(pen + sm, 0.0, None)
        ramp = pen < sm
        ns = np.where(ramp, k * q * q / (4 * sm), k * pen)
        ks = np.where(ramp, k * q / (2 * sm), k)
        sw = np.where(ramp, q / (2 * sm), 1.0)
        dsw = np.where(ramp, 1.0 / (2 * sm), 0.0)
    else:
        ns, ks, sw, dsw = k * pen, k * np.ones_like(pen), np.ones_like(pen), np.zeros_like(pen)
    pd = np.einsum("ij,ij->i", n, d_dot)
    td = np.einsum("ij,ij->i", t, d_dot)
    nf = ns + c * sw * pd
    on &= nf > 0
    vs = -td - surface_speed
    r = np.sqrt(vs * vs + v_eps * v_eps)
    phi, dphi = vs / r, v_eps * v_eps / r**3
    force = nf[:, None] * n - (mu * nf * phi)[:, None] * t
    # dN/dd = gn n + gt t, dN/dd_dot = hn n
    grad_n = (ks + c * dsw * pd)[:, None] * n + (c * sw * td / dl)[:, None] * t
    dvs_dd = (pd / dl)[:, None] * t
    a = n - (mu * phi)[:, None] * t
    tt = t[:, :, None] * t[:, None, :]
    nt = n[:, :, None] * t[:, None, :]
    jd = (a[:, :, None] * grad_n[:, None, :] + (nf / dl)[:, None, None] * tt
          - (mu * nf * dphi)[:, None, None] * t[:, :, None] * dvs_dd[:, None, :]
          + (mu * nf * phi / dl)[:, None, None] * nt)
    jv = (c * sw)[:, None, None] * a[:, :, None] * n[:, None, :] + \
        (mu * nf * dphi)[:, None, None] * tt
    off = ~on
    force[off] = 0.0
    nf = np.where(on, nf, 0.0)
    jd[off] = 0.0
    jv[off] = 0.0
    assert force.shape == (n_units, 2)
    return force, nf, on, jd, jv


def forces(model, u, v, flow_vel, flow_acc, ndof):
    """Force vector and per-node blocks of forces.evaluate, assembled with numpy."""
    tr = model.translational
    n, m = tr.shape
    f = np.zeros(ndof)
    jd = np.zeros((n, m, m))
    jv = np.zeros((n, m, m))
    w = flow_vel - v[tr[:, 0:2]]
    fd, dfdw = drag(model.drag_coef, w)
    load = fd + model.inertia_coef[:, None] * flow_acc
    f[tr[:, 0]] = load[:, 0]
    f[tr[:, 1]] = load[:, 1]
    jv[:, 0:2, 0:2] = -dfdw
    if model.contact is not None:
        k, g, c = model.contact.arrays()
        cc = model.contact
        d = u[tr[:, 0:2]] - u[tr[:, 2:4]]
        dd = v[tr[:, 0:2]] - v[tr[:, 2:4]]
        fc, _, _, a, b = contact(k, g, c, cc.friction, cc.slip_velocity, cc.surface_speed,
                                 cc.smoothing, d, dd)
        f[tr[:, 0]] -= fc[:, 0]
        f[tr[:, 1]] -= fc[:, 1]
        f[tr[:, 2]] = fc[:, 0]
        f[tr[:, 3]] = fc[:, 1]
        jd[:, 0:2, 0:2] = -a
        jd[:, 0:2, 2:4] = a
        jd[:, 2:4, 0:2] = a
        jd[:, 2:4, 2:4] = -a
        jv[:, 0:2, 0:2] -= b
        jv[:, 0:2, 2:4] = b
        jv[:, 2:4, 0:2] = b
        jv[:, 2:4, 2:4] = -b
    return f, jd, jv, load


def hht_residual(K, M, f, u, v, a, g_n, alpha, a0, a1, free):
    """r = M (a + (1 + alpha) a0 v) + (1 + alpha) (K (u + a1 v) - f) - alpha g_n, free dofs."""
    op = 1.0 + alpha
    r = M @ (a + op * a0 * v) + op * (K @ (u + a1 * v) - f) - alpha * g_n
    r[~free] = 0.0
    return r


def nodal_derivatives(w: np.ndarray, th: np.ndarray, z: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Second and third derivative of the Hermite interpolant at the nodes.

    Interior values are the average of the two adjacent elements' end values.
    """
    h = np.diff(z)
    w1, w2, t1, t2 = w[:-1], w[1:], h * th[:-1], h * th[1:]
    # Hermite second derivative at xi = 0 and 1 and (constant) third derivative
    k0 = (6.0 * (w2 - w1) - 4.0 * t1 - 2.0 * t2) / h**2
    k1 = (6.0 * (w1 - w2) + 2.0 * t1 + 4.0 * t2) / h**2
    d3 = (12.0 * (w1 - w2) + 6.0 * (t1 + t2)) / h**3
    curv = np.zeros_like(z)
    third = np.zeros_like(z)
    curv[:-1] += k0
    curv[1:] += k1
    curv[1:-1] *= 0.5
    third[:-1] += d3
    third[1:] += d3
    third[1:-1] *= 0.5
    return curv, third


def von_mises_outer(axial, bending, p_in, p_out, r_in, r_out):
    """Largest von Mises stress on the outer fibre (both sides of the bending axis): axial
    stress = axial +/- bending, Lame's hoop stress at r_out, radial stress -p_out (the numpy
    form of postpro.von_mises_kernel)."""
    ri2, ro2 = r_in**2, r_out**2
    hoop = (2 * p_in * ri2 - p_out * (ro2 + ri2)) / (ro2 - ri2)
    radial = -p_out
    out = np.zeros_like(axial)
    for sign in (1.0, -1.0):
        sz = axial + sign * bending
        vm = np.sqrt(0.5 * ((sz - hoop) ** 2 + (hoop - radial) ** 2 + (radial - sz) ** 2))
        out = np.maximum(out, vm)
    return out
