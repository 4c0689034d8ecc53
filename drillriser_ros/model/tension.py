"""Effective and true-wall tension along riser and drillstring.

Heights z [m] are measured up from the mudline (wellhead, z = 0) to the sea surface (z = L).
Effective tension T_e(z) = T_top - (submerged weight of the string above z); true wall
tension follows Sparks' relation T_tw = T_e + p_i A_i - p_e A_e.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .config import Case
from .sections import drillstring_section, riser_section


@dataclass(frozen=True)
class TensionProfile:
    """Piecewise-linear effective tension of one string.

    T_e(z) = top_tension - w0 (L - z) + uplift * overlap([z, L], [z_b, z_t]).
    """

    #: Span length L [m].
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

    def __call__(self, z: NDArray | float) -> NDArray:
        """Effective tension [N] at heights z [m]."""
        z = np.asarray(z, dtype=float)
        lo = np.clip(z, self.buoyed_from, self.buoyed_to)
        overlap = np.maximum(self.buoyed_to - lo, 0.0)
        return self.top_tension - self.weight * (self.length - z) + self.uplift * overlap

    @property
    def submerged_weight_total(self) -> float:
        """Submerged weight of the whole string, modules included [N]."""
        return self.weight * self.length - self.uplift * (self.buoyed_to - self.buoyed_from)

    @property
    def bottom_tension(self) -> float:
        """Effective tension at the lower end [N]."""
        return float(self(0.0))


def riser_tension(case: Case, top_tension_ratio: float | None = None) -> TensionProfile:
    """Riser effective tension; top tension = ratio x total submerged weight (Table 1)."""
    ratio = case.riser.top_tension_ratio if top_tension_ratio is None else top_tension_ratio
    length = case.water_depth
    bare = riser_section(case, buoyed=False).submerged_weight
    buoyed = riser_section(case, buoyed=True).submerged_weight
    z_b = min(case.riser.buoyancy_bottom, length)
    z_t = min(case.riser.buoyancy_top, length)
    profile = TensionProfile(length, 0.0, bare, bare - buoyed, z_b, z_t)
    top = ratio * profile.submerged_weight_total
    return TensionProfile(length, top, bare, bare - buoyed, z_b, z_t)


def drillstring_tension(case: Case, top_tension_ratio: float | None = None,
                        weight_on_bit: float | None = None) -> TensionProfile:
    """Drillstring effective tension: T_top = ratio x W - WOB, so T(0) = (ratio - 1) W - WOB."""
    ds = case.drillstring
    ratio = ds.top_tension_ratio if top_tension_ratio is None else top_tension_ratio
    wob = ds.weight_on_bit if weight_on_bit is None else weight_on_bit
    w = drillstring_section(case).submerged_weight
    length = case.water_depth
    return TensionProfile(length, ratio * w * length - wob, w)


def hydrostatic_pressure(density: float, gravity: float, depth: NDArray | float) -> NDArray:
    """Hydrostatic pressure [Pa] at ``depth`` [m] below the free surface of a fluid column."""
    return density * gravity * np.maximum(np.asarray(depth, float), 0.0)


def true_wall_tension(effective: NDArray, p_inner: NDArray, a_inner: float,
                      p_outer: NDArray, a_outer: float) -> NDArray:
    """True wall tension T_tw = T_e + p_i A_i - p_e A_e [N] (Sparks)."""
    return effective + p_inner * a_inner - p_outer * a_outer
