"""Physical plausibility of a case and of live inputs: the rules that need the engine's formulas.

* **waves**: period at least :data:`MIN_WAVE_PERIOD`; steepness H/L at most
  :data:`BREAKING_STEEPNESS` (1/7) with L = 2 pi / k from the finite-depth dispersion
  relation of :func:`~drillriser_ros.engine.waves.wave_number`;
* **tensions**: the riser's static effective tension at the wellhead at least
  :data:`MIN_WELLHEAD_TENSION`; the drillstring's top (hook) tension positive.

Offline (case files, ``--set``) a broken rule is a :class:`~drillriser_ros.case.ConfigError`
naming the dotted key (:func:`check_physics`, run by the case loader and by every
:class:`~drillriser_ros.engine.twin.Twin`); live, the node rejects a wave (``sea_state/wave``)
by the same rule and reports an operating setting that compresses the riser as WARN
(:func:`wellhead_tension_status`). The size bounds that need no physics are in
:mod:`drillriser_ros.case.checks`.
"""

from __future__ import annotations

import math

from ..case.schema import Case, ConfigError
from .tension import drillstring_tension, riser_tension
from .waves import wave_number

# ---------------------------------------------------------------- named limits and sources
#: Largest wave steepness H/L [-]: the Stokes/Michell limit of a progressive wave is
#: H/L = 0.142 ~ 1/7 in deep water (Michell 1893); Miche (1944) lowers it to
#: 0.142 tanh(kd) in finite depth, so 1/7 of the finite-depth wavelength is the most a wave
#: can be anywhere. A steeper wave has broken: no regular wave model applies.
BREAKING_STEEPNESS = 1.0 / 7.0


#: Shortest wave period [s] a case or the live wave input may have. Ocean waves that load a
#: riser are gravity waves of 2-25 s; below about 1 s they are wind ripples that carry no
#: load worth modelling (and a period far below the time step cannot be integrated).
MIN_WAVE_PERIOD = 1.0


#: Smallest static effective tension of the riser at the wellhead [N]: the riser must not
#: be in compression at its lower end (common practice; API RP 16Q sizes tension so it is not).
MIN_WELLHEAD_TENSION = 0.0


def _g(value: float) -> str:
    """A number in a message: compact (4 significant digits), never 300 digits."""
    return f"{value:.4g}"


# ---------------------------------------------------------------- waves
def wavelength(period: float, depth: float, gravity: float) -> float:
    """Finite-depth wavelength L = 2 pi / k [m] of a wave of ``period`` [s] in ``depth`` [m]."""
    return 2.0 * math.pi / wave_number(period, depth, gravity)


def wave_problem(height: float, period: float, depth: float, gravity: float,
                 min_period: float = MIN_WAVE_PERIOD,
                 max_steepness: float = BREAKING_STEEPNESS) -> str | None:
    """Why a wave of ``height`` [m] and ``period`` [s] is not a physical wave (None: it is).

    Rules: ``period >= min_period``; ``height / L <= max_steepness`` with L the finite-depth
    wavelength. A zero height is always plausible (no wave); so is any wave without gravity
    (the model then has no waves at all).
    """
    if period < min_period:
        return f"period {_g(period)} s is below the minimum wave period {_g(min_period)} s"
    if height <= 0.0 or gravity <= 0.0:
        return None
    length = wavelength(period, depth, gravity)
    if height > max_steepness * length:
        return (f"height {_g(height)} m is steeper than the breaking limit: H/L = "
                f"{_g(height / length)} > {_g(max_steepness)} (L = {_g(length)} m at "
                f"{_g(period)} s in {_g(depth)} m of water); the largest unbroken wave is "
                f"{_g(max_steepness * length)} m")
    return None


# ---------------------------------------------------------------- tensions
def riser_wellhead_tension(case: Case, top_tension_ratio: float | None = None) -> float:
    """Static effective tension of the riser at the wellhead [N] (z = 0)."""
    return riser_tension(case, top_tension_ratio).bottom_tension


def drillstring_top_tension(case: Case, top_tension_ratio: float | None = None,
                            weight_on_bit: float | None = None) -> float:
    """Drillstring top (hook) effective tension [N]."""
    return drillstring_tension(case, top_tension_ratio, weight_on_bit).top_tension


