"""Physical plausibility and size bounds of a case and of live inputs (pure Python + numpy).

Ranges on single fields (model/config.py) cannot say that a 30 m wave of period 1e-6 s is
not a wave, that a top tension ratio of 1e-300 leaves the riser in compression at the
wellhead, or that an element length of 0.01 m over 2000 m asks for more memory than the
machine has. The rules here do, each with a named limit and its source:

* **waves**: period at least :data:`MIN_WAVE_PERIOD`; steepness H/L at most
  :data:`BREAKING_STEEPNESS` (1/7) with L = 2 pi / k from the finite-depth dispersion
  relation of :func:`~drillriser_ros.model.waves.wave_number`;
* **tensions**: the riser's static effective tension at the wellhead at least
  :data:`MIN_WELLHEAD_TENSION`; the drillstring's top (hook) tension positive;
* **sizes**: at most :data:`MAX_MESH_NODES` node levels, a time step of at least
  :data:`MIN_TIME_STEP`, and an offline run of at most :data:`MAX_RUN_STEPS` steps whose
  result arrays fit in :data:`MAX_RUN_MEMORY` bytes.

Offline (case files, ``--set``) a broken rule is a :class:`~.config.ConfigError` naming the
dotted key; live, the node rejects a wave (``sea_state/wave``) by the same rule and reports an
operating setting that compresses the riser as WARN (:func:`wellhead_tension_status`).
"""

from __future__ import annotations

import math

from .config import Case, ConfigError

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
#: Most node levels of a mesh [-]. Measured on this project's machine (2 shared cores): the
#: static solve takes 0.2 s at 201 levels, 5.6 s at 2001 and 10.5 s at 5001, a step 2, 26 and
#: 50 ms; 20 001 levels ran 162 s and failed. 5001 keeps a case within a minute to start and
#: the live twin within real time at 0.1 s steps.
MAX_MESH_NODES = 5001
#: Memory per node level of the engine [bytes] (structure, banded matrices, work arrays:
#: 17 kB measured as RSS growth between 201 and 5001 levels; rounded up).
ENGINE_BYTES_PER_NODE = 20_000
#: Smallest time step [s]: 1e-4 s already resolves the shortest wave (1 s) 10 000 times.
MIN_TIME_STEP = 1e-4
#: Most time steps of one offline run [-] (about 3 h at 1 ms a step).
MAX_RUN_STEPS = 10_000_000
#: Largest memory an offline run may need for its results [bytes] (2 GiB).
MAX_RUN_MEMORY = 2 << 30
#: Per-step channels and per-node quantities the offline run keeps (model/analysis.py:
#: 13 series + time + iterations every step; 8 riser + 5 drillstring quantities over the
#: analysis window).
#: Longest case name [characters] (it labels outputs, logs and diagnostics; one line).
MAX_NAME_LENGTH = 200
RUN_SERIES_PER_STEP = 15
RUN_QUANTITIES_PER_NODE = 13


def _g(value: float) -> str:
    """A number in a message: compact (4 significant digits), never 300 digits."""
    return f"{value:.4g}"


# ---------------------------------------------------------------- waves
def wavelength(period: float, depth: float, gravity: float) -> float:
    """Finite-depth wavelength L = 2 pi / k [m] of a wave of ``period`` [s] in ``depth`` [m]."""
    from .waves import wave_number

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
    from .tension import riser_tension

    return riser_tension(case, top_tension_ratio).bottom_tension


def drillstring_top_tension(case: Case, top_tension_ratio: float | None = None,
                            weight_on_bit: float | None = None) -> float:
    """Drillstring top (hook) effective tension [N]."""
    from .tension import drillstring_tension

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
    from .tension import riser_tension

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
        from .tension import drillstring_tension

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


# ---------------------------------------------------------------- sizes
def mesh_nodes(case: Case) -> int:
    """Node levels the mesh of ``case`` will have (before anything is allocated)."""
    if case.mesh.elements:
        return case.mesh.elements + 1
    return max(1, math.ceil(case.water_depth / case.mesh.element_length - 1e-9)) + 1


def run_memory(nodes: int, steps: int, window_steps: int) -> int:
    """Bytes an offline run keeps: engine + per-step series + per-node window quantities."""
    return (nodes * ENGINE_BYTES_PER_NODE + steps * RUN_SERIES_PER_STEP * 8
            + window_steps * nodes * RUN_QUANTITIES_PER_NODE * 8)


def _mib(n: float) -> str:
    return f"{n / 2**20:.3g} MiB"


def check_run_budget(case: Case, steps: int, window_steps: int) -> None:
    """Refuse an offline run of ``steps`` steps (``window_steps`` analysed) that would not
    finish or not fit: at most :data:`MAX_RUN_STEPS`, results within :data:`MAX_RUN_MEMORY`.

    Raises
    ------
    ConfigError
        Naming ``time.step`` / ``time.duration_periods`` / ``time.window_periods``.
    """
    if steps > MAX_RUN_STEPS:
        raise ConfigError(
            f"time.duration_periods x environment.wave.period / time.step = {steps} steps is "
            f"more than {MAX_RUN_STEPS}: raise time.step ({_g(case.time.step)} s) or shorten "
            f"time.duration_periods ({_g(case.time.duration_periods)})")
    need = run_memory(mesh_nodes(case), steps, window_steps)
    if need > MAX_RUN_MEMORY:
        raise ConfigError(
            f"the run would need about {_mib(need)} for its results (limit "
            f"{_mib(MAX_RUN_MEMORY)}): {window_steps} analysed steps x {mesh_nodes(case)} node "
            f"levels; raise time.step ({_g(case.time.step)} s), shorten time.window_periods "
            f"({_g(case.time.window_periods)}) or coarsen the mesh")


# ---------------------------------------------------------------- the case
def check_plausible(case: Case) -> None:
    """Every rule above on a validated case (called by :func:`~.config.check_case`).

    Raises
    ------
    ConfigError
        Naming the dotted key, the value and the rule.
    """
    if len(case.name) > MAX_NAME_LENGTH or not case.name.isprintable():
        raise ConfigError(f"name: must be at most {MAX_NAME_LENGTH} printable characters "
                          f"(got {len(case.name)} characters)")
    nodes = mesh_nodes(case)
    if nodes > MAX_MESH_NODES:
        key = (f"mesh.elements = {case.mesh.elements}" if case.mesh.elements else
               f"mesh.element_length = {_g(case.mesh.element_length)} m")
        raise ConfigError(
            f"{key} gives {nodes} node levels over {_g(case.water_depth)} m, more than "
            f"{MAX_MESH_NODES} (about {_mib(nodes * ENGINE_BYTES_PER_NODE)} for the engine "
            f"alone and minutes per static solve); the finest element length here is "
            f"{_g(case.water_depth / (MAX_MESH_NODES - 1))} m")
    if case.time.step < MIN_TIME_STEP:
        raise ConfigError(f"time.step = {_g(case.time.step)} s is below the minimum "
                          f"{_g(MIN_TIME_STEP)} s")
    wave = case.environment.wave
    problem = wave_problem(wave.height, wave.period, case.water_depth, case.gravity)
    if problem is not None:
        key = "environment.wave.period" if "period" in problem.split()[0] else \
            "environment.wave.height"
        raise ConfigError(f"{key}: wave {problem}")
    tension = tension_problem(case)
    if tension is not None:
        raise ConfigError(tension[1])
