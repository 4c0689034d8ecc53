"""``drillriser simulate CASE.yaml --out DIR``: the paper's time-domain analysis.

Runs :func:`drillriser_ros.engine.analysis.simulate` for ``time.duration_periods`` wave periods
and takes envelopes over the last ``time.window_periods`` (paper: 100 and 20; override with
``--duration-periods`` / ``--window-periods``). Writes ``DIR/envelope.csv``,
``DIR/timeseries.csv``, ``DIR/summary.json`` and figures in ``DIR/figures/``; with
``--compare-riser-alone`` the case is run again with ``drillstring.enabled = false`` for the
Fig. 2(c) comparison (``DIR/envelope_riser_alone.csv``, ``figures/compare_riser_alone.png``).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..assessments.limits import model_validity_summary
from ..assessments.stack import stack_moments, stack_reference
from ..assessments.stroke import stroke_reference, stroke_state
from ..case.checks import with_overrides
from ..case.schema import Case
from ..engine.analysis import SERIES, SimulationResult, simulate
from ..engine.twin import Twin
from ..errors import UserError
from ..io import figures
from ..io.progress import ProgressBar
from ..io.tables import write_csv, write_json
from ..monitors.safety import StepAlarms
from . import common

NAME = "simulate"
HELP = "time-domain run (waves, current, drill-bit excitation): envelopes, series, figures"
ORDER = 20

#: Called after every time step as ``hook(done_steps, total_steps)``; a hook may read the
#: twin it was made for (``twin.snapshot()``) and may have a ``close()`` method, called once
#: after the run (also when it fails).
StepHook = Callable[[int, int], None]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``drillriser simulate``."""
    common.add_case_arguments(parser)
    parser.add_argument("--duration-periods", type=float, metavar="N",
                        help="simulated duration in wave periods (overrides "
                             "time.duration_periods; paper and default: 100)")
    parser.add_argument("--window-periods", type=float, metavar="N",
                        help="analysis window at the end of the run in wave periods "
                             "(overrides time.window_periods; paper and default: 20)")
    parser.add_argument("--compare-riser-alone", action="store_true",
                        help="run the case again without the drillstring and draw the "
                             "Fig. 2(c) comparison of riser deflection")
    parser.add_argument("--rerun", metavar="FILE.rrd",
                        help="also record the run for the Rerun viewer (open with "
                             "`rerun FILE.rrd`; see docs/rerun.md)")


def step_hooks(args: argparse.Namespace, twin: Twin) -> list[StepHook]:
    """Extra per-step consumers of a run of ``twin`` chosen by the arguments.

    Each is a callable ``hook(done, total)`` reading ``twin.snapshot()``, with an optional
    ``close()``: ``--rerun FILE.rrd`` adds the Rerun recorder.
    """
    if not getattr(args, "rerun", None):
        return []
    # the Rerun recorder: ~0.03 s to import, so only when --rerun asks for it
    from ..io.rerun import RerunUnavailable, SimulateHook

    try:
        return [SimulateHook(args.rerun, twin, alarms=StepAlarms(twin))]
    except (RerunUnavailable, ValueError) as exc:
        raise UserError(f"--rerun: {exc}") from None


@dataclass(frozen=True)
class RunTiming:
    """Where one run's time went: the wall clock, and the CPU time of the engine and of the
    recorders beside it (CPU time, because a loaded machine stretches the wall clock of
    both alike)."""

    #: Wall clock of the time stepping, closing the hooks included [s].
    wall_s: float
    #: CPU time of the engine's steps on the stepping thread, the progress bar and the
    #: hooks' calls excluded [s].
    engine_s: float
    #: CPU time of the hooks [s]: their calls on the stepping thread plus every other
    #: thread of the process (a recorder's logging thread, the Rerun SDK's encoder and file
    #: writer) until the hooks are closed.
    hooks_s: float = 0.0
    #: Whether hooks (a recorder) ran beside the engine.
    hooks: bool = False


