"""Telescopic-joint and tensioner stroke from the riser's shape, stretch, heave and tide (numpy).

Sign: the *extension* e [m] is positive when the telescopic joint's inner barrel strokes out
of the outer barrel (the joint lengthens) and the tension ring moves down relative to the
vessel: the tensioners' *down-stroke*. Negative is the *up-stroke* (the joint collapses).
Both are zero at the space-out position: still water, zero offset, the case's top tension,
each device at mid-stroke.

    e = S - d + heave + tide

* S = integral over the riser span of 1/2 (x'^2 + y'^2) dz: the geometric set-down of the
  riser top, an inextensible riser's length taken up by its lateral shape (trapezoid rule
  over the span's node levels, slopes from the snapshot);
* d = integral over the span of (T_e - T_e,ref) / EA dz: the change of the riser's elastic
  stretch with the effective tension relative to the space-out state, EA of the riser's
  main tube (steel wall, ``riser.youngs_modulus`` x wall area; buoyancy modules and
  auxiliary lines carry no axial load here);
* heave [m] (positive up) of the riser top, and the tide [m] above the space-out sea level.

A check compares e + a (down) and -e + a (up), a the wave-frequency heave amplitude added
offline (0 live, where the measured heave is in e), with half of each device's total
stroke less the margin. Definitions and sources: docs/operability.md, "Stroke".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..case.schema import Case, Stroke
from ..engine.postpro import Snapshot
from ..engine.sections import pipe_areas
from ..engine.tension import riser_tension

#: The stroke limits, in the order a tie is reported: (device, direction).
STROKE_LIMITS = (("telescopic_joint", "down"), ("telescopic_joint", "up"),
                 ("tensioner", "down"), ("tensioner", "up"))


def trapezoid_weights(z: NDArray) -> NDArray:
    """Weights w of the trapezoid rule over node heights ``z`` [m]: integral = w . values."""
    dz = np.diff(np.asarray(z, float))
    w = np.zeros(dz.size + 1)
    w[:-1] += 0.5 * dz
    w[1:] += 0.5 * dz
    return w


def trapezoid(values: NDArray, z: NDArray) -> float:
    """Trapezoid-rule integral of ``values`` over the node heights ``z`` [m]."""
    return float(np.dot(trapezoid_weights(z), np.asarray(values, float)))


def set_down(z: NDArray, slope: NDArray) -> float:
    """Geometric set-down S = integral of 1/2 (x'^2 + y'^2) dz [m] over heights ``z`` [m]
    for slopes ``slope`` [n, 2] [-] (positive: the top drops)."""
    s = np.asarray(slope, float)
    return trapezoid(0.5 * (s[:, 0] ** 2 + s[:, 1] ** 2), z)


def elastic_stretch(z: NDArray, effective_tension: NDArray, reference_tension: NDArray,
                    axial_stiffness: float) -> float:
    """Change of elastic length d = integral of (T_e - T_e,ref) / EA dz [m] (positive: the
    riser is longer than at space-out); tensions [N] at heights ``z`` [m], EA [N]."""
    dt = np.asarray(effective_tension, float) - np.asarray(reference_tension, float)
    return trapezoid(dt, z) / axial_stiffness


def riser_axial_stiffness(case: Case) -> float:
    """EA [N] of the riser's main tube: Young's modulus x steel wall area."""
    return case.riser.youngs_modulus * pipe_areas(case.riser)[1]


@dataclass(frozen=True)
class StrokeReference:
    """What the stroke of a snapshot is measured against: the space-out state."""

    #: Node heights [m] the reference tension is given at (a structure's ``z``).
    z: NDArray
    #: Effective tension of the space-out state at those heights [N] (the case's top
    #: tension and mud; independent of offset and current in this model).
    tension: NDArray
    #: The riser span's node levels and their trapezoid weights [m].
    span: slice
    weights: NDArray
    #: EA of the riser's main tube [N].
    axial_stiffness: float
    #: Tide [m] and wave-frequency heave amplitude [m] of the case.
    tide: float
    heave_amplitude: float
    #: The case's stroke settings.
    settings: Stroke


def stroke_reference(case: Case, z: NDArray, span: slice) -> StrokeReference:
    """The :class:`StrokeReference` of ``case`` at node heights ``z`` [m] (a structure's or a
    snapshot's) whose levels ``span`` are the riser's."""
    tension = np.asarray(riser_tension(case)(z), float)
    return StrokeReference(z, tension, span, trapezoid_weights(z[span]),
                           riser_axial_stiffness(case),
                           float(case.environment.tide), float(case.vessel.heave_amplitude),
                           case.stroke)


@dataclass(frozen=True)
class StrokeState:
    """The stroke demand of one riser state [m]."""

    #: Geometric set-down S (positive: the riser top drops).
    set_down: float
    #: Change of elastic stretch d (positive: the riser is longer).
    stretch: float
    #: Heave of the riser top (positive up) and tide.
    heave: float
    tide: float
    #: Wave-frequency amplitude added to both directions (0 live).
    dynamic: float
    #: Stroke settings (totals, margin).
    settings: Stroke

    @property
    def extension(self) -> float:
        """e = S - d + heave + tide [m]: positive strokes the inner barrel out (down-stroke)."""
        return self.set_down - self.stretch + self.heave + self.tide

    @property
    def down(self) -> float:
        """Down-stroke demand e + a [m] (tension ring down, telescopic joint extending)."""
        return self.extension + self.dynamic

    @property
    def up(self) -> float:
        """Up-stroke demand -e + a [m] (telescopic joint collapsing)."""
        return -self.extension + self.dynamic

    def available(self, device: str) -> float:
        """Stroke available from mid-stroke either way, less the margin [m]."""
        return 0.5 * getattr(self.settings, device) - self.settings.margin

    def utilisations(self) -> dict[tuple[str, str], float]:
        """Demand / available per (device, direction) of :data:`STROKE_LIMITS` [-]."""
        out = {}
        for device, direction in STROKE_LIMITS:
            room = self.available(device)
            demand = self.down if direction == "down" else self.up
            out[(device, direction)] = demand / room if room > 0 else math.inf
        return out

    def governing(self) -> tuple[str, str, float]:
        """(device, direction, utilisation) of the limit nearest to being used up."""
        u = self.utilisations()
        key = max(STROKE_LIMITS, key=lambda k: u[k])
        return key[0], key[1], u[key]


def stroke_state(snap: Snapshot, ref: StrokeReference, heave: float = 0.0,
                 dynamic: float | None = None) -> StrokeState:
    """The :class:`StrokeState` of ``snap`` over its riser span.

    ``heave`` [m] is the riser top's heave (positive up; the live heave), ``dynamic`` [m] the
    amplitude added to both directions (default the case's ``vessel.heave_amplitude``).
    """
    span = snap.riser_span
    if span != ref.span:
        raise ValueError("the stroke reference was made for another mesh")
    w = ref.weights
    sq = snap.riser.slope[span] ** 2
    s = 0.5 * float(np.dot(w, sq[:, 0] + sq[:, 1]))
    d = float(np.dot(w, snap.riser.effective_tension[span] - ref.tension[span])) \
        / ref.axial_stiffness
    a = ref.heave_amplitude if dynamic is None else float(dynamic)
    return StrokeState(s, d, float(heave), ref.tide, a, ref.settings)


def stroke_summary(state: StrokeState) -> dict[str, float | str]:
    """Summary entries of a :class:`StrokeState` (SI units in the key names)."""
    device, direction, u = state.governing()
    st = state.settings
    return {"set_down_m": state.set_down, "elastic_stretch_m": state.stretch,
            "heave_m": state.heave, "tide_m": state.tide,
            "heave_amplitude_m": state.dynamic, "extension_m": state.extension,
            "down_stroke_m": state.down, "up_stroke_m": state.up,
            "telescopic_joint_available_m": state.available("telescopic_joint"),
            "tensioner_available_m": state.available("tensioner"),
            "telescopic_joint_total_m": st.telescopic_joint, "tensioner_total_m": st.tensioner,
            "margin_m": st.margin, "utilisation": u, "governing": f"{device}_{direction}"}
