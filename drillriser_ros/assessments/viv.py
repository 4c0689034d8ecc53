"""Vortex-induced vibration screening from the natural modes and the current profile.

A screening in the spirit of the first steps of SHEAR7 / DNV-RP-F204 section 4, not a VIV
response prediction:

1. Shedding frequency along the riser f_s(z) = St U(z) / D(z), with the current speed U(z)
   [m/s] and the hydrodynamic diameter D(z) of bare and buoyed joints
   (:func:`hydrodynamic_diameter`); reduced velocity V_r = U / (f_n D).
2. Power-in region of mode n: where |f_s(z) / f_n - 1| <= ``viv.lock_in_band`` (0.2: V_r
   between 1/(1.2 St) and 1/(0.8 St), 4.2-6.3 at St = 0.2). Its length L_in is exact for a
   shedding frequency varying linearly between nodes. Modes considered: riser-dominated
   (modal kinetic energy) and cross-flow (shape perpendicular to the mean current direction).
3. A mode is *likely excited* when L_in / L >= ``viv.min_power_in_fraction``. Excited modes
   are ranked by the excitation measure E_n = integral over the power-in region of
   U^2 D (1 - |f_s / f_n - 1| / band) dz (the lift power ~ U^2 D, weighted towards the exact
   lock-in), which puts the best-tuned mode first.
4. Screening response: an excited mode vibrates cross-flow at amplitude A = (A/D) D_in
   (``viv.amplitude_ratio``, D_in the mean diameter over its power-in region) in its
   shape (unit maximum), at its natural frequency. Bending stress range
   2 SCF E (D_o/2) A |phi''(z)| (second differences of the nodal shape), counted
   f_n cycles per second on the riser's S-N curve (``fatigue.riser_*``). Several excited
   modes share the time in proportion to E_n (time sharing); the damage rate is the shared
   sum.

5. Range of the method: a mode's result is reported as *outside the screening method* (use
   a VIV analysis) when the screening A/D exceeds :data:`MAX_AMPLITUDE_RATIO`, when the
   reduced velocity over its power-in region leaves the lock-in range
   :data:`LOCK_IN_REDUCED_VELOCITY`, or when its damage rate at the screening amplitude means
   a life below :data:`MIN_SCREENING_LIFE_YEARS` (a mode that would break the riser within a
   day does not vibrate at that amplitude: what limits it, the damping outside the power-in
   region and the competition of modes, is what the screening leaves out).

The curvature is taken on the riser span between the flex joints: at a joint the shape has a
kink (the joint's rotation), whose second difference is no bending of the pipe; the joint
nodes take the curvature of the pipe next to them.

Limits: no added-mass change at lock-in, no hydrodynamic damping outside the power-in
region, no amplitude reduction by competing modes beyond time sharing, no in-line VIV,
no Reynolds-number dependence of St, no wake interference (buoyancy module gaps, strakes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..case.schema import Case
from ..engine.modal import Modes, modal_analysis
from ..engine.sections import riser_section
from ..engine.twin import Twin
from .fatigue import SECONDS_PER_YEAR
from .sn_curves import sn_curve

#: Modes computed in the first modal analysis of :func:`screening_modes` [-].
FIRST_MODE_COUNT = 40
#: Largest screening amplitude ratio A/D the method supports [-]: a cross-flow VIV response
#: reaches about one diameter (DNV-RP-F105 / DNV-RP-F204 cross-flow response models peak
#: near A/D = 0.9 to 1.3; check the edition your project is bound to).
MAX_AMPLITUDE_RATIO = 1.0
#: Reduced velocities U / (f_n D) of cross-flow lock-in [-]: about 4 to 8 for a circular
#: cylinder (DNV-RP-F204 section 4; the project's reference notes).
LOCK_IN_REDUCED_VELOCITY = (4.0, 8.0)
#: Shortest life [years] a mode's screening damage rate may mean before the screening
#: amplitude is taken as unphysical for that mode (one day).
MIN_SCREENING_LIFE_YEARS = 1.0 / 365.25
#: What the reports say in place of a damage rate outside the screening method.
OUTSIDE_METHOD = "outside the screening method: use a VIV analysis"


def hydrodynamic_diameter(case: Case, z: NDArray) -> NDArray:
    """Hydrodynamic diameter of the riser [m] at heights ``z`` [m] above the mudline.

    The one place VIV screening takes the diameter from: the bare joints' diameter
    (``riser.hydrodynamic_diameter``, 0: the outer diameter) and, over
    ``riser.buoyancy_bottom``..``riser.buoyancy_top`` where modules are fitted, the buoyed
    joints' (the module diameter, or ``riser.buoyed_hydrodynamic_diameter``), as the Morison
    loads use them (:func:`drillriser_ros.engine.sections.riser_section`).
    """
    zz = np.asarray(z, float)
    bare = riser_section(case).hydrodynamic_diameter
    if case.riser.buoyancy_factor <= 0.0:
        return np.full(zz.shape, float(bare))
    buoyed = riser_section(case, buoyed=True).hydrodynamic_diameter
    inside = (zz >= case.riser.buoyancy_bottom) & (zz <= min(case.riser.buoyancy_top,
                                                              case.water_depth))
    return np.where(inside, float(buoyed), float(bare))


def band_length(a: NDArray, b: NDArray, h: NDArray, lo: float, hi: float) -> NDArray:
    """Length of each element [m] where a linear function from ``a`` to ``b`` (element ends,
    length ``h``) lies in [lo, hi]."""
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    flat = np.isclose(a, b, rtol=0.0, atol=1e-15 * max(1.0, abs(hi)))
    lo_e = np.minimum(a, b)
    hi_e = np.maximum(a, b)
    span = np.where(flat, 1.0, hi_e - lo_e)
    frac = np.clip((np.minimum(hi_e, hi) - np.maximum(lo_e, lo)) / span, 0.0, 1.0)
    inside_flat = (a >= lo) & (a <= hi)
    return np.where(flat, np.where(inside_flat, h, 0.0), frac * h)


@dataclass(frozen=True)
class VivScreening:
    """Screening of every riser cross-flow mode (arrays over those modes, lowest first)."""

    #: Node heights [m], current speed [m/s], diameter [m], shedding frequency [Hz] [n].
    z: NDArray
    speed: NDArray
    diameter: NDArray
    shedding_frequency: NDArray
    #: Index into the modal analysis, frequency [Hz] of each screened mode [k].
    mode_index: NDArray
    frequency: NDArray
    #: Power-in length [m] and its fraction of the riser length [-] [k].
    power_in_length: NDArray
    power_in_fraction: NDArray
    #: Largest reduced velocity U / (f_n D) along the riser [-] [k].
    reduced_velocity_max: NDArray
    #: Mean current speed over the power-in region [m/s] (nan without one) [k].
    power_in_speed: NDArray
    #: Excitation measure E_n [m^4/s^2], likely excited, rank (1 = first; 0 not excited) [k].
    excitation: NDArray
    excited: NDArray
    rank: NDArray
    #: Screening amplitude [m] and time share [-] of each excited mode (0 otherwise) [k].
    amplitude: NDArray
    time_share: NDArray
    #: Power-in mask [k, n] (node inside the band) and damage rate profile [1/year] [n].
    power_in_nodes: NDArray
    damage_rate: NDArray
    #: Damage rate [1/year] of each excited mode alone at the screening amplitude [k].
    mode_damage_rate: NDArray
    #: Why an excited mode is outside the screening method ('' inside it) [k].
    outside_reason: tuple[str, ...] = ()

    @property
    def within_method(self) -> bool:
        """Every excited mode is inside the range the screening supports."""
        return not any(self.outside_reason[j] for j in np.nonzero(self.excited)[0])

    @property
    def outside_modes(self) -> NDArray:
        """Indices (into the screened modes) of the excited modes outside the method, best
        ranked first."""
        return np.array([j for j in self.excited_order if self.outside_reason[j]], int)

    def caveat(self, most: int = 3) -> str:
        """'' inside the method, else "outside the screening method: use a VIV analysis
        (mode 95: life 1.5 s at A/D 0.5; ...)" naming up to ``most`` modes (1-based mode
        numbers of the modal analysis)."""
        out = self.outside_modes
        if not out.size:
            return ""
        parts = [f"mode {int(self.mode_index[j]) + 1}: {self.outside_reason[j]}"
                 for j in out[:most]]
        more = f"; {out.size - most} more" if out.size > most else ""
        return f"{OUTSIDE_METHOD} ({'; '.join(parts)}{more})"

    @property
    def excited_order(self) -> NDArray:
        """Indices (into the screened modes) of the excited ones, best ranked first."""
        idx = np.nonzero(self.excited)[0]
        return idx[np.argsort(self.rank[idx])]

    @property
    def max_damage_rate(self) -> float:
        """Largest VIV damage rate along the riser [1/year]."""
        return float(self.damage_rate.max()) if self.damage_rate.size else 0.0


def cross_flow_modes(modes: Modes, flow_direction: NDArray) -> NDArray:
    """Indices of riser-dominated modes whose riser shape is mostly perpendicular to
    ``flow_direction`` (unit vector east, north)."""
    perp = np.array([-flow_direction[1], flow_direction[0]])
    sh = modes.riser_shape
    total = np.einsum("knc,knc->k", sh, sh)
    cross = np.einsum("knc,c->kn", sh, perp)
    frac = np.where(total > 0, np.einsum("kn,kn->k", cross, cross) / np.where(total > 0,
                                                                               total, 1.0), 0)
    return np.nonzero((frac >= 0.5) & (modes.riser_energy_fraction >= 0.5))[0]


def mean_direction(current: NDArray, weights: NDArray) -> NDArray:
    """Length-weighted mean direction of the current [n, 2] (east if there is none)."""
    v = (np.asarray(current, float) * np.asarray(weights, float)[:, None]).sum(axis=0)
    norm = math.hypot(*v)
    return v / norm if norm > 0 else np.array([1.0, 0.0])


def screen(case: Case, modes: Modes, current: NDArray) -> VivScreening:
    """Screen ``modes`` of ``case`` for lock-in under ``current`` [n, 2] (east, north) [m/s]
    at the mode's node heights (see the module docstring for the model)."""
    v = case.viv
    z = modes.z
    h = np.diff(z)
    length = float(z[-1] - z[0])
    trib = np.zeros_like(z)
    trib[:-1] += h / 2
    trib[1:] += h / 2
    cur = np.asarray(current, float)
    speed = np.hypot(cur[:, 0], cur[:, 1])
    diam = hydrodynamic_diameter(case, z)
    fs = v.strouhal * speed / diam
    direction = mean_direction(cur, trib)
    idx = cross_flow_modes(modes, direction)
    perp = np.array([-direction[1], direction[0]])
    freq = modes.frequency[idx]
    k = idx.size
    band = v.lock_in_band
    lin = np.zeros(k)
    vr = np.zeros(k)
    u_in = np.full(k, np.nan)
    exc = np.zeros(k)
    mask = np.zeros((k, z.size), bool)
    d_in = np.zeros(k)
    w_node = speed**2 * diam
    for j, f in enumerate(freq):
        if f <= 0:
            continue
        ratio = fs / f
        lin[j] = float(band_length(ratio[:-1], ratio[1:], h, 1 - band, 1 + band).sum())
        vr[j] = float(np.max(speed / (f * diam)))
        inside = np.abs(ratio - 1) <= band
        mask[j] = inside
        if lin[j] > 0 and inside.any():
            wt = trib * inside
            u_in[j] = float((speed * wt).sum() / wt.sum())
            d_in[j] = float((diam * wt).sum() / wt.sum())
            exc[j] = float((w_node * (1 - np.abs(ratio - 1) / band) * wt).sum())
        elif lin[j] > 0:  # band crossed between nodes only: take the element means
            d_in[j] = float(diam.mean())
    frac = lin / length if length > 0 else np.zeros(k)
    excited = (frac >= v.min_power_in_fraction) & (lin > 0)
    rank = np.zeros(k, int)
    order = [j for j in np.argsort(-exc, kind="stable") if excited[j]]
    for r, j in enumerate(order, start=1):
        rank[j] = r
    share = np.zeros(k)
    if order:
        tot = float(exc[order].sum())
        for j in order:
            share[j] = exc[j] / tot if tot > 0 else 1.0 / len(order)
    amp = np.where(excited, v.amplitude_ratio * d_in, 0.0)
    # stress range from the cross-flow curvature of each excited mode
    fat = case.fatigue
    curve = sn_curve(fat.riser_curve, fat.riser_environment)
    r_out = case.riser.outer_diameter / 2
    e_mod = case.riser.youngs_modulus
    rate = np.zeros(z.size)
    mode_rate = np.zeros(k)
    pipe = riser_pipe_nodes(z, case.water_depth)
    for j in order:
        phi = modes.riser_shape[idx[j]] @ perp
        top = float(np.abs(phi).max())
        phi = phi / top if top > 0 else phi
        curv = shape_curvature(z, phi, pipe)
        dsigma = 2 * fat.riser_scf * e_mod * r_out * amp[j] * curv
        per_year = freq[j] * SECONDS_PER_YEAR / curve.cycles(dsigma, case.riser.wall_thickness)
        mode_rate[j] = float(per_year.max())
        rate += share[j] * per_year
    reasons = tuple(outside_reason(v.amplitude_ratio, speed[mask[j]] / (freq[j] * diam[mask[j]])
                                   if freq[j] > 0 else np.zeros(0), mode_rate[j])
                    if excited[j] else "" for j in range(k))
    return VivScreening(z, speed, diam, fs, idx, freq, lin, frac, vr, u_in, exc, excited, rank,
                        amp, share, mask, rate, mode_rate, reasons)