class StrokeTracker:
    """Extremes over the analysis window of the stroke (telescopic joint and tensioners) and
    of the wellhead and LMRP-connector moments of a run of ``twin``, called after every step
    as ``tracker(done, total)`` (:mod:`drillriser_ros.assessments.stroke`, :mod:`.stack`).

    The engine has no heave: ``vessel.heave_amplitude`` is added to both directions.
    """

    def __init__(self, twin: Twin) -> None:
        self.twin = twin
        case = twin.case
        s = twin.structure
        self.stroke_ref = stroke_reference(case, s.z, s.riser_span)
        self.stack_ref = stack_reference(case, s.z, s.riser_span)
        period = case.environment.wave.period
        self.window_steps = max(1, int(round(case.time.window_periods * period
                                             / case.time.step)))
        #: Largest value over the window and its time [s], per quantity.
        self.peaks: dict[str, tuple[float, float]] = {}
        self.last = None

    def __call__(self, done: int, total: int) -> None:
        if done <= total - min(total, self.window_steps):
            return
        snap = self.twin.snapshot()
        st = stroke_state(snap, self.stroke_ref)
        m = stack_moments(self.twin.case, snap, self.stack_ref)
        self.last = st
        for name, v in (("set_down_m", st.set_down), ("down_stroke_m", st.down),
                        ("up_stroke_m", st.up), ("wellhead_moment_Nm", m.wellhead_moment),
                        ("lmrp_connector_moment_Nm", m.lmrp_connector_moment)):
            if name not in self.peaks or v > self.peaks[name][0]:
                self.peaks[name] = (float(v), float(snap.t))

    def summary(self) -> dict[str, Any]:
        """``stroke`` and ``stack`` entries of summary.json: window maxima, limits and
        utilisations (empty before the window)."""
        if self.last is None:
            return {}
        p = {k: v[0] for k, v in self.peaks.items()}
        st = self.last
        rooms = {d: st.available(d) for d in ("telescopic_joint", "tensioner")}
        device = min(rooms, key=lambda d: rooms[d])
        worst = max(p["down_stroke_m"], p["up_stroke_m"])
        stack = self.stack_ref.stack
        return {
            "stroke": {"max_set_down_m": p["set_down_m"],
                       "max_down_stroke_m": p["down_stroke_m"],
                       "max_up_stroke_m": p["up_stroke_m"],
                       "heave_amplitude_m": st.dynamic, "tide_m": st.tide,
                       "telescopic_joint_available_m": rooms["telescopic_joint"],
                       "tensioner_available_m": rooms["tensioner"],
                       "margin_m": st.settings.margin,
                       "utilisation": worst / rooms[device] if rooms[device] > 0 else None,
                       "governing": f"{device}_"
                       f"{'down' if p['down_stroke_m'] >= p['up_stroke_m'] else 'up'}",
                       "time_of_max_down_stroke_s": self.peaks["down_stroke_m"][1]},
            "stack": {"max_wellhead_moment_Nm": p["wellhead_moment_Nm"],
                      "wellhead_capacity_Nm": stack.wellhead_capacity,
                      "wellhead_utilisation": p["wellhead_moment_Nm"] / stack.wellhead_capacity,
                      "max_lmrp_connector_moment_Nm": p["lmrp_connector_moment_Nm"],
                      "lmrp_connector_capacity_Nm": stack.lmrp_connector_capacity,
                      "lmrp_connector_utilisation":
                      p["lmrp_connector_moment_Nm"] / stack.lmrp_connector_capacity},
        }


