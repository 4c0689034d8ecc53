"""The top-tension advisory: the API RP 16Q minimum and the tension the flex joints need.

:func:`tension_advice` bisects the riser top-tension ratio for the smallest tension that
keeps both mean flex-joint angles within the drilling limit at a given offset and the
present current (static solves through :class:`~.operability.StaticProbe`), and reports it
beside the API RP 16Q §3.3 minimum (:func:`~.limits.case_minimum_top_tension`) and the
present tension. Definitions: docs/operability.md. Numpy only.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from ..engine.integrator import StepFailed
from .limits import Limits, case_minimum_top_tension
from .operability import SOLVE_FAILED, Operability, StaticProbe


@dataclass(frozen=True)
class TensionAdvice:
    """The top-tension advisory at one offset and current."""

    #: API RP 16Q §3.3 minimum slip-ring tension and minimum top tension [N] for the mud
    #: density used.
    api_slip_ring_minimum: float
    api_minimum: float
    #: Mud density [kg/m^3] of the API minimum.
    mud_density: float
    #: Smallest top tension keeping both mean flex-joint angles within the drilling limit
    #: at the offset and current [N] (inf: not reachable up to the searched maximum; the
    #: searched minimum when even that is enough), its ratio and the joint that sets it.
    required: float
    required_ratio: float
    governing: str
    #: Top tension in use [N] and its ratio.
    present: float
    present_ratio: float
    #: Static flex-joint angles at the present tension (upper, lower) [rad].
    angles: tuple[float, float]
    #: Offset (east, north) [m] of the advice.
    offset: tuple[float, float]
    #: Static solves and wall time [s].
    solves: int
    seconds: float

    @property
    def advised(self) -> float:
        """Top tension to set [N]: the larger of the API minimum and the required one."""
        return max(self.api_minimum, self.required)


def tension_advice(twin, limits: Limits, settings: Operability,
                   offset: NDArray | Sequence[float], present_ratio: float,
                   seed: NDArray | None = None) -> TensionAdvice:
    """Bisect the riser top-tension ratio for the mean flex-joint angles at ``offset``.

    The twin's riser top tension is set with ``twin.set_operating`` during the search and
    put back to ``present_ratio`` afterwards; the twin's state is not used. Angles are
    assumed to fall as tension rises (checked at both ends of the range: a range where
    the top of it is not enough reports inf). ``seed`` starts the first solve (default:
    the twin's present displacements).
    """
    t0 = time.perf_counter()
    case = twin.case
    drilling = replace(limits, mode="drilling")
    alpha = drilling.mean_flex_joint_angle
    off = np.asarray(offset, float).reshape(2)
    tsr, tmin = case_minimum_top_tension(case, drilling)
    solves = 0
    probe = StaticProbe(twin, keep=1)  # warm start: the last tension's solution
    probe.seed(twin.state.u if seed is None else seed)

    def angles_at(ratio: float) -> tuple[float, float, float]:
        nonlocal solves
        twin.set_operating(riser_top_tension_ratio=ratio)
        solves += 1
        snap = probe.solve(off)
        return snap.upper_joint_angle, snap.lower_joint_angle, twin.riser_top_tension

    try:
        up0, low0, t_present = angles_at(present_ratio)

        def worst(ratio: float) -> tuple[float, str, float]:
            try:
                up, low, t = angles_at(ratio)
            except StepFailed:
                return math.inf, SOLVE_FAILED, math.nan
            if up >= low:
                return up, "upper_flex_joint_mean_angle", t
            return low, "lower_flex_joint_mean_angle", t

        def search() -> tuple[float, float, str]:
            """(required tension [N], its ratio, governing joint)."""
            lo, hi = settings.tension_ratio_min, settings.tension_ratio_max
            name_p = ("upper_flex_joint_mean_angle" if up0 >= low0 else
                      "lower_flex_joint_mean_angle")
            inside = lo < present_ratio < hi
            if inside and max(up0, low0) <= alpha:  # enough now: the answer is below
                top = (present_ratio, t_present, name_p)
            else:
                a, nm, t = worst(hi)
                if a > alpha:
                    return math.inf, math.inf, nm
                top = (hi, t, nm)
            if inside and max(up0, low0) > alpha:  # not enough now: the answer is above
                bottom = present_ratio
            else:
                a, nm, t = worst(lo)
                if a <= alpha:
                    return t, lo, nm
                bottom = lo
            hi, t_hi, name = top
            lo = bottom
            while hi - lo > settings.tension_tolerance * hi:
                mid = 0.5 * (lo + hi)
                a, nm, t = worst(mid)
                if a <= alpha:
                    hi, t_hi, name = mid, t, nm
                else:
                    lo = mid
            return t_hi, hi, name

        req, req_ratio, name = search()
    finally:
        twin.set_operating(riser_top_tension_ratio=present_ratio)
    return TensionAdvice(tsr, tmin, case.fluids.mud_density, float(req), float(req_ratio), name,
                         float(t_present), float(present_ratio), (up0, low0),
                         (float(off[0]), float(off[1])), solves, time.perf_counter() - t0)
