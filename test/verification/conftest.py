"""Fixtures for the verification tests: a pinned beam under *uniform* effective tension.

The engine derives the riser's top tension from ``top_tension_ratio`` times the submerged
weight, so a uniform tension needs weight zero, which also makes the tension zero. There is no
case key (yet) for a top tension in newtons. These fixtures therefore build the structure with
:func:`assembly.assemble` at zero gravity (bending stiffness, mass, pinned boundary conditions)
and add the geometric stiffness of a constant tension from :func:`beam.geometric_stiffness`,
scattered onto the riser's x and y dofs. Everything else (Morison drag from a current table,
the static Newton solve, the mass matrix) is the engine's own.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np
import pytest
import scipy.sparse as sp

from drillriser_ros.model import Case, with_overrides
from drillriser_ros.model.assembly import RISER, Structure, X, Y, assemble
from drillriser_ros.model.beam import geometric_stiffness
from drillriser_ros.model.sections import pipe_areas
from drillriser_ros.model.tension import TensionProfile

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
        "mesh.elements": elements,
        "environment.current.profile": [[0.0, speed, 0.0], [span, speed, 0.0]],
    })


def with_uniform_tension(structure: Structure, tension: float) -> Structure:
    """``structure`` with the geometric stiffness of a constant tension [N] on the riser."""
    z = structure.z
    h = np.diff(z)
    kg = geometric_stiffness(z[:-1], h, lambda zz: np.full_like(zz, tension))
    n, ndn = structure.nodes, structure.dofs_per_node
    e = np.arange(n - 1)
    rows, cols = [], []
    for comp in (X, Y):
        b = 4 * RISER + 2 * comp
        dofs = np.stack([e * ndn + b, e * ndn + b + 1, (e + 1) * ndn + b,
                         (e + 1) * ndn + b + 1], axis=1)
        rows.append(np.repeat(dofs, 4, axis=1).ravel())
        cols.append(np.tile(dofs, (1, 4)).ravel())
    vals = np.concatenate([kg.ravel(), kg.ravel()])
    k_geo = sp.csr_matrix((vals, (np.concatenate(rows), np.concatenate(cols))),
                          shape=(structure.ndof, structure.ndof))
    return dataclasses.replace(
        structure, stiffness=(structure.stiffness + k_geo).tocsr(),
        riser_tension=TensionProfile(structure.z[-1], tension, 0.0))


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
        # gravity 0 gives zero tension from assemble(); the constant tension is added here
        structure = assemble(case)
        assert structure.riser_tension.top_tension == 0.0
        return with_uniform_tension(structure, tension)
    return build
