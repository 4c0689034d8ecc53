"""Effective and true-wall tension along riser and drillstring.

Heights z [m] are measured up from the lower flex joint (z = 0) to the sea surface (z = L);
the modelled drillstring may run beyond both (see :mod:`drillriser_ros.engine.ends`).
Effective tension T_e(z) = T_top - (submerged weight of the string above z); true wall
tension follows Sparks' relation T_tw = T_e + p_i A_i - p_e A_e.

The top tension is given either as a ratio of the string's total submerged weight
(``top_tension_ratio``) or in newtons (``top_tension``); :func:`top_tension` resolves which.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..case.schema import Case
from .ends import drillstring_path
from .sections import drillstring_section, riser_section


@dataclass(frozen=True)
class TensionProfile:
    """Piecewise-linear effective tension of one string over [bottom, length].

    T_e(z) = top_tension - w0 (L - z) + uplift * overlap([z, L], [z_b, z_t]), with z clipped
    to the string's extent.
    """

    #: Height of the string's top L [m] (the span length for a string starting at 0).
    length: float
    #: Top effective tension [N].
    top_tension: float
    #: Submerged weight per length without buoyancy modules [N/m].
    weight: float
    #: Buoyancy-module uplift per length where modules are fitted [N/m].
    uplift: float = 0.0
    #: Lower and upper height of the buoyed length [m].
    buoyed_from: float = 0.0
    buoyed_to: float = 0.0
    #: Height of the string's lower end [m].
    bottom: float = 0.0
    #: Weight on bit taken off the hook load [N] (drillstring; 0 for the riser).
    weight_on_bit: float = 0.0

    def __call__(self, z: NDArray | float) -> NDArray:
        """Effective tension [N] at heights z [m] (clipped to [bottom, length])."""
        z = np.clip(np.asarray(z, dtype=float), self.bottom, self.length)
        lo = np.clip(z, self.buoyed_from, self.buoyed_to)
        overlap = np.maximum(self.buoyed_to - lo, 0.0)
        return self.top_tension - self.weight * (self.length - z) + self.uplift * overlap

    @property
    def submerged_weight_total(self) -> float:
        """Submerged weight of the whole string, modules included [N]."""
        return self.weight * (self.length - self.bottom) - \
            self.uplift * (self.buoyed_to - self.buoyed_from)

    @property
    def bottom_tension(self) -> float:
        """Effective tension at the lower end [N]."""
        return float(self(self.bottom))

    @property
    def top_tension_ratio(self) -> float:
        """(Top tension + weight on bit) / total submerged weight [-] (NaN for no weight)."""
        w = self.submerged_weight_total
        return (self.top_tension + self.weight_on_bit) / w if w > 0 else math.nan


def top_tension(weight: float, case_ratio: float, case_newtons: float,
                ratio: float | None = None, newtons: float | None = None) -> float:
    """Top tension [N] from the case's form or an explicit override.

    An explicit ``newtons`` (> 0) wins, then an explicit ``ratio`` (x ``weight`` [N]), then
    the case's ``case_newtons`` (> 0), then ``case_ratio`` x ``weight``.
    """
    if newtons is not None and newtons > 0:
        return float(newtons)
    if ratio is not None:
        return float(ratio) * weight
    if case_newtons > 0:
        return float(case_newtons)
    return float(case_ratio) * weight


def riser_tension(case: Case, top_tension_ratio: float | None = None,
                  top_tension_n: float | None = None) -> TensionProfile:
    """Riser effective tension over [0, L].

    Top tension = ratio x total submerged weight (Table 1) or ``riser.top_tension`` [N];
    the optional arguments override the case (see :func:`top_tension`).
    """
    r = case.riser
    length = case.water_depth
    bare = riser_section(case, buoyed=False).submerged_weight
    buoyed = riser_section(case, buoyed=True).submerged_weight
    z_b = min(r.buoyancy_bottom, length)
    z_t = min(r.buoyancy_top, length)
    profile = TensionProfile(length, 0.0, bare, bare - buoyed, z_b, z_t)
    top = top_tension(profile.submerged_weight_total, r.top_tension_ratio, r.top_tension,
                      top_tension_ratio, top_tension_n)
    return TensionProfile(length, top, bare, bare - buoyed, z_b, z_t)


def drillstring_tension(case: Case, top_tension_ratio: float | None = None,
                        weight_on_bit: float | None = None,
                        top_tension_n: float | None = None) -> TensionProfile:
    """Drillstring effective tension over its modelled extent.

    T_top = H - WOB with the hook load off bottom H = ratio x W (W the submerged weight of
    the modelled string) or ``drillstring.top_tension`` [N]; so T(bottom) = H - W - WOB.
    """
    ds = case.drillstring
    wob = ds.weight_on_bit if weight_on_bit is None else weight_on_bit
    w = drillstring_section(case).submerged_weight
    path = drillstring_path(case)
    hook = top_tension(w * path.length, ds.top_tension_ratio, ds.top_tension,
                       top_tension_ratio, top_tension_n)
    return TensionProfile(path.top, hook - wob, w, bottom=path.bottom, weight_on_bit=wob)


def hydrostatic_pressure(density: float, gravity: float, depth: NDArray | float) -> NDArray:
    """Hydrostatic pressure [Pa] at ``depth`` [m] below the free surface of a fluid column."""
    return density * gravity * np.maximum(np.asarray(depth, float), 0.0)


def true_wall_tension(effective: NDArray, p_inner: NDArray, a_inner: float,
                      p_outer: NDArray, a_outer: float) -> NDArray:
    """True wall tension T_tw = T_e + p_i A_i - p_e A_e [N] (Sparks)."""
    return effective + p_inner * a_inner - p_outer * a_outer
