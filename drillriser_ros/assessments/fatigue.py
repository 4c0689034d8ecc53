"""Fatigue damage: hot-spot stresses, rainflow counting (fatpack) and Miner's sum.

Hot spots (``case.fatigue``):

* ``riser``: every node level, ``points`` points around the outer fibre;
* ``wellhead``: the wellhead / lower flex joint region, loaded by the lower flex joint moment
  k_b theta (components from the joint inclination in the xz and yz planes) on the riser
  section at the mudline;
* ``drillstring``: the drill pipe at every node level within ``drillstring_region`` of the
  lower and of the upper flex joint, where it bends through the joints.

At a point at angle phi (counter-clockwise from +x) on the outer fibre of radius r,

    sigma = SCF (T_wall / A - (r / I) (M_x cos phi + M_y sin phi)),

with the true wall tension T_wall (effective tension and pressures, as
:func:`~drillriser_ros.engine.postpro.pipe_response` computes it) and the bending moment
components M = EI w'' of the two planes (a positive curvature compresses the fibre on the
side it bends towards). Only stress *ranges* enter the S-N curves (no mean-stress
correction, as DNV-RP-C203 prescribes for welded details).

Cycle counting: the four-point rainflow rule (closed cycles plus the residue), compiled in
:func:`rainflow_kernel` for the block counter and equal to
:func:`fatpack.find_rainflow_cycles` (the reference, which :func:`rainflow` still calls). The
turning points are exact (peak-valley filtering without load classes), so ranges are not
quantised. Closed cycles count fully; the residue counts as half cycles (ASTM E1049-85
section 5.4.4 gives the same counts). Block-wise counting keeps only the residue between
blocks, which gives exactly the closed cycles of the whole history: memory is bounded by the
block and the residue (capped at :data:`MAX_RESIDUE`; beyond it the oldest ranges are counted
as half cycles).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import fatpack
import numpy as np
from numba import njit
from numpy.typing import NDArray

from ..case.schema import Case
from ..engine.assembly import Structure
from ..engine.postpro import Snapshot
from ..engine.sections import Section
from .sn_curves import SNCurve, sn_curve

#: Seconds per year [s] (Julian year, 365.25 days).
SECONDS_PER_YEAR = 365.25 * 86400.0
#: Hot-spot groups, in the order of the stress vector.
GROUPS = ("riser", "wellhead", "drillstring")
#: Largest residue (turning points) kept per hot spot between blocks [-]. A stationary stress
#: history keeps a residue of a few dozen points; only a long monotone drift of the mean
#: could grow it further.
MAX_RESIDUE = 512


def turning_points(y: NDArray) -> NDArray:
    """Peaks and valleys of ``y`` (first and last sample kept), repeated values merged."""
    y = np.asarray(y, float)
    if y.size < 2:
        return y.copy()
    y = y[np.concatenate(([True], np.diff(y) != 0.0))]
    if y.size < 3:
        return y
    d = np.diff(y)
    keep = np.concatenate(([True], d[1:] * d[:-1] < 0.0, [True]))
    return y[keep]


def rainflow(y: NDArray) -> tuple[NDArray, NDArray]:
    """Rainflow ranges and counts (1 full, 0.5 half cycle) of the whole history ``y``."""
    rev = turning_points(y)
    if rev.size < 2:
        return np.zeros(0), np.zeros(0)
    cycles, residue = fatpack.find_rainflow_cycles(rev)
    closed = np.abs(cycles[:, 1] - cycles[:, 0]) if cycles.size else np.zeros(0)
    halves = np.abs(np.diff(residue)) if residue.size > 1 else np.zeros(0)
    return (np.concatenate([closed, halves]),
            np.concatenate([np.ones(closed.size), np.full(halves.size, 0.5)]))


@njit(cache=True, nogil=True)
def rainflow_kernel(values: NDArray, offsets: NDArray, ranges: NDArray, range_offsets: NDArray,
                    residue: NDArray, residue_offsets: NDArray, work: NDArray) -> None:
    """Four-point rainflow counting of many series at once (the hot spots of a block).

    Series i is ``values[offsets[i]:offsets[i + 1]]`` (its residue so far followed by the
    block). Its turning points (as :func:`turning_points`) go through the four-point rule:
    with the last four points a, b, c, d on the stack, |c - b| <= |b - a| and |c - b| <=
    |d - c| closes the cycle (b, c), whose range is written to ``ranges``; what stays on the
    stack is the new residue. Outputs are flat with offsets [H + 1]; ``ranges``, ``residue``
    and ``work`` need the length of ``values``. The same cycles and residue as
    :func:`fatpack.find_rainflow_cycles` on the same turning points (a test holds it to that,
    ties included); compiled because the library's loop is Python and counted 40 % of an
    hour's replay.
    """
    nr = 0
    nres = 0
    range_offsets[0] = 0
    residue_offsets[0] = 0
    for i in range(offsets.shape[0] - 1):
        lo = offsets[i]
        hi = offsets[i + 1]
        # turning points into work: repeated values merged, then the slope reversals
        m = 0
        for j in range(lo, hi):
            x = values[j]
            if m > 0 and x == work[m - 1]:
                continue
            if m >= 2 and (work[m - 1] - work[m - 2]) * (x - work[m - 1]) > 0.0:
                work[m - 1] = x  # still rising (or falling): the last point was no reversal
            else:
                work[m] = x
                m += 1
        # four-point rule on a stack kept in the residue output
        base = nres
        sp = 0
        for j in range(m):
            residue[base + sp] = work[j]
            sp += 1
            while sp >= 4:
                a = residue[base + sp - 4]
                b = residue[base + sp - 3]
                c = residue[base + sp - 2]
                d = residue[base + sp - 1]
                inner = abs(c - b)
                if inner <= abs(b - a) and inner <= abs(d - c):
                    ranges[nr] = inner
                    nr += 1
                    residue[base + sp - 3] = d
                    sp -= 2
                else:
                    break
        nres = base + sp
        range_offsets[i + 1] = nr
        residue_offsets[i + 1] = nres


@njit(cache=True, nogil=True)
def section_stresses(c: NDArray, axial: int, mx: int, my: int, levels: int, cos: NDArray,
                     sin: NDArray, fibre: float, scf: float, out: NDArray, col: int) -> None:
    """Hot-spot stresses [Pa] of ``levels`` section levels into ``out[:, col:]`` (level by
    level, the points of ``cos`` / ``sin`` within a level): ``scf`` (axial - ``fibre``
    (M_x cos + M_y sin)), with the axial stress, M_x and M_y of level i in the columns
    ``axial + i``, ``mx + i``, ``my + i`` of the components ``c`` [steps, nc] and ``fibre`` =
    r_out / I [1/m^3]. The numpy broadcast's operations in its order (a test holds the
    numbers equal)."""
    points = cos.shape[0]
    for s in range(c.shape[0]):
        for i in range(levels):
            a = c[s, axial + i]
            x = c[s, mx + i]
            y = c[s, my + i]
            base = col + i * points
            for p in range(points):
                out[s, base + p] = scf * (a - fibre * (x * cos[p] + y * sin[p]))


@dataclass(frozen=True)
class HotSpots:
    """The hot spots of a structure: where, which curve, and how to get their stress."""

    #: Group per hot spot (``riser``, ``wellhead``, ``drillstring``) [H].
    pipe: NDArray
    #: Height above the mudline [m] and node index [H].
    z: NDArray
    node: NDArray
    #: Angle of the point on the circumference [rad] [H].
    angle: NDArray
    #: Curve of each group and the thickness [m] its correction uses.
    curves: dict[str, SNCurve]
    thickness: dict[str, float]
    #: Stress concentration factor per group [-].
    scf: dict[str, float]
    #: Node indices of the drillstring hot spots.
    ds_nodes: NDArray
    #: Number of points per level.
    points: int
    #: Sections (riser, drillstring or None) and lower flex joint stiffness [N m/rad].
    riser: Section
    drillstring: Section | None
    lower_joint_stiffness: float

    @property
    def count(self) -> int:
        """Number of hot spots H."""
        return int(self.z.size)

    @functools.cached_property
    def group_index(self) -> NDArray:
        """Index in :data:`GROUPS` of each hot spot's group [H] (-1: none of them)."""
        out = np.full(self.count, -1, dtype=np.int64)
        for gi, g in enumerate(GROUPS):
            out[self.pipe == g] = gi
        return out

    @functools.cached_property
    def riser_levels(self) -> NDArray:
        """Node indices of the riser's hot-spot levels (one per level, in order)."""
        return self.node[self.pipe == "riser"][::self.points]

    def group(self, name: str) -> NDArray:
        """Indices of the hot spots of one group."""
        return np.nonzero(self.pipe == name)[0]

    def label(self, i: int) -> str:
        """``riser z=1230.0 m @ 90 deg``."""
        return (f"{self.pipe[i]} z={self.z[i]:.1f} m @ "
                f"{math.degrees(self.angle[i]):.0f} deg")

    # ------------------------------------------------------------------ stresses
    def components(self, snap: Snapshot) -> NDArray:
        """The per-step inputs of the stresses, flat: riser axial stress, M_x, M_y [n each];
        lower flex joint M_x, M_y; drillstring axial, M_x, M_y at its hot-spot nodes."""
        return self.components_of(self.inputs(snap))

    def inputs(self, snap: Snapshot) -> tuple:
        """What :meth:`components` reads of ``snap``: the arrays themselves, no arithmetic (a
        snapshot's arrays are its own and never change), so a live monitor can keep them
        per step and compute the components later, off the engine's step."""
        d = snap.drillstring if self.ds_nodes.size else None
        return (snap.riser.wall_tension, snap.riser.moment, snap.lower_joint,
                None if d is None else d.wall_tension, None if d is None else d.moment)

    def components_of(self, inputs: tuple) -> NDArray:
        """:meth:`components` from what :meth:`inputs` took of a snapshot."""
        wall_tension, moment, lower_joint, ds_tension, ds_moment = inputs
        rn = self.riser_levels
        ax = wall_tension[rn] / self.riser.area
        lj = self.lower_joint_stiffness * np.arctan(np.asarray(lower_joint, float))
        parts = [ax, moment[rn, 0], moment[rn, 1], lj]
        if self.ds_nodes.size:
            assert ds_tension is not None and self.drillstring is not None
            parts += [ds_tension[self.ds_nodes] / self.drillstring.area,
                      ds_moment[self.ds_nodes, 0], ds_moment[self.ds_nodes, 1]]
        return np.concatenate(parts)

    def stresses(self, comp: NDArray) -> NDArray:
        """Hot-spot stresses [Pa] from components ([nc] or [steps, nc]): [H] or [steps, H].

        Axial stress minus the bending stress r_out / I (M_x cos phi + M_y sin phi) at each
        point phi of the circumference, times the group's SCF (:func:`section_stresses`).
        """
        c = np.ascontiguousarray(np.atleast_2d(np.asarray(comp, float)))
        n = self.group("riser").size // self.points
        phi = np.arange(self.points) * 2 * math.pi / self.points
        cos, sin = np.cos(phi), np.sin(phi)
        rs = self.riser.outer_diameter / 2 / self.riser.second_moment
        m = self.ds_nodes.size
        out = np.empty((c.shape[0], self.count))
        p = self.points
        # riser levels, then the wellhead (the lowest level's axial stress, the lower flex
        # joint's moment), then the drillstring hot-spot levels
        section_stresses(c, 0, n, 2 * n, n, cos, sin, rs, self.scf["riser"], out, 0)
        section_stresses(c, 0, 3 * n, 3 * n + 1, 1, cos, sin, rs, self.scf["wellhead"], out,
                         n * p)
        if m:
            assert self.drillstring is not None
            o = 3 * n + 2
            ds = self.drillstring
            rd = ds.outer_diameter / 2 / ds.second_moment
            section_stresses(c, o, o + m, o + 2 * m, m, cos, sin, rd, self.scf["drillstring"],
                             out, (n + 1) * p)
        return out[0] if np.ndim(comp) == 1 else out

    def snapshot_stresses(self, snap: Snapshot) -> NDArray:
        """Hot-spot stresses [Pa] [H] of one snapshot."""
        return self.stresses(self.components(snap))

    # ------------------------------------------------------------------ damage
    def damage(self, ranges: list[NDArray], counts: list[NDArray]) -> NDArray:
        """Miner's sum per hot spot from per-spot ranges [Pa] and counts [H]."""
        sizes = np.array([r.size for r in ranges])
        if not sizes.any():
            return np.zeros(self.count)
        return self.damage_flat(np.repeat(np.arange(self.count), sizes),
                                np.concatenate(ranges), np.concatenate(counts))

    def damage_flat(self, spot: NDArray, r_all: NDArray, c_all: NDArray) -> NDArray:
        """:meth:`damage` of ranges [Pa] and counts given flat, with the hot spot of each
        (in hot-spot order: the sums are those of :meth:`damage`, bit for bit)."""
        out = np.zeros(self.count)
        group = self.group_index[spot]
        for gi, g in enumerate(GROUPS):
            curve = self.curves.get(g)
            if curve is None:
                continue
            sel = group == gi
            if sel.any():
                n = curve.cycles(r_all[sel], self.thickness.get(g, 0.0))
                out += np.bincount(spot[sel], weights=c_all[sel] / n, minlength=self.count)
        return out