def riser_pipe_nodes(z: NDArray, length: float) -> NDArray:
    """Nodes strictly between the flex joints (heights in (0, ``length``) [m]), where the
    riser shape's second difference is the pipe's curvature."""
    zz = np.asarray(z, float)
    eps = 1e-9 * max(1.0, length)
    return (zz > eps) & (zz < length - eps)


def shape_curvature(z: NDArray, phi: NDArray, pipe: NDArray) -> NDArray:
    """|phi''| [1/m] of a mode shape ``phi`` [n] at heights ``z`` [m]: the second difference
    2 ((phi[i+1] - phi[i]) / h[i] - (phi[i] - phi[i-1]) / h[i-1]) / (h[i-1] + h[i]) at the
    ``pipe`` nodes, the nearest pipe node's value at the flex-joint nodes next to them, 0
    beyond (stack, housing)."""
    h = np.diff(z)
    curv = np.zeros(z.size)
    curv[1:-1] = np.abs(2 * ((phi[2:] - phi[1:-1]) / h[1:] - (phi[1:-1] - phi[:-2]) / h[:-1])
                        / (h[1:] + h[:-1]))
    inner = np.nonzero(pipe)[0]
    out = np.zeros(z.size)
    if inner.size:
        out[inner] = curv[inner]
        lo, hi = int(inner[0]), int(inner[-1])
        if lo > 0:
            out[lo - 1] = curv[lo]  # lower flex joint: the pipe just above it
        if hi < z.size - 1:
            out[hi + 1] = curv[hi]  # upper flex joint: the pipe just below it
    return out


