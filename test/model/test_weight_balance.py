"""The riser's and drillstring's effective weights add up to the system's weight in seawater."""

from __future__ import annotations

import math

from drillriser_ros.case import Case
from drillriser_ros.engine.sections import drillstring_section, pipe_areas, riser_section


def test_effective_weights_sum_to_total_weight_in_seawater() -> None:
    # steel of both pipes + mud in annulus and bore - seawater displaced by the riser,
    # per metre, without buoyancy modules; exact arithmetic identity -> 1e-12 relative
    c = Case()
    g, fl = c.gravity, c.fluids
    _, a_rs, a_ro, a_ri, _ = pipe_areas(c.riser)
    _, a_ds, a_do, a_di, _ = pipe_areas(c.drillstring)
    total = (c.riser.density * a_rs + c.drillstring.density * a_ds
             + fl.mud_density * (a_ri - a_do + a_di) - fl.seawater_density * a_ro) * g
    parts = riser_section(c).submerged_weight + drillstring_section(c).submerged_weight
    assert math.isclose(parts, total, rel_tol=1e-12)


def test_section_properties_match_reference() -> None:
    # REFERENCE.md: riser A = 0.03086 m^2, I = 1.0218e-3 m^4, EI = 2.146e8 N m^2;
    # drillstring A = 4.035e-3 m^2, I = 9.93e-6 m^4, EI = 2.086e6 N m^2 (4 significant figures)
    c = Case()
    r, d = riser_section(c), drillstring_section(c)
    for got, want in ((r.area, 0.03086), (r.second_moment, 1.0218e-3),
                      (r.bending_stiffness, 2.146e8), (d.area, 4.035e-3),
                      (d.second_moment, 9.93e-6), (d.bending_stiffness, 2.086e6)):
        assert math.isclose(got, want, rel_tol=1e-3)