def hot_spots(case: Case, structure: Structure) -> HotSpots:
    """The hot spots of ``case`` on ``structure`` (see the module docstring)."""
    fat = case.fatigue
    p = int(fat.points)
    z = structure.z
    # the riser over its span [0, L] (beyond it the nodes are the rigid stack and housing)
    riser_nodes = np.arange(structure.nodes)[structure.riser_span]
    n = riser_nodes.size
    phi = np.arange(p) * 2 * math.pi / p
    pipe = ["riser"] * (n * p) + ["wellhead"] * p
    zz = [np.repeat(z[riser_nodes], p), np.zeros(p)]
    node = [np.repeat(riser_nodes, p), np.full(p, riser_nodes[0], int)]
    ang = [np.tile(phi, n), phi]
    curves = {"riser": sn_curve(fat.riser_curve, fat.riser_environment),
              "wellhead": sn_curve(fat.wellhead_curve, fat.wellhead_environment)}
    thickness = {"riser": case.riser.wall_thickness, "wellhead": case.riser.wall_thickness}
    ds_nodes = np.zeros(0, int)
    if structure.drillstring is not None:
        region = fat.drillstring_region
        ds_nodes = np.nonzero((z <= region + 1e-9) | (z >= case.water_depth - region - 1e-9))[0]
        curves["drillstring"] = sn_curve(fat.drillstring_curve, fat.drillstring_environment)
        thickness["drillstring"] = case.drillstring.wall_thickness
        pipe += ["drillstring"] * (ds_nodes.size * p)
        zz.append(np.repeat(z[ds_nodes], p))
        node.append(np.repeat(ds_nodes, p))
        ang.append(np.tile(phi, ds_nodes.size))
    return HotSpots(np.array(pipe), np.concatenate(zz), np.concatenate(node),
                    np.concatenate(ang), curves, thickness,
                    {"riser": fat.riser_scf, "wellhead": fat.wellhead_scf,
                     "drillstring": fat.drillstring_scf}, ds_nodes, p, structure.riser,
                    structure.drillstring, case.riser.lower_joint_stiffness)