def outside_reason(amplitude_ratio: float, reduced_velocity: NDArray, mode_rate: float) -> str:
    """Why a mode's screening is outside the method ('' when it is inside): the screening
    A/D, the reduced velocities over its power-in nodes [-], its damage rate alone at the
    screening amplitude [1/year] (see the module docstring, item 5)."""
    why = []
    if amplitude_ratio > MAX_AMPLITUDE_RATIO:
        why.append(f"A/D {amplitude_ratio:g} above {MAX_AMPLITUDE_RATIO:g}")
    lo, hi = LOCK_IN_REDUCED_VELOCITY
    vr = np.asarray(reduced_velocity, float)
    if vr.size and (vr.min() < lo - 1e-9 or vr.max() > hi + 1e-9):
        why.append(f"reduced velocity {vr.min():.3g}-{vr.max():.3g} outside the lock-in range "
                   f"{lo:g}-{hi:g}")
    if mode_rate > 0 and 1.0 / mode_rate < MIN_SCREENING_LIFE_YEARS:
        why.append(f"life {duration_text(1.0 / mode_rate)} at A/D {amplitude_ratio:g}, "
                   f"under {duration_text(MIN_SCREENING_LIFE_YEARS)}")
    return ", ".join(why)


def duration_text(years: float) -> str:
    """A duration given in years [years] in the unit that reads best: '1.5 s', '40 min',
    '17 h', '12 days', '4.1 years'."""
    s = years * SECONDS_PER_YEAR
    if s < 120:
        return f"{s:.2g} s"
    if s < 2 * 3600:
        return f"{s / 60:.2g} min"
    if s < 2 * 86400:
        return f"{s / 3600:.2g} h"
    if years < 1:
        return f"{s / 86400:.3g} days"
    return f"{years:.3g} years"