def run_case(case: Case, label: str, hooks_for: Callable[[Twin], list[StepHook]]
             ) -> tuple[SimulationResult, RunTiming, Twin, StrokeTracker]:
    """Simulate ``case`` with a progress bar and hooks: (result, timing, twin, the window's
    stroke and stack-moment extremes).

    The timing covers the time stepping, not the initial static solve; the tracker's
    post-processing counts as the engine's.
    """
    twin = Twin(case)
    hooks = hooks_for(twin)
    tracker = StrokeTracker(twin)
    bar = ProgressBar(case.time.step, label=label)
    bar_cpu = hook_cpu = 0.0

    def progress(done: int, total: int) -> None:
        nonlocal bar_cpu, hook_cpu
        tracker(done, total)
        cpu0 = time.thread_time()
        bar(done, total)
        cpu1 = time.thread_time()
        for hook in hooks:
            hook(done, total)
        bar_cpu += cpu1 - cpu0
        hook_cpu += time.thread_time() - cpu1

    start, thread0, process0 = time.perf_counter(), time.thread_time(), time.process_time()
    ok = False
    try:
        result = simulate(case, progress=progress, twin=twin)
        ok = True
    finally:
        bar.close(summary=ok)
        for hook in hooks:
            close = getattr(hook, "close", None)
            if callable(close):
                close()
    thread = time.thread_time() - thread0
    others = max(0.0, time.process_time() - process0 - thread)
    timing = RunTiming(wall_s=time.perf_counter() - start,
                       engine_s=thread - bar_cpu - hook_cpu,
                       hooks_s=hook_cpu + others, hooks=bool(hooks))
    return result, timing, twin, tracker


def envelope_columns(result: SimulationResult) -> dict[str, NDArray]:
    """Columns of ``envelope.csv``: z_m, depth_m, then ``<quantity>_{min,max,mean,std}``."""
    cols: dict[str, NDArray] = {"z_m": result.z, "depth_m": result.case.water_depth - result.z}
    for q, env in result.envelopes.items():
        for stat in ("min", "max", "mean", "std"):
            cols[f"{q}_{stat}"] = env[stat]
    return cols


def series_columns(result: SimulationResult) -> dict[str, NDArray]:
    """Columns of ``timeseries.csv``: time_s, every SERIES channel, newton_iterations."""
    cols: dict[str, NDArray] = {"time_s": result.time}
    for k in SERIES:
        cols[k] = result.series[k]
    cols["newton_iterations"] = result.iterations
    return cols


def window_start_index(result: SimulationResult) -> int:
    """Index of the first recorded step of the analysis window."""
    return int(np.searchsorted(result.time, result.window_start))


def simulation_summary(result: SimulationResult, timing: RunTiming) -> dict[str, Any]:
    """Time-domain entries of summary.json: timing, joints, envelope extremes, Newton stats."""
    case = result.case
    L = case.water_depth
    i0 = window_start_index(result)
    dt = case.time.step
    steps = int(result.time.size)
    duration = steps * dt
    joints: dict[str, Any] = {}
    for which in ("upper", "lower"):
        a = result.series[f"{which}_flex_joint_deg"][i0:]
        joints[which] = {"mean_deg": float(a.mean()), "max_deg": float(a.max()),
                         "std_deg": float(a.std()), "min_deg": float(a.min())}
    maxima = {q: common.where(env["max"], result.z, L) for q, env in result.envelopes.items()}
    minima = {q: common.where(env["min"], result.z, L, lowest=True)
              for q, env in result.envelopes.items()}
    it = result.iterations
    wall = timing.wall_s
    return {
        "time": {
            "step_s": dt,
            "steps": steps,
            "duration_s": duration,
            "window_s": float(steps - i0) * dt,
            "window_start_s": result.window_start,
            "wave_period_s": case.environment.wave.period,
            "duration_periods": case.time.duration_periods,
            "window_periods": case.time.window_periods,
        },
        "flex_joints": joints,
        "maxima": maxima,
        "minima": minima,
        "model_validity": model_validity_summary(
            float(np.max(result.envelopes["riser_rotation_rad"]["max"])),
            float(np.max(result.envelopes["ds_rotation_rad"]["max"]))
            if "ds_rotation_rad" in result.envelopes else None),
        "performance": {
            "wall_time_s": wall,
            "real_time_factor": duration / wall if wall > 0 else None,
            "engine_cpu_time_s": timing.engine_s,
            "engine_real_time_factor": duration / timing.engine_s if timing.engine_s > 0
            else None,
            "recording_cpu_time_s": timing.hooks_s if timing.hooks else None,
            "newton_iterations_mean": float(it.mean()) if it.size else None,
            "newton_iterations_max": int(it.max()) if it.size else None,
        },
    }