class DamageCounter:
    """Block-wise rainflow counting and Miner's sum for H hot spots (bounded memory).

    ``add_block(stresses)`` with a [steps, H] block counts the cycles closed so far; the
    unclosed residue of each hot spot is carried to the next block. ``damage`` is the sum
    over closed cycles; :meth:`total_damage` adds the residue as half cycles.
    """

    def __init__(self, spots: HotSpots) -> None:
        self.spots = spots
        #: Miner's sum of the closed cycles per hot spot [-].
        self.damage = np.zeros(spots.count)
        #: Turning points not yet closed per hot spot [Pa].
        self.residue: list[NDArray] = [np.zeros(0) for _ in range(spots.count)]
        #: Time counted [s].
        self.duration = 0.0
        #: Closed cycles counted (full cycle = 1) [-].
        self.cycles = 0.0

    def add_block(self, stresses: NDArray, duration: float) -> NDArray:
        """Count a block of hot-spot stresses [steps, H] [Pa] lasting ``duration`` [s];
        returns the damage it added per hot spot [H]."""
        counted = self.count_block(stresses)
        self.commit(counted, duration)
        return counted[0]

    def count_block(self, stresses: NDArray) -> tuple[NDArray, list[NDArray], float]:
        """Count a block without changing the counter: (damage added [H], the new residues,
        closed cycles). :meth:`commit` applies it; the split lets a live monitor count outside
        the lock its readers take."""
        block = np.asarray(stresses, float)
        if block.ndim != 2 or block.shape[1] != self.spots.count:
            raise ValueError(f"block must be [steps, {self.spots.count}], got {block.shape}")
        ranges: list[NDArray] = []
        counts: list[NDArray] = []
        residue: list[NDArray] = []
        cycles = 0.0
        h = self.spots.count
        sizes = np.array([r.size for r in self.residue], dtype=np.int64) + block.shape[0]
        offsets = np.zeros(h + 1, dtype=np.int64)
        np.cumsum(sizes, out=offsets[1:])
        values = np.empty(int(offsets[-1]))
        # series i: its residue, then its column of the block (placed with index arrays)
        res_sizes = sizes - block.shape[0]
        if res_sizes.any():
            res_start = offsets[:-1]
            first = np.repeat(res_start - (np.cumsum(res_sizes) - res_sizes), res_sizes)
            values[first + np.arange(first.size)] = np.concatenate(self.residue)
        at = (offsets[:-1] + res_sizes)[:, None] + np.arange(block.shape[0])[None, :]
        values[at] = block.T
        flat_r = np.empty(values.size)
        flat_res = np.empty(values.size)
        r_off = np.empty(h + 1, dtype=np.int64)
        res_off = np.empty(h + 1, dtype=np.int64)
        rainflow_kernel(values, offsets, flat_r, r_off, flat_res, res_off,
                        np.empty(values.size))
        if int(np.max(np.diff(res_off))) <= MAX_RESIDUE:  # no residue to cut: all at once
            n_r = int(r_off[-1])
            kept = flat_res[:int(res_off[-1])].copy()
            bounds = res_off.tolist()  # views of kept, as np.split gives, 20x faster
            residue = [kept[a:b] for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
            spot = np.repeat(np.arange(h), np.diff(r_off))
            return (self.spots.damage_flat(spot, flat_r[:n_r], np.ones(n_r)), residue,
                    float(n_r))
        for i in range(h):
            r_i = flat_r[r_off[i]:r_off[i + 1]]
            c_i = np.ones(r_i.size)
            res = flat_res[res_off[i]:res_off[i + 1]].copy()
            if res.size > MAX_RESIDUE:  # count the oldest ranges as half cycles
                cut = res.size - MAX_RESIDUE
                r_i = np.concatenate([r_i, np.abs(np.diff(res[:cut + 1]))])
                c_i = np.concatenate([c_i, np.full(cut, 0.5)])
                res = res[cut:]
            residue.append(np.asarray(res, float))
            ranges.append(r_i)
            counts.append(c_i)
            cycles += float(c_i.sum())
        return self.spots.damage(ranges, counts), residue, cycles

    def commit(self, counted: tuple[NDArray, list[NDArray], float], duration: float) -> None:
        """Apply a block counted by :meth:`count_block` lasting ``duration`` [s]."""
        added, residue, cycles = counted
        self.residue = residue
        self.cycles += cycles
        self.damage = self.damage + added
        self.duration += float(duration)

    def close_sequence(self) -> NDArray:
        """End the stress sequence (the model jumped, e.g. a resync): the residue counts as
        half cycles and is cleared, so no cycle spans the jump. Returns the damage added."""
        added = self.residue_damage()
        self.damage = self.damage + added
        self.residue = [np.zeros(0) for _ in self.residue]
        return added

    def residue_damage(self) -> NDArray:
        """Damage of the residue counted as half cycles, per hot spot [-]."""
        ranges = [np.abs(np.diff(r)) if r.size > 1 else np.zeros(0) for r in self.residue]
        counts = [np.full(r.size, 0.5) for r in ranges]
        return self.spots.damage(ranges, counts)

    def total_damage(self) -> NDArray:
        """Closed cycles plus the residue as half cycles, per hot spot [-]."""
        return self.damage + self.residue_damage()

    # ------------------------------------------------------------------ state
    def state(self) -> dict:
        """State to persist and restore with :meth:`restore`: damage [H], the residues
        concatenated with their offsets [H + 1], counted time [s], closed cycles."""
        sizes = np.array([r.size for r in self.residue], dtype=np.int64)
        return {"damage": self.damage.copy(),
                "residue_values": (np.concatenate(self.residue) if sizes.sum()
                                   else np.zeros(0)),
                "residue_offsets": np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64),
                "duration_s": self.duration, "cycles": self.cycles}

    def restore(self, state: dict) -> None:
        """Adopt a :meth:`state`; raises ValueError when it does not fit these hot spots."""
        dmg = np.asarray(state["damage"], float)
        values = np.asarray(state["residue_values"], float)
        offsets = np.asarray(state["residue_offsets"], np.int64)
        if dmg.shape != (self.spots.count,) or offsets.shape != (self.spots.count + 1,):
            raise ValueError(f"state has {dmg.size} hot spots, this model {self.spots.count}")
        if not np.all(np.isfinite(dmg)) or np.any(dmg < 0):
            raise ValueError("state damage must be finite and >= 0")
        if offsets[0] != 0 or offsets[-1] != values.size or np.any(np.diff(offsets) < 0):
            raise ValueError("state residue offsets are inconsistent")
        if not np.all(np.isfinite(values)):
            raise ValueError("state residue must be finite")
        duration = float(state["duration_s"])
        if not (math.isfinite(duration) and duration >= 0):
            raise ValueError("state duration must be finite and >= 0")
        self.damage = dmg.copy()
        self.residue = [values[a:b].copy() for a, b in zip(offsets[:-1], offsets[1:],
                                                           strict=True)]
        self.duration = duration
        self.cycles = float(state.get("cycles", 0.0))