def frequency_needed(case: Case, current: NDArray, z: NDArray) -> float:
    """Highest natural frequency screening needs [Hz]: (1 + band) max f_s."""
    cur = np.asarray(current, float)
    speed = np.hypot(cur[:, 0], cur[:, 1])
    fs = case.viv.strouhal * speed / hydrodynamic_diameter(case, z)
    return float((1 + case.viv.lock_in_band) * fs.max()) if fs.size else 0.0


def screening_modes(case: Case, twin: Twin | None = None, current: NDArray | None = None
                    ) -> Modes:
    """Modes about the static equilibrium, enough to pass the highest shedding frequency.

    The count starts at :data:`FIRST_MODE_COUNT` and doubles until the highest frequency
    exceeds :func:`frequency_needed` or reaches ``viv.max_modes``.
    """
    twin = Twin(case, start_static=True) if twin is None else twin
    cur = twin.sea.current if current is None else np.asarray(current, float)
    need = frequency_needed(case, cur, twin.structure.z)
    count = min(FIRST_MODE_COUNT, case.viv.max_modes)
    while True:
        modes = modal_analysis(case, count=count, twin=twin)
        if modes.frequency[-1] >= need or count >= case.viv.max_modes or \
                modes.frequency.size < count:
            return modes
        # frequencies grow about linearly with the mode number: aim past ``need`` at once
        guess = int(1.2 * count * need / max(float(modes.frequency[-1]), 1e-12)) + 10
        count = min(max(2 * count, guess), case.viv.max_modes)
