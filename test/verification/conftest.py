"""Fixtures for the verification tests: a pinned beam under *uniform* effective tension.

A uniform effective tension needs a weightless beam: the fixtures build the case at zero
gravity and set the riser's top tension in newtons (``riser.top_tension``), which the
public :func:`assembly.assemble` path turns into a constant tension profile. The beams are
bare (no buoyancy modules: ``riser.buoyancy_factor = 0``) on a uniform mesh
(``mesh.joint_element_fraction = 1``), as the closed forms assume. Everything else (Morison
drag from a current table, the static Newton solve, the mass matrix) is the engine's own.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import pytest

from drillriser_ros.case import Case, with_overrides
from drillriser_ros.engine.assembly import Structure, assemble
from drillriser_ros.engine.sections import pipe_areas

#: The closed-form check of the engine issue: T = 2 MN, q = 300 N/m, L = 500 m, EI = 2.146e8.
UNIFORM_TENSION_N = 2.0e6
UNIFORM_LOAD_N_PER_M = 300.0
SPAN_M = 500.0
BENDING_STIFFNESS_NM2 = 2.146e8


def pinned_beam_midspan(tension: float, load: float, span: float, ei: float) -> float:
    """Closed-form mid-span deflection [m] of a pinned tensioned beam under uniform load.

    y_mid = q L^2 / (8 T) - q / (T k^2) (1 - sech(k L / 2)), k = sqrt(T / EI).
    """
    k = math.sqrt(tension / ei)
    x = k * span / 2
    sech = 2 * math.exp(-x) / (1 + math.exp(-2 * x))  # 1/cosh(x) without overflow
    return load * span**2 / (8 * tension) - load / (tension * k**2) * (1 - sech)


def uniform_beam_case(elements: int, load: float = UNIFORM_LOAD_N_PER_M,
                      span: float = SPAN_M, ei: float = BENDING_STIFFNESS_NM2) -> Case:
    """Riser-alone case: zero gravity, pinned ends, EI = ``ei`` and a uniform current whose
    drag 1/2 rho C_d D u^2 equals ``load`` [N/m]."""
    base = Case()
    second_moment = pipe_areas(base.riser)[4]
    fl = base.fluids
    speed = math.sqrt(2 * load / (fl.seawater_density * fl.drag_coefficient *
                                  base.riser.outer_diameter))
    return with_overrides(base, {
        "gravity": 0.0, "water_depth": span, "drillstring.enabled": False,
        "riser.youngs_modulus": ei / second_moment,
        "riser.upper_joint_stiffness": 0.0, "riser.lower_joint_stiffness": 0.0,
        "riser.buoyancy_factor": 0.0, "mesh.elements": elements,
        "mesh.joint_element_fraction": 1.0,
        "environment.current.profile": [[0.0, speed, 0.0], [span, speed, 0.0]],
    })


def with_uniform_tension(case: Case, tension: float) -> Structure:
    """Structure of the weightless ``case`` with a constant effective tension [N]."""
    return assemble(with_overrides(case, {"riser.top_tension": tension}))


@pytest.fixture
def closed_form_midspan() -> Callable[[float, float, float, float], float]:
    """The closed form :func:`pinned_beam_midspan` (tension N, load N/m, span m, EI N m^2)."""
    return pinned_beam_midspan


@pytest.fixture
def beam_case() -> Callable[..., Case]:
    """Factory :func:`uniform_beam_case` ``(elements, load=, span=, ei=) -> Case``."""
    return uniform_beam_case


@pytest.fixture
def uniform_tension_structure() -> Callable[[Case, float], Structure]:
    """Factory ``(case, tension [N]) -> Structure`` with uniform effective tension."""
    def build(case: Case, tension: float = UNIFORM_TENSION_N) -> Structure:
        assert case.gravity == 0.0  # weightless: the top tension is the tension everywhere
        structure = with_uniform_tension(case, tension)
        assert float(structure.riser_tension(0.0)) == tension
        return structure
    return build
