"""Modal analysis: natural frequencies and mode shapes about the static equilibrium.

K phi = omega^2 M phi on the free dofs, with M including contents and added mass. For the
coupled system the closed contact units of the static state enter as their normal tangent
stiffness (friction, being non-conservative, is left out); with the drillstring disabled the
riser alone is analysed. Both lateral planes are modelled, so every bending mode appears as a
pair (x and y) of equal frequency unless contact or offset breaks the symmetry.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.typing import NDArray

from ..case.schema import Case
from .assembly import DISP, DRILLSTRING, RISER, X, Y
from .twin import Twin


@dataclass(frozen=True)
class Modes:
    """Natural modes, sorted by frequency."""

    #: Natural frequencies [Hz].
    frequency: NDArray
    #: Node heights [m].
    z: NDArray
    #: Mode shapes: riser and drillstring lateral displacement (x, y) per node,
    #: [modes, n, 2] each, normalised to unit maximum displacement.
    riser_shape: NDArray
    drillstring_shape: NDArray | None
    #: Fraction of modal kinetic energy in the riser [-] per mode.
    riser_energy_fraction: NDArray

    @property
    def period(self) -> NDArray:
        """Natural periods [s]."""
        return 1.0 / self.frequency

    @property
    def dominant_pipe(self) -> list[str]:
        """'riser' or 'drillstring' per mode, by modal kinetic energy."""
        return ["riser" if f >= 0.5 else "drillstring" for f in self.riser_energy_fraction]


def modal_analysis(case: Case, count: int = 20, twin: Twin | None = None,
                   include_contact: bool = True) -> Modes:
    """The ``count`` lowest modes of ``case`` linearised about its static equilibrium."""
    if count < 1:
        raise ValueError(f"mode count must be >= 1, got {count}")
    twin = Twin(case, start_static=True) if twin is None else twin
    s = twin.structure
    k = s.stiffness.tolil(copy=True)
    if include_contact and s.pipes == 2 and twin.last_forces is not None and \
            twin.last_forces.contact is not None:
        res = twin.last_forces.contact
        tr = s.translational()
        for i in np.nonzero(res.active)[0]:
            a_sym = _normal_tangent(twin, i)
            idx = tr[i]
            blk = np.block([[a_sym, -a_sym], [-a_sym, a_sym]])
            for p in range(4):
                for q in range(4):
                    k[idx[p], idx[q]] += blk[p, q]
    kf = sp.csr_matrix(k)[s.free][:, s.free]
    mf = s.mass[s.free][:, s.free]
    nfree = kf.shape[0]
    count = min(count, nfree - 2)
    # a fixed start vector: ARPACK's default is random, so repeated analyses (a replay run
    # twice) would differ in the last digits
    v0 = np.random.default_rng(0).standard_normal(nfree)
    vals, vecs = spla.eigsh(kf.tocsc(), k=count, M=mf.tocsc(), sigma=0.0, which="LM", v0=v0)
    order = np.argsort(vals)
    vals, vecs = vals[order], vecs[:, order]
    freq = np.sqrt(np.maximum(vals, 0.0)) / (2 * math.pi)
    full = np.zeros((s.ndof, count))
    full[s.free] = vecs

    def shape(pipe: int) -> NDArray:
        return np.stack([full[s.dof(pipe, X, DISP)], full[s.dof(pipe, Y, DISP)]], -1
                        ).transpose(1, 0, 2)
    rs = shape(RISER)
    ds = shape(DRILLSTRING) if s.pipes == 2 else None
    # modal kinetic energy split via the mass matrix restricted to each pipe's dofs
    riser_mask = np.zeros(s.ndof, bool)
    riser_mask[np.arange(s.ndof) % s.dofs_per_node < 4] = True
    m = s.mass
    frac = np.zeros(count)
    for j in range(count):
        phi = full[:, j]
        pr = np.where(riser_mask, phi, 0.0)
        total = phi @ (m @ phi)
        frac[j] = (pr @ (m @ pr)) / total if total > 0 else 1.0
    scale = np.maximum(np.abs(rs).max(axis=(1, 2)), 0.0)
    if ds is not None:
        scale = np.maximum(scale, np.abs(ds).max(axis=(1, 2)))
    scale[scale == 0] = 1.0
    rs = rs / scale[:, None, None]
    if ds is not None:
        ds = ds / scale[:, None, None]
    return Modes(freq, s.z.copy(), rs, ds, frac)


def _normal_tangent(twin: Twin, i: int) -> NDArray:
    """Friction-free contact tangent K n n^T + (N / delta) t t^T of unit i [2, 2], with N the
    normal force the force model carries in the state (so the unit's own gap, a flex-joint
    bore's included, and the rounded switch are those of the dynamics)."""
    s = twin.structure
    u = twin.state.u
    tr = s.translational()[i]
    d = u[tr[0:2]] - u[tr[2:4]]
    delta = float(np.hypot(*d))
    nvec = d / delta
    tvec = np.array([-nvec[1], nvec[0]])
    kk = twin.forces_model.contact.stiffness[i]
    assert twin.last_forces is not None and twin.last_forces.contact is not None
    nf = float(twin.last_forces.contact.normal[i])
    return kk * np.outer(nvec, nvec) + nf / delta * np.outer(tvec, tvec)
