"""Section properties, mass and submerged weight per unit length of riser and drillstring."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .config import Case, Pipe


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


def pipe_areas(pipe: Pipe) -> tuple[float, float, float, float, float]:
    """(inner diameter [m], steel area, outer area, inner area [m^2], I [m^4]) of a pipe."""
    d_o = pipe.outer_diameter
    d_i = d_o - 2.0 * pipe.wall_thickness
    a_o = math.pi / 4.0 * d_o**2
    a_i = math.pi / 4.0 * d_i**2
    second = math.pi / 64.0 * (d_o**4 - d_i**4)
    return d_i, a_o - a_i, a_o, a_i, second


def annulus_gap(case: Case) -> float:
    """Radial gap G between riser bore and drillstring outer surface [m] (Eq. 6)."""
    d_i = case.riser.outer_diameter - 2.0 * case.riser.wall_thickness
    return (d_i - case.drillstring.outer_diameter) / 2.0


def riser_section(case: Case, buoyed: bool = False) -> Section:
    """Riser section; ``buoyed`` applies the buoyancy-module uplift to the submerged weight.

    Submerged weight w = (rho_s - rho_w) A_s g (1 - B_f [if buoyed]) + (rho_mud - rho_w) A_i g:
    the whole bore is counted as mud, the drillstring's own volume being carried by the
    drillstring's weight in mud (see docs/model.md, "Weights").
    Mass for inertia: steel + annulus mud + seawater added mass rho_w (C_m - 1) A_hydro.
    """
    r, fl, g = case.riser, case.fluids, case.gravity
    d_i, a_s, a_o, a_i, second = pipe_areas(r)
    bare = (r.density - fl.seawater_density) * a_s * g
    uplift = r.buoyancy_factor * bare if buoyed else 0.0
    w = bare - uplift + (fl.mud_density - fl.seawater_density) * a_i * g
    ds_area = 0.0
    if case.drillstring.enabled:
        ds_area = math.pi / 4.0 * case.drillstring.outer_diameter**2
    d_h = r.hydrodynamic_diameter or r.outer_diameter
    added = fl.seawater_density * (fl.inertia_coefficient - 1.0) * math.pi / 4.0 * d_h**2
    mass = r.density * a_s + fl.mud_density * (a_i - ds_area) + added
    return Section(r.outer_diameter, d_i, a_s, a_o, a_i, second, r.youngs_modulus * second, mass,
                   r.density * a_s, w, r.yield_strength)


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
                   mass, d.density * a_s, w, d.yield_strength)
