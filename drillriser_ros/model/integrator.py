"""Implicit time integration: HHT-alpha (Newmark average acceleration at alpha = 0) with Newton.

Equation of motion with Rayleigh damping C = a0 M + a1 K and state-dependent loads f(u, v, t):
    M a_{n+1} + (1 + alpha) g_{n+1} - alpha g_n = 0,   g = C v + K u - f(u, v, t),
with beta = (1 - alpha)^2 / 4 and gamma = 1/2 - alpha. Newton iterates on u_{n+1} with the
consistent tangent (drag and contact blocks included); prescribed dofs are eliminated by
zeroing their rows and columns. The constant part of the iteration matrix is kept in LAPACK
band storage so each Newton iteration costs one banded LU (half bandwidth dofs_per_node + 1).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.linalg.lapack import dgbtrf, dgbtrs

from .assembly import Structure, block_band_index, constrain_band, to_band
from .forces import ForceModel, Forces, evaluate


@dataclass(frozen=True)
class State:
    """Time-step state of the discretised structure (small and copyable)."""

    #: Time [s].
    t: float
    #: Displacements and slopes [m, -].
    u: NDArray
    #: Velocities [m/s, 1/s].
    v: NDArray
    #: Accelerations [m/s^2, 1/s^2].
    a: NDArray
    #: History vector g_n = C v + K u - f at time t [N] (HHT-alpha needs it).
    g: NDArray

    def copy(self) -> State:
        """A deep copy (arrays copied)."""
        return State(self.t, self.u.copy(), self.v.copy(), self.a.copy(), self.g.copy())


@dataclass(frozen=True)
class StepInfo:
    """What one step did."""

    converged: bool
    iterations: int
    residual: float
    forces: Forces


class StepFailed(RuntimeError):
    """Newton did not converge or produced non-finite values."""


def rayleigh_coefficients(ratio: float, f_low: float, f_high: float) -> tuple[float, float]:
    """(a0 [1/s], a1 [s]) giving damping ``ratio`` at the two frequencies [Hz]."""
    w1, w2 = 2 * math.pi * f_low, 2 * math.pi * f_high
    return 2 * ratio * w1 * w2 / (w1 + w2), 2 * ratio / (w1 + w2)


FlowFn = Callable[[float], tuple[NDArray, NDArray]]


class HHTIntegrator:
    """HHT-alpha / Newmark stepping of one structure with one force model."""

    def __init__(self, structure: Structure, model: ForceModel, rayleigh: tuple[float, float],
                 alpha: float = 0.0, tolerance: float = 1e-8, max_iterations: int = 30) -> None:
        if not -1.0 / 3.0 - 1e-12 <= alpha <= 0.0:
            raise ValueError(f"HHT alpha must lie in [-1/3, 0], got {alpha}")
        self.s = structure
        self.model = model
        self.a0, self.a1 = rayleigh
        self.alpha = alpha
        self.beta = (1 - alpha) ** 2 / 4
        self.gamma = 0.5 - alpha
        self.tolerance = tolerance
        self.max_iterations = max_iterations
        self.K = structure.stiffness
        self.M = structure.mass
        bw = structure.bandwidth
        self._bw = bw
        self._k_band = to_band(self.K, bw)
        self._m_band = to_band(self.M, bw)
        br, bc = block_band_index(structure)
        self._br = br.ravel()
        self._bc = bc.ravel()
        tr = structure.translational()
        fr = structure.free[tr]
        self._block_mask = (fr[:, :, None] & fr[:, None, :]).astype(float)
        self._cache: dict[float, NDArray] = {}
        self._lu: NDArray | None = None
        self._piv: NDArray | None = None
        self._lu_dt = 0.0
        self._lu_active: NDArray | None = None
        #: Refactor when an iteration reduces the residual by less than this factor.
        self.refactor_ratio = 0.1
        #: Refactor at the start of a step whenever the set of closed contact units changed.
        self.refactor_on_contact_change = structure.pipes == 2 and model.contact is not None \
            and model.contact.smoothing == 0.0
        #: Number of LU factorisations so far (for benchmarks).
        self.factorizations = 0
        scale = np.abs(self.K.diagonal()).max()
        self._ref = float(scale)

    def _constant_band(self, dt: float) -> NDArray:
        ab = self._cache.get(dt)
        if ab is None:
            cv = self.gamma / (self.beta * dt)
            cm = 1.0 / (self.beta * dt * dt)
            op = 1.0 + self.alpha
            ab = op * (1 + cv * self.a1) * self._k_band + (cm + op * cv * self.a0) * self._m_band
            constrain_band(ab, self.s.prescribed, self._bw)
            if len(self._cache) > 8:
                self._cache.clear()
            self._cache[dt] = ab
        return ab

    def history(self, u: NDArray, v: NDArray, f: NDArray) -> NDArray:
        """g = C v + K u - f."""
        return self.a0 * (self.M @ v) + self.K @ (u + self.a1 * v) - f

    def initial_state(self, t: float, u: NDArray, flow: FlowFn) -> State:
        """A state at rest in shape u (velocity 0, acceleration from equilibrium not needed)."""
        v = np.zeros_like(u)
        fv, fa = flow(t)
        f = evaluate(self.model, u, v, fv, fa, self.s.ndof)
        return State(t, u.copy(), v, np.zeros_like(u), self.history(u, v, f.vector))

    def step(self, state: State, dt: float,
             prescribed: NDArray | tuple[NDArray, NDArray, NDArray], flow: FlowFn,
             robust: bool = False) -> tuple[State, StepInfo]:
        """Advance ``state`` by ``dt`` [s] with prescribed dof values at the new time.

        ``prescribed`` holds the displacements of the prescribed dofs, or a tuple
        (displacement, velocity, acceleration); with only displacements, their velocity and
        acceleration follow from the Newmark relations.

        The fast path is modified Newton on a cached LU. ``robust`` (used when a step is
        retried) refactors every iteration (full Newton) and globalises it with a backtracking
        line search on the residual norm, for steps where contact units open and close.

        Raises
        ------
        StepFailed
            If Newton does not converge within ``max_iterations`` (three times as many when
            robust) or values become non-finite.
        """
        s = self.s
        beta, gamma, alpha = self.beta, self.gamma, self.alpha
        t1 = state.t + dt
        pv = pa = None
        if isinstance(prescribed, tuple):
            prescribed, pv, pa = prescribed
        pidx = s.prescribed
        u_star = state.u + dt * state.v + dt * dt * (0.5 - beta) * state.a
        v_star = state.v + dt * (1 - gamma) * state.a
        fv, fa = flow(t1)
        cv = gamma / (beta * dt)
        op = 1.0 + alpha
        free = s.free
        c_a = 1.0 / (beta * dt * dt)

        def residual(uu: NDArray) -> tuple[NDArray, Forces, NDArray, NDArray, NDArray]:
            aa = (uu - u_star) * c_a
            vv = v_star + gamma * dt * aa
            if pv is not None:
                vv[pidx] = pv
                aa[pidx] = pa
            ff = evaluate(self.model, uu, vv, fv, fa, s.ndof)
            # g = a0 M v + K (u + a1 v) - f and r = M a + (1 + alpha) g - alpha g_n, with the
            # two mass products folded into one:
            # r = M (a + op a0 v) + op (K (u + a1 v) - f) - alpha g_n
            ku_f = self.K @ (uu + self.a1 * vv) - ff.vector
            rr = self.M @ (aa + (op * self.a0) * vv) + op * ku_f - alpha * state.g
            rr[~free] = 0.0
            return rr, ff, aa, vv, ku_f

        u = state.u.copy()  # initial guess
        u[s.prescribed] = prescribed
        r, forces, a, v, g = residual(u)
        res_norm = float(np.max(np.abs(r)))
        prev = math.inf
        du = np.zeros_like(u)
        backtracks = 0
        max_it = self.max_iterations * (3 if robust else 1)
        for it in range(max_it + 1):
            scale = float(np.max(np.abs(forces.vector))) + 1.0
            if not math.isfinite(res_norm):
                raise StepFailed(f"non-finite residual at t = {t1:.3f} s")
            if it > 0 and (res_norm <= self.tolerance * scale or
                           float(np.max(np.abs(du))) <= 1e-13):
                g = g + self.a0 * (self.M @ v)  # ... and the history g needs M v once
                return State(t1, u, v, a, g), StepInfo(True, it, res_norm / scale, forces)
            if it == max_it:
                break
            if not robust and res_norm > 4.0 * prev and backtracks < 6:
                # the last correction overshot (a contact unit closed hard): go half the way
                backtracks += 1
                du = 0.5 * du
                u = u - du
                r, forces, a, v, g = residual(u)
                res_norm = float(np.max(np.abs(r)))
                continue
            active = forces.contact.active if forces.contact is not None else None
            if robust or self._needs_factor(dt, active, res_norm, prev, it):
                blocks = -op * (forces.d_disp + cv * forces.d_vel) * self._block_mask
                self._factor(self._constant_band(dt), blocks, dt, active)
            prev = res_norm
            du, _ = dgbtrs(self._lu, self._bw, self._bw, -r, self._piv)
            if robust:
                norm0 = float(np.linalg.norm(r))
                lam = 1.0
                for _ in range(12):
                    trial = residual(u + lam * du)
                    if float(np.linalg.norm(trial[0])) <= (1 - 1e-4 * lam) * norm0:
                        break
                    lam *= 0.5
                du = lam * du
                u = u + du
                r, forces, a, v, g = trial
            else:
                u = u + du
                r, forces, a, v, g = residual(u)
            res_norm = float(np.max(np.abs(r)))
        raise StepFailed(f"Newton did not converge at t = {t1:.3f} s "
                         f"(residual {res_norm:.3e} N after {max_it} iterations)")

    def _needs_factor(self, dt: float, active: NDArray | None, res: float, prev: float,
                      it: int) -> bool:
        """Modified Newton: refactor only when the cached tangent is stale or converges slowly.

        With the rounded contact switch a unit that opens or closes changes the tangent
        continuously, so a change of the active set alone does not force a refactorisation
        unless ``refactor_on_contact_change`` is set (for a sharp switch).
        """
        if self._lu is None or self._lu_dt != dt:
            return True
        if it == 0:
            if not self.refactor_on_contact_change:
                return False
            same = (active is None and self._lu_active is None) or (
                active is not None and self._lu_active is not None and
                np.array_equal(active, self._lu_active))
            return not same
        return res > self.refactor_ratio * prev

    def _factor(self, ab0: NDArray, blocks: NDArray, dt: float, active: NDArray | None) -> None:
        bw = self._bw
        abf = np.empty((3 * bw + 1, ab0.shape[1]))
        abf[:bw] = 0.0
        abf[bw:] = ab0
        abf[bw + self._br, self._bc] += blocks.ravel()
        lu, piv, info = dgbtrf(abf, bw, bw, overwrite_ab=1)
        if info != 0:
            self._lu = None
            raise StepFailed(f"singular iteration matrix (LAPACK dgbtrf info {info})")
        self._lu, self._piv, self._lu_dt = lu, piv, dt
        self._lu_active = None if active is None else active.copy()
        self.factorizations += 1

    def static(self, u0: NDArray, prescribed: NDArray, flow_vel: NDArray,
               max_iterations: int = 60) -> tuple[NDArray, Forces, int]:
        """Static equilibrium K u = f(u, 0) from ``u0``: (u, forces, iterations).

        Newton with backtracking first; if that stalls (a drillstring in compression makes the
        tangent indefinite until contact holds it), pseudo-transient continuation: Newton on
        (K_t + sigma M_diag) with sigma shrinking as the residual falls (switched evolution
        relaxation), which follows a heavily damped path to the same equilibrium.
        """
        try:
            return self._static_solve(u0, prescribed, flow_vel, max_iterations, ptc=False)
        except StepFailed:
            return self._static_solve(u0, prescribed, flow_vel, 40 * max_iterations, ptc=True)

    def _static_solve(self, u0: NDArray, prescribed: NDArray, flow_vel: NDArray,
                      max_iterations: int, ptc: bool) -> tuple[NDArray, Forces, int]:
        s = self.s
        u = u0.copy()
        u[s.prescribed] = prescribed
        zero_v = np.zeros_like(u)
        acc = np.zeros_like(flow_vel)
        kb = self._k_band.copy()
        constrain_band(kb, s.prescribed, self._bw)
        mdiag = np.where(s.free, self.M.diagonal(), 0.0)

        def residual(uu: NDArray) -> tuple[NDArray, Forces]:
            f = evaluate(self.model, uu, zero_v, flow_vel, acc, s.ndof)
            rr = self.K @ uu - f.vector
            rr[~s.free] = 0.0
            return rr, f

        r, forces = residual(u)
        sigma = 1.0 if ptc else 0.0  # [1/s^2]: pseudo time step of about 1 s to start
        for it in range(1, max_iterations + 1):
            blocks = -forces.d_disp * self._block_mask
            ab = kb.copy()
            ab[self._br, self._bc] += blocks.ravel()
            if sigma > 0:
                ab[self._bw] += sigma * mdiag
            du = _banded_solve(ab, self._bw, -r)
            norm0 = float(np.linalg.norm(r))
            lam = 1.0
            if ptc:
                u_try = u + du
                r_try, f_try = residual(u_try)
            else:
                for _ in range(30):
                    u_try = u + lam * du
                    r_try, f_try = residual(u_try)
                    if np.linalg.norm(r_try) <= (1 - 1e-4 * lam) * norm0 or lam < 1e-3:
                        break
                    lam *= 0.5
                if lam < 1e-3:
                    raise StepFailed("static Newton stalled in its line search")
            if not np.all(np.isfinite(u_try)):
                raise StepFailed("static solve produced non-finite values")
            norm1 = float(np.linalg.norm(r_try))
            if ptc:
                # switched evolution relaxation: the pseudo step grows as the residual falls
                sigma = sigma * min(norm1 / max(norm0, 1e-300), 2.0)
                if sigma < 1e-10:
                    sigma = 0.0
            u, r, forces = u_try, r_try, f_try
            scale = float(np.max(np.abs(forces.vector))) + 1.0
            small_step = float(np.max(np.abs(lam * du))) <= 1e-12 * (
                float(np.max(np.abs(u))) + 1e-30)
            if (float(np.max(np.abs(r))) <= self.tolerance * scale or small_step) \
                    and lam == 1.0 and sigma == 0:
                return u, forces, it
        raise StepFailed(f"static solve did not converge (residual {np.max(np.abs(r)):.3e} N)")


def _banded_solve(ab: NDArray, bw: int, rhs: NDArray) -> NDArray:
    """Solve a banded system given in band storage ab[bw + i - j, j] (LAPACK gbtrf/gbtrs)."""
    abf = np.zeros((3 * bw + 1, ab.shape[1]))
    abf[bw:] = ab
    lu, piv, info = dgbtrf(abf, bw, bw, overwrite_ab=1)
    if info != 0:
        raise StepFailed(f"singular stiffness matrix (LAPACK dgbtrf info {info})")
    x, _ = dgbtrs(lu, bw, bw, rhs, piv)
    return x