@dataclass(frozen=True)
class LevelTable:
    """Damage per (pipe, node level), worst point of the circumference."""

    z: NDArray
    pipe: NDArray
    #: Worst damage over the level's points [-], its damage per year [1/year], life [years].
    damage: NDArray
    damage_per_year: NDArray
    life_years: NDArray
    curve: NDArray
    #: Index of the worst hot spot of the level, and its angle [rad].
    worst: NDArray
    angle: NDArray


def level_table(spots: HotSpots, damage: NDArray, duration: float) -> LevelTable:
    """Worst damage per level and pipe from damage per hot spot [-] over ``duration`` [s]."""
    p = spots.points
    d = np.asarray(damage, float).reshape(-1, p)
    worst_local = np.argmax(d, axis=1)
    worst = np.arange(d.shape[0]) * p + worst_local
    dmg = d[np.arange(d.shape[0]), worst_local]
    per_year = dmg * SECONDS_PER_YEAR / duration if duration > 0 else np.full(dmg.size, np.nan)
    with np.errstate(divide="ignore"):
        life = np.where(per_year > 0, 1.0 / np.where(per_year > 0, per_year, 1.0), np.inf)
    curve = np.array([spots.curves[g].label for g in spots.pipe[worst]])
    return LevelTable(spots.z[worst], spots.pipe[worst], dmg, per_year, life, curve, worst,
                      spots.angle[worst])