def tension_problem(case: Case, riser_ratio: float | None = None,
                    drillstring_ratio: float | None = None,
                    weight_on_bit: float | None = None) -> tuple[str, str] | None:
    """(dotted key, reason) of a tension setting that is not plausible, or None.

    The riser must stay in tension at the wellhead (:data:`MIN_WELLHEAD_TENSION`); the
    drillstring's hook load must be positive (a hook cannot push).
    """
    ratio = case.riser.top_tension_ratio if riser_ratio is None else riser_ratio
    t0 = riser_wellhead_tension(case, ratio)
    top = riser_tension(case, ratio).top_tension
    if t0 < MIN_WELLHEAD_TENSION - 1e-9 * max(abs(top), 1.0):
        return ("riser.top_tension_ratio",
                f"riser.top_tension_ratio = {_g(ratio)} leaves the riser in compression at "
                f"the wellhead: static effective tension {_g(t0 / 1e3)} kN < "
                f"{_g(MIN_WELLHEAD_TENSION / 1e3)} kN (top tension {_g(top / 1e3)} kN); "
                f"raise the ratio above {_g(_min_riser_ratio(case))}")
    ds = case.drillstring
    if ds.enabled:
        r = ds.top_tension_ratio if drillstring_ratio is None else drillstring_ratio
        wob = ds.weight_on_bit if weight_on_bit is None else weight_on_bit
        hook = drillstring_top_tension(case, r, wob)


        weight = drillstring_tension(case, r, wob).submerged_weight_total
        if hook < 0.0 or (hook == 0.0 and weight > 0.0):  # weightless: zero is fine
            return ("drillstring.top_tension_ratio",
                    f"drillstring.top_tension_ratio = {_g(r)} with drillstring.weight_on_bit "
                    f"= {_g(wob)} N gives a hook load of {_g(hook / 1e3)} kN: the hook cannot "
                    f"push, the drillstring top tension must be > 0")
    return None


def _min_riser_ratio(case: Case) -> float:
    """Riser top tension ratio giving exactly MIN_WELLHEAD_TENSION at the wellhead [-]."""
    t_at_0 = riser_wellhead_tension(case, 0.0)  # minus the weight below the top
    t_at_1 = riser_wellhead_tension(case, 1.0)
    slope = t_at_1 - t_at_0
    return (MIN_WELLHEAD_TENSION - t_at_0) / slope if slope > 0 else math.inf


def wellhead_tension_status(case: Case, riser_ratio: float, drillstring_ratio: float,
                            weight_on_bit: float) -> tuple[int, str, list[tuple[str, str]]]:
    """(level 0 OK / 1 WARN, message, key-values) of the live ``operating`` check.

    WARN when the operating setting would be refused offline (:func:`tension_problem`):
    the operator may be wrong, the twin keeps running and says so.
    """
    t0 = riser_wellhead_tension(case, riser_ratio)
    kv = [("riser_top_tension_ratio", _g(riser_ratio)),
          ("riser_wellhead_tension_N", _g(t0)),
          ("min_wellhead_tension_N", _g(MIN_WELLHEAD_TENSION)),
          ("drillstring_top_tension_ratio", _g(drillstring_ratio)),
          ("weight_on_bit_N", _g(weight_on_bit))]
    problem = tension_problem(case, riser_ratio, drillstring_ratio, weight_on_bit)
    if problem is None:
        return 0, f"riser in tension at the wellhead ({_g(t0 / 1e3)} kN)", kv
    if problem[0] == "riser.top_tension_ratio":
        msg = (f"operating.riser_top_tension_ratio = {_g(riser_ratio)} leaves the riser in "
               f"compression at the wellhead ({_g(t0 / 1e3)} kN); a case file would be refused "
               f"below {_g(_min_riser_ratio(case))}")
    else:
        hook = drillstring_top_tension(case, drillstring_ratio, weight_on_bit)
        msg = (f"operating.drillstring_top_tension_ratio = {_g(drillstring_ratio)} with "
               f"operating.weight_on_bit = {_g(weight_on_bit)} N gives a hook load of "
               f"{_g(hook / 1e3)} kN (must be > 0)")
    return 1, msg, kv


def check_physics(case: Case) -> None:
    """The wave and tension rules above on a checked case.

    Raises
    ------
    ConfigError
        Naming the dotted key, the value and the rule.
    """
    wave = case.environment.wave
    problem = wave_problem(wave.height, wave.period, case.water_depth, case.gravity)
    if problem is not None:
        key = "environment.wave.period" if "period" in problem.split()[0] else \
            "environment.wave.height"
        raise ConfigError(f"{key}: wave {problem}")
    tension = tension_problem(case)
    if tension is not None:
        raise ConfigError(tension[1])
