"""Section properties, mass and submerged weight per unit length of riser and drillstring."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..case.schema import Case, Pipe


@dataclass(frozen=True)
class Section:
    """Derived properties of a pipe section (all per unit length where it applies)."""

    #: Outer diameter [m].
    outer_diameter: float
    #: Inner diameter [m].
    inner_diameter: float
    #: Steel cross-section area [m^2].
    area: float
    #: Area enclosed by the outer surface [m^2].
    outer_area: float
    #: Bore area [m^2].
    inner_area: float
    #: Second moment of area [m^4].
    second_moment: float
    #: Bending stiffness EI [N m^2].
    bending_stiffness: float
    #: Structural + contents + added mass per length used for inertia [kg/m].
    mass_per_length: float
    #: Steel mass per length [kg/m].
    steel_mass_per_length: float
    #: Submerged (effective) weight per length, buoyancy modules included where they are [N/m].
    submerged_weight: float
    #: Yield strength [Pa].
    yield_strength: float
    #: Diameter seen by drag, inertia and added mass [m].
    hydrodynamic_diameter: float = 0.0
    #: Buoyancy-module material volume per length [m^3/m] (0 on bare joints).
    module_volume: float = 0.0
    #: Outer diameter of the buoyancy modules [m] (the pipe's outer diameter when bare).
    module_diameter: float = 0.0
    #: Buoyancy-module material mass per length [kg/m] (included in mass_per_length).
    module_mass_per_length: float = 0.0


def pipe_areas(pipe: Pipe) -> tuple[float, float, float, float, float]:
    """(inner diameter [m], steel area, outer area, inner area [m^2], I [m^4]) of a pipe."""
    d_o = pipe.outer_diameter
    d_i = d_o - 2.0 * pipe.wall_thickness
    a_o = math.pi / 4.0 * d_o**2
    a_i = math.pi / 4.0 * d_i**2
    second = math.pi / 64.0 * (d_o**4 - d_i**4)
    return d_i, a_o - a_i, a_o, a_i, second


def buoyed_fraction(case: Case, lo: NDArray, hi: NDArray) -> NDArray:
    """Fraction [-] of each interval [lo, hi] of the riser (heights [m]) that is buoyed."""
    r = case.riser
    z_b = min(r.buoyancy_bottom, case.water_depth)
    z_t = min(r.buoyancy_top, case.water_depth)
    lo = np.asarray(lo, float)
    hi = np.asarray(hi, float)
    overlap = np.maximum(np.minimum(hi, z_t) - np.maximum(lo, z_b), 0.0)
    length = hi - lo
    return np.where(length > 0, overlap / np.where(length > 0, length, 1.0), 0.0)


def annulus_gap(case: Case) -> float:
    """Radial gap G between riser bore and drillstring outer surface [m] (Eq. 6)."""
    d_i = case.riser.outer_diameter - 2.0 * case.riser.wall_thickness
    return (d_i - case.drillstring.outer_diameter) / 2.0


def buoyancy_module(case: Case) -> tuple[float, float, float]:
    """(volume per length [m^3/m], outer diameter [m], mass per length [kg/m]) of the modules.

    The modules give the net uplift asked for, B_f x the bare joint's weight in seawater:
    (rho_w - rho_f) V_f g = B_f (rho_s - rho_w) A_s g, so V_f = B_f (rho_s - rho_w) A_s /
    (rho_w - rho_f) (independent of g). They are annular shells around the pipe:
    D_b = sqrt(D_o^2 + 4 V_f / pi). Mass rho_f V_f.
    """
    r, fl = case.riser, case.fluids
    _, a_s, _, _, _ = pipe_areas(r)
    if r.buoyancy_factor <= 0:
        return 0.0, r.outer_diameter, 0.0
    volume = r.buoyancy_factor * (r.density - fl.seawater_density) * a_s / \
        (fl.seawater_density - r.buoyancy_density)
    diameter = math.sqrt(r.outer_diameter**2 + 4.0 * volume / math.pi)
    return volume, diameter, r.buoyancy_density * volume


def riser_section(case: Case, buoyed: bool = False) -> Section:
    """Riser section; ``buoyed`` adds the buoyancy modules (uplift, mass and diameter).

    Submerged weight w = (rho_s - rho_w) A_s g (1 - B_f [if buoyed]) + (rho_mud - rho_w) A_i g:
    the whole bore is counted as mud, the drillstring's own volume being carried by the
    drillstring's weight in mud (see docs/model.md, "Weights"). The modules' net uplift
    B_f (rho_s - rho_w) A_s g is their buoyancy minus their own weight.
    Mass for inertia: steel + annulus mud + modules [if buoyed] + seawater added mass
    rho_w (C_m - 1) pi/4 D_h^2, with D_h the hydrodynamic diameter (bare: the outer diameter
    or ``riser.hydrodynamic_diameter``; buoyed: the module diameter or
    ``riser.buoyed_hydrodynamic_diameter``).
    """
    r, fl, g = case.riser, case.fluids, case.gravity
    d_i, a_s, a_o, a_i, second = pipe_areas(r)
    bare = (r.density - fl.seawater_density) * a_s * g
    uplift = r.buoyancy_factor * bare if buoyed else 0.0
    w = bare - uplift + (fl.mud_density - fl.seawater_density) * a_i * g
    ds_area = 0.0
    if case.drillstring.enabled:
        ds_area = math.pi / 4.0 * case.drillstring.outer_diameter**2
    volume, d_mod, m_mod = buoyancy_module(case) if buoyed else (0.0, r.outer_diameter, 0.0)
    if buoyed:
        d_h = r.buoyed_hydrodynamic_diameter or d_mod
    else:
        d_h = r.hydrodynamic_diameter or r.outer_diameter
    added = fl.seawater_density * (fl.inertia_coefficient - 1.0) * math.pi / 4.0 * d_h**2
    mass = r.density * a_s + fl.mud_density * (a_i - ds_area) + m_mod + added
    return Section(r.outer_diameter, d_i, a_s, a_o, a_i, second, r.youngs_modulus * second, mass,
                   r.density * a_s, w, r.yield_strength, d_h, volume, d_mod, m_mod)


def drillstring_section(case: Case) -> Section:
    """Drillstring section: steel in mud inside and out.

    Submerged weight w = (rho_s - rho_mud) A_s g. Mass for inertia: steel + bore mud +
    annulus-mud added mass C_a rho_mud A_o.
    """
    d, fl, g = case.drillstring, case.fluids, case.gravity
    d_i, a_s, a_o, a_i, second = pipe_areas(d)
    w = (d.density - fl.mud_density) * a_s * g
    mass = d.density * a_s + fl.mud_density * a_i + d.added_mass_coefficient * fl.mud_density * a_o
    return Section(d.outer_diameter, d_i, a_s, a_o, a_i, second, d.youngs_modulus * second,
                   mass, d.density * a_s, w, d.yield_strength, 0.0, 0.0, d.outer_diameter)