def speed_text(perf: dict[str, Any], timing: RunTiming) -> str:
    """``21.2x real time``; with a recorder, the engine's speed and the recording's cost
    apart: ``engine 104.9x real time; Rerun recording 4.1 s of CPU (32 % of the run's CPU
    time); 17.4 s wall clock``."""
    if not timing.hooks:
        return f"{perf['real_time_factor']:.1f}x real time"
    cpu = timing.engine_s + timing.hooks_s
    share = 100.0 * timing.hooks_s / cpu if cpu > 0 else 0.0
    rtf = perf["engine_real_time_factor"]
    engine = f"engine {rtf:.1f}x real time" if rtf is not None else "engine speed n/a"
    return (f"{engine}; Rerun recording {timing.hooks_s:.1f} s of CPU ({share:.0f} % of the "
            f"run's CPU time); {timing.wall_s:.1f} s wall clock")


def stroke_text(summary: dict[str, Any]) -> str:
    """``stroke max 3.31 m of 9.41 m, wellhead max 2.80 / 7.80 MN m; `` from a summary's
    ``stroke`` and ``stack`` entries (empty without them)."""
    s, k = summary.get("stroke"), summary.get("stack")
    if not s or not k:
        return ""
    room = min(s["telescopic_joint_available_m"], s["tensioner_available_m"])
    worst = max(s["max_down_stroke_m"], s["max_up_stroke_m"])
    return (f"stroke max {worst:.2f} m of {room:.2f} m, wellhead max "
            f"{k['max_wellhead_moment_Nm'] / 1e6:.2f} / {k['wellhead_capacity_Nm'] / 1e6:.2f} "
            f"MN m; ")


def run(args: argparse.Namespace) -> int:
    """Run the time-domain analysis and write tables, summary and figures."""
    extra: dict[str, Any] = {}
    typed: dict[str, str] = {}
    for flag, key, value in (("--duration-periods", "time.duration_periods",
                              args.duration_periods),
                             ("--window-periods", "time.window_periods", args.window_periods)):
        if value is not None:
            extra[key] = value
            typed[key] = f"{flag} {value:g}"
    case = common.load(args, extra, typed)
    if args.compare_riser_alone and not case.drillstring.enabled:
        raise UserError("--compare-riser-alone needs a case with drillstring.enabled = true")
    out = common.prepare_out(args.out)
    common.require_figures(args.no_figures)

    def hooks_for(twin: Twin) -> list[StepHook]:
        return step_hooks(args, twin)

    alone_case = with_overrides(case, {"drillstring.enabled": False}) \
        if args.compare_riser_alone else None
    try:
        result, timing, twin, tracker = run_case(case, NAME, hooks_for)
        alone = None
        if alone_case is not None:
            alone, alone_timing, _, _ = run_case(alone_case, f"{NAME} (riser alone)",
                                                 lambda _t: [])
    except common.ENGINE_FAILURES as exc:
        return common.engine_failure(NAME, exc)

    written: list[Path] = [write_csv(out / "envelope.csv", envelope_columns(result)),
                           write_csv(out / "timeseries.csv", series_columns(result))]
    summary = common.summary_base(NAME, case, twin)
    summary.update(simulation_summary(result, timing))
    summary.update(tracker.summary())
    if alone is not None:
        written.append(write_csv(out / "envelope_riser_alone.csv", envelope_columns(alone)))
        a = simulation_summary(alone, alone_timing)
        summary["riser_alone"] = {
            "maxima": {k: v for k, v in a["maxima"].items() if k.startswith("riser_")},
            "flex_joints": a["flex_joints"],
            "performance": a["performance"],
        }
    written.append(write_json(out / "summary.json", summary))
    if not args.no_figures:
        written += figures.simulation_figures(common.figures_dir(out), result, alone)
    m = summary["maxima"]["riser_deflection_m"]
    j = summary["flex_joints"]
    perf = summary["performance"]
    print(f"simulate: max riser deflection {m['value']:.4g} m at {m['depth_m']:.1f} m depth; "
          f"flex joints max upper {j['upper']['max_deg']:.3f} / lower "
          f"{j['lower']['max_deg']:.3f} deg; {stroke_text(summary)}"
          f"{speed_text(perf, timing)}; wrote {len(written)} files to {out}")
    return 0
