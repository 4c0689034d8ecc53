"""The state-dependent force vector (Morison drag and inertia, contact) and its tangents.

:func:`forces_kernel` is the compiled evaluation the stepper calls every Newton iteration
(writing into work arrays, allocating nothing); :func:`evaluate` is its allocating wrapper for
everything else (initial states, snapshots, tests).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from ..case.schema import Case
from .assembly import Structure
from .bundles import Flow, ForceOut, Loads
from .contact import ContactResult, ContactUnits, contact_kernel, critical_damping
from .morison import drag_at
from .sections import annulus_gap


@dataclass(frozen=True)
class ForceModel:
    """Per-node constants of the nonlinear loads."""

    #: 1/2 rho C_d D_h x tributary length per riser node [kg/m].
    drag_coef: NDArray
    #: rho C_m A_h x tributary length per riser node [kg].
    inertia_coef: NDArray
    #: Contact units (None for the riser alone).
    contact: ContactUnits | None
    #: Translational dof indices per node [n, 2 or 4].
    translational: NDArray
    #: Length per node the riser load is divided by to report it per metre [m] (the riser's
    #: tributary length; at the housing nodes beyond the span, the node's tributary length).
    tributary: NDArray

    def loads(self) -> Loads:
        """The constants as the kernels take them (:class:`.bundles.Loads`); without contact
        units, zero stiffness and an infinite gap."""
        n = self.tributary.size
        tr = np.ascontiguousarray(self.translational, dtype=np.int64)
        if self.contact is None:
            z = np.zeros(n)
            return Loads(tr, self.drag_coef, self.inertia_coef, z, np.full(n, np.inf), z, 0.0,
                         1.0, 0.0, 0.0)
        c = self.contact
        k, g, d = c.arrays()
        return Loads(tr, self.drag_coef, self.inertia_coef, k, g, d, float(c.friction),
                     float(c.slip_velocity), float(c.surface_speed), float(c.smoothing))


@dataclass
class Forces:
    """Force vector f [ndof] and translational tangent blocks df/du, df/dv [n, m, m]."""

    vector: NDArray
    #: df/du blocks [n, m, m] (None in a time step's result, see :meth:`ForceWork.result`).
    d_disp: NDArray | None
    #: df/dv blocks [n, m, m] (None in a time step's result).
    d_vel: NDArray | None
    contact: ContactResult | None
    #: Distributed hydrodynamic load on the riser [n, 2] [N/m].
    riser_load: NDArray


def force_model(case: Case, structure: Structure) -> ForceModel:
    """Constants of the load model for ``case`` on ``structure``.

    Per node: drag 1/2 rho C_d D_h and inertia rho C_m pi/4 D_h^2 times the riser's
    tributary length (zero at the housing nodes beyond the riser span), with D_h the bare
    or buoyed hydrodynamic diameter weighted by the buoyed fraction of the tributary length
    (D_h^2 weighted for inertia); contact stiffness K x tributary length and the radial gap
    of the bore at that level (``ContactUnits.gap``, an array [n] in metres).
    """
    fl = case.fluids
    trib = structure.tributary
    r_trib = structure.riser_tributary
    f = structure.buoyed if structure.buoyed is not None else np.zeros(structure.nodes)
    d_bare = structure.riser.hydrodynamic_diameter or \
        (case.riser.hydrodynamic_diameter or case.riser.outer_diameter)
    d_buoy = structure.riser_buoyed.hydrodynamic_diameter or d_bare
    d_h = (1.0 - f) * d_bare + f * d_buoy
    d_h2 = (1.0 - f) * d_bare**2 + f * d_buoy**2
    drag = 0.5 * fl.seawater_density * fl.drag_coefficient * d_h * r_trib
    inertia = fl.seawater_density * fl.inertia_coefficient * math.pi / 4 * d_h2 * r_trib
    units = None
    if structure.pipes == 2:
        ds = case.drillstring
        cc = case.contact
        gap = structure.contact_gap if structure.contact_gap is not None else \
            np.full(structure.nodes, annulus_gap(case))
        stiffness = cc.stiffness * trib
        # effective mass of a unit: the two pipes' lumped masses in series (reduced mass)
        m_r = structure.riser.mass_per_length * trib
        m_d = structure.drillstring.mass_per_length * trib
        mass = np.where(trib > 0, m_r * m_d / np.maximum(m_r + m_d, 1e-300), 0.0)
        damping = cc.damping_ratio * critical_damping(stiffness, mass)
        units = ContactUnits(stiffness=stiffness, gap=gap, friction=cc.friction,
                             slip_velocity=cc.slip_velocity,
                             surface_speed=2 * math.pi * ds.rpm / 60 * ds.outer_diameter / 2,
                             smoothing=cc.smoothing, damping=damping)
    # the riser load is reported per metre of riser (housing nodes: per metre of tributary)
    per_metre = np.where(r_trib > 0, r_trib, trib)
    return ForceModel(drag, inertia, units, structure.translational(), per_metre)


@njit(cache=True, nogil=True)
def forces_kernel(loads: Loads, u: NDArray, v: NDArray, flow: Flow, out: ForceOut) -> int:
    """Force vector ``out.f`` [ndof] and per-node tangent blocks ``out.jd`` = df/du,
    ``out.jv`` = df/dv [n, m, m] at displacement u and velocity v, for the flow velocity and
    acceleration at the nodes [n, 2].

    Riser nodes carry relative-velocity Morison drag and inertia (``out.load`` [n, 2] gets the
    lumped hydrodynamic force [N]); with a drillstring (m = 4) the contact units act between
    the pipes (``out.rel_d``/``rel_v``: work arrays [n, 2]; ``out.c_*``: the contact outputs
    of :func:`contact.contact_kernel`). Returns the number of closed units.

    Only this kernel writes ``out``, and a unit's contact entries of ``jd`` and ``jv`` are
    nonzero only while it is closed, so they are cleared for the units closed at the call
    before (``out.c_active`` on entry), not for every unit: a quarter of the kernel's time.
    """
    tr = loads.tr
    drag_coef, inertia_coef = loads.drag_coef, loads.inertia_coef
    flow_vel, flow_acc = flow.vel, flow.acc
    f, jd, jv, load = out.f, out.jd, out.jv, out.load
    rel_d, rel_v = out.rel_d, out.rel_v
    c_force, c_normal, c_active, c_jd, c_jv = (out.c_force, out.c_normal, out.c_active,
                                               out.c_jd, out.c_jv)
    n = tr.shape[0]
    m = tr.shape[1]
    for i in range(f.shape[0]):
        f[i] = 0.0
    for p in range(n):
        if c_active[p]:
            for a in range(m):
                for b in range(m):
                    jd[p, a, b] = 0.0
                    jv[p, a, b] = 0.0
    for p in range(n):
        rx = tr[p, 0]
        ry = tr[p, 1]
        wx = flow_vel[p, 0] - v[rx]
        wy = flow_vel[p, 1] - v[ry]
        fx, fy, j00, j01, j11 = drag_at(drag_coef[p], wx, wy)
        lx = fx + inertia_coef[p] * flow_acc[p, 0]
        ly = fy + inertia_coef[p] * flow_acc[p, 1]
        load[p, 0] = lx
        load[p, 1] = ly
        f[rx] = lx
        f[ry] = ly
        jv[p, 0, 0] = -j00
        jv[p, 0, 1] = -j01
        jv[p, 1, 0] = -j01
        jv[p, 1, 1] = -j11
    if m < 4:
        return 0
    for p in range(n):
        rel_d[p, 0] = u[tr[p, 0]] - u[tr[p, 2]]
        rel_d[p, 1] = u[tr[p, 1]] - u[tr[p, 3]]
        rel_v[p, 0] = v[tr[p, 0]] - v[tr[p, 2]]
        rel_v[p, 1] = v[tr[p, 1]] - v[tr[p, 3]]
    closed = contact_kernel(loads.stiffness, loads.gap, loads.damping, loads.friction,
                            loads.slip_velocity, loads.surface_speed, loads.smoothing, rel_d,
                            rel_v, c_force, c_normal, c_active, c_jd, c_jv)
    if closed == 0:
        return 0
    for p in range(n):
        if not c_active[p]:
            continue
        fcx = c_force[p, 0]
        fcy = c_force[p, 1]
        f[tr[p, 0]] -= fcx
        f[tr[p, 1]] -= fcy
        f[tr[p, 2]] = fcx
        f[tr[p, 3]] = fcy
        # f_ds = F(d), f_riser = -F(d), d = u_riser - u_ds
        for a in range(2):
            for b in range(2):
                ad = c_jd[p, a, b]
                av = c_jv[p, a, b]
                jd[p, a, b] = -ad
                jd[p, a, 2 + b] = ad
                jd[p, 2 + a, b] = ad
                jd[p, 2 + a, 2 + b] = -ad
                jv[p, a, b] -= av
                jv[p, a, 2 + b] = av
                jv[p, 2 + a, b] = av
                jv[p, 2 + a, 2 + b] = -av
    return closed


class ForceWork:
    """Work and output arrays of :func:`forces_kernel` for one structure."""

    def __init__(self, model: ForceModel, ndof: int) -> None:
        n, m = model.translational.shape
        #: The load constants as the kernels take them.
        self.loads = model.loads()
        self.tr = self.loads.tr
        self.f = np.zeros(ndof)
        self.jd = np.zeros((n, m, m))
        self.jv = np.zeros((n, m, m))
        self.load = np.zeros((n, 2))
        self.rel_d = np.zeros((n, 2))
        self.rel_v = np.zeros((n, 2))
        self.c_force = np.zeros((n, 2))
        self.c_normal = np.zeros(n)
        self.c_active = np.zeros(n, dtype=np.bool_)
        self.c_jd = np.zeros((n, 2, 2))
        self.c_jv = np.zeros((n, 2, 2))
        #: The same arrays as the kernels take them.
        self.out = ForceOut(self.f, self.jd, self.jv, self.load, self.rel_d, self.rel_v,
                            self.c_force, self.c_normal, self.c_active, self.c_jd, self.c_jv)

    def run(self, u: NDArray, v: NDArray, flow_vel: NDArray, flow_acc: NDArray) -> int:
        """Evaluate into the work arrays; returns the number of closed contact units."""
        return forces_kernel(self.loads, u, v, Flow(np.ascontiguousarray(flow_vel, float),
                                                    np.ascontiguousarray(flow_acc, float)),
                             self.out)

    def result(self, model: ForceModel, tangents: bool = True) -> Forces:
        """A :class:`Forces` holding copies of the work arrays (the tangent blocks only with
        ``tangents``: a time step's result leaves them out, as nothing downstream reads them
        and copying them cost a tenth of the Python time of a step)."""
        res = None
        if model.contact is not None:
            res = ContactResult(self.c_force.copy(), self.c_normal.copy(),
                                self.c_active.copy(),
                                self.c_jd.copy() if tangents else None,
                                self.c_jv.copy() if tangents else None)
        load = self.load / model.tributary[:, None]
        return Forces(self.f.copy(), self.jd.copy() if tangents else None,
                      self.jv.copy() if tangents else None, res, load)


def evaluate(model: ForceModel, u: NDArray, v: NDArray, flow_vel: NDArray, flow_acc: NDArray,
             ndof: int) -> Forces:
    """Forces at displacement u and velocity v for flow velocity/acceleration [n, 2] at nodes."""
    work = ForceWork(model, ndof)
    work.run(np.ascontiguousarray(u, float), np.ascontiguousarray(v, float),
             flow_vel, flow_acc)
    return work.result(model)
