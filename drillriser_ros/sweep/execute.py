"""Running one sweep case on the engine, into plain data (no files, no Dask).

:func:`execute` is what a Dask worker runs; it is also what a test runs in-process to check
that a distributed sweep gives the same numbers. It never raises for a bad case: an invalid
value or an engine failure comes back as ``status = "failed"`` with the error text, so one
bad case cannot stop a sweep.
"""

from __future__ import annotations

import math
import time
import traceback
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..case.schema import Case, ConfigError
from ..engine.analysis import quantities, simulate, solve_static
from ..engine.modal import modal_analysis
from ..engine.postpro import Snapshot, envelope
from ..engine.twin import Twin
from .spec import Analysis, Outputs, validated

#: Envelope statistics kept per quantity (column suffixes).
STATS = ("min", "max", "mean", "std")
#: Share of the water column, from the surface, called "the top" in the paper (10 %) [-].
TOP_FRACTION = 0.10


@dataclass(frozen=True)
class Task:
    """One case to run: what a worker receives."""

    index: int
    case_id: str
    label: str
    #: The resolved case mapping (validated by the worker).
    raw: Mapping[str, Any]
    analysis: Analysis
    outputs: Outputs


@dataclass
class CaseResult:
    """What a worker returns for one case."""

    index: int
    case_id: str
    label: str
    #: ``ok`` or ``failed``.
    status: str
    #: One-line error text of a failed case ('' when ok).
    error: str = ""
    #: Wall-clock time of the case on its worker [s].
    wall_time_s: float = 0.0
    #: Per-case scalars (see :func:`summarise`).
    summary: dict[str, Any] = field(default_factory=dict)
    #: Per-node columns: z_m, depth_m, ``<quantity>_<stat>`` [n each].
    nodes: dict[str, NDArray] = field(default_factory=dict)
    #: Window time series: time_s and the kept channels (simulate only) [steps each].
    series: dict[str, NDArray] = field(default_factory=dict)
    #: Extra detail of a failure (traceback's last lines) for the case file.
    detail: str = ""


def _where(values: NDArray, depth: NDArray) -> tuple[float, float]:
    i = int(np.argmax(values))
    return float(values[i]), float(depth[i])


def _joint_stats(name: str, a: NDArray) -> dict[str, float]:
    return {f"{name}_mean_deg": float(a.mean()), f"{name}_max_deg": float(a.max()),
            f"{name}_min_deg": float(a.min()), f"{name}_std_deg": float(a.std()),
            f"{name}_range_deg": float(a.max() - a.min())}


def summarise(case: Case, z: NDArray, envelopes: Mapping[str, Mapping[str, NDArray]],
              upper_deg: NDArray, lower_deg: NDArray) -> dict[str, Any]:
    """Per-case scalars: maxima and where they are, and flex joint statistics.

    Maxima are over the envelope maxima (over the analysis window for simulate); depths are
    below the sea surface [m]. Joint angles are over the window (one value for static).
    ``<q>_middle_over_top`` is the largest value over the middle 80 % of the water column
    divided by the largest over the top 10 % (small: concentrated at the top; the bottom
    10 %, with the lower flex joint, is left out). ``riser_moment_std_top_over_below`` is
    the same idea for the wave-induced part (std over the window): peak of the std in the
    top 10 % over its peak below.
    """
    L = case.water_depth
    depth = L - np.asarray(z, float)
    top = depth <= TOP_FRACTION * L
    middle = (depth > TOP_FRACTION * L) & (depth < (1 - TOP_FRACTION) * L)
    out: dict[str, Any] = {"water_depth_m": L, "nodes": int(depth.size)}
    for q, unit in (("riser_deflection", "m"), ("riser_moment", "Nm"),
                    ("riser_von_mises", "Pa"), ("ds_deflection", "m"), ("ds_moment", "Nm"),
                    ("ds_von_mises", "Pa"), ("riser_rotation", "rad"), ("contact_force", "N")):
        env = envelopes.get(f"{q}_{unit}")
        if env is None:
            continue
        vmax = np.asarray(env["max"], float)
        v, d = _where(vmax, depth)
        out[f"{q}_max_{unit}"] = v
        out[f"{q}_max_depth_m"] = d
        if q in ("riser_moment", "riser_von_mises", "ds_moment", "ds_von_mises"):
            t = vmax[top].max() if top.any() else math.nan
            out[f"{q}_middle_over_top"] = float(vmax[middle].max() / t) \
                if middle.any() and t > 0 else math.nan
    env = envelopes.get("riser_moment_Nm")
    if env is not None:
        std = np.asarray(env["std"], float)
        below = std[~top].max() if (~top).any() else math.nan
        out["riser_moment_std_max_Nm"], out["riser_moment_std_max_depth_m"] = _where(std, depth)
        out["riser_moment_std_top_over_below"] = float(std[top].max() / below) \
            if below > 0 else math.nan
    if "riser_deflection_max_m" in out:
        out["riser_deflection_max_over_depth"] = out["riser_deflection_max_m"] / L
        out["riser_deflection_max_z_over_depth"] = 1.0 - out["riser_deflection_max_depth_m"] / L
    out.update(_joint_stats("upper_joint", np.asarray(upper_deg, float)))
    out.update(_joint_stats("lower_joint", np.asarray(lower_deg, float)))
    return out


def drillstring_metrics(case: Case, snap: Snapshot, area: float, ds_vm_max: NDArray
                        ) -> dict[str, float]:
    """How tension-dominated and how linear the drillstring von Mises stress is.

    Over the middle 80 % of the water column (the ends carry bending peaks where the string
    meets the rotary table and the wellhead): ``ds_tension_stress_share`` is the median of
    |wall tension| / area over the von Mises stress of ``snap`` [-];
    ``ds_von_mises_linear_r2`` is the R^2 of a straight-line fit of the window-maximum von
    Mises stress ``ds_vm_max`` [Pa] against depth [-].
    """
    if snap.drillstring is None:
        return {}
    L = case.water_depth
    depth = L - np.asarray(snap.z, float)
    mid = (depth > TOP_FRACTION * L) & (depth < (1 - TOP_FRACTION) * L)
    if np.count_nonzero(mid) < 3:
        return {}
    vm = snap.drillstring.von_mises[mid]
    axial = np.abs(snap.drillstring.wall_tension[mid]) / area
    share = float(np.median(axial / np.maximum(vm, 1e-9)))
    y = np.asarray(ds_vm_max, float)[mid]
    fit = np.polyval(np.polyfit(depth[mid], y, 1), depth[mid])
    var = float(np.var(y))
    r2 = 1.0 - float(np.var(y - fit)) / var if var > 0 else 1.0
    return {"ds_tension_stress_share": share, "ds_von_mises_linear_r2": r2}


def node_columns(case: Case, z: NDArray, envelopes: Mapping[str, Mapping[str, NDArray]],
                 keep: tuple[str, ...]) -> dict[str, NDArray]:
    """Columns z_m, depth_m and ``<quantity>_<stat>`` of the kept quantities."""
    cols: dict[str, NDArray] = {"z_m": np.asarray(z, float),
                                "depth_m": case.water_depth - np.asarray(z, float)}
    for q in keep:
        env = envelopes.get(q)
        if env is None:  # e.g. drillstring quantities of a riser-alone case
            continue
        for stat in STATS:
            cols[f"{q}_{stat}"] = np.asarray(env[stat], float)
    return cols


def _joint_deg(snap: Snapshot) -> tuple[NDArray, NDArray]:
    return (np.array([math.degrees(snap.upper_joint_angle)]),
            np.array([math.degrees(snap.lower_joint_angle)]))


def _ds_area(twin: Twin) -> float:
    ds = twin.structure.drillstring
    return float(ds.area) if ds is not None else math.nan


def _static(case: Case, task: Task) -> CaseResult:
    twin, snap = solve_static(case)
    envs = {k: envelope(np.asarray(v)[None, :]) for k, v in quantities(snap).items()}
    up, lo = _joint_deg(snap)
    res = CaseResult(task.index, task.case_id, task.label, "ok")
    res.summary = summarise(case, snap.z, envs, up, lo)
    if "ds_von_mises_Pa" in envs:
        res.summary.update(drillstring_metrics(case, snap, _ds_area(twin),
                                               envs["ds_von_mises_Pa"]["max"]))
    res.nodes = node_columns(case, snap.z, envs, task.outputs.quantities)
    return res


def _simulate(case: Case, task: Task) -> CaseResult:
    twin = Twin(case)
    sim = simulate(case, twin=twin)
    i0 = int(np.searchsorted(sim.time, sim.window_start))
    res = CaseResult(task.index, task.case_id, task.label, "ok")
    res.summary = summarise(case, sim.z, sim.envelopes, sim.series["upper_flex_joint_deg"][i0:],
                            sim.series["lower_flex_joint_deg"][i0:])
    if "ds_von_mises_Pa" in sim.envelopes:
        res.summary.update(drillstring_metrics(case, sim.final, _ds_area(twin),
                                               sim.envelopes["ds_von_mises_Pa"]["max"]))
    res.summary["steps"] = int(sim.time.size)
    res.summary["simulated_s"] = float(sim.time[-1]) if sim.time.size else 0.0
    res.summary["window_start_s"] = float(sim.window_start)
    res.summary["newton_iterations_mean"] = float(sim.iterations.mean())
    res.nodes = node_columns(case, sim.z, sim.envelopes, task.outputs.quantities)
    series: dict[str, NDArray] = {"time_s": sim.time[i0:].copy()}
    for k in task.outputs.series:
        series[k] = sim.series[k][i0:].copy()
    res.series = series
    return res


def _modes(case: Case, task: Task) -> CaseResult:
    modes = modal_analysis(case, count=task.analysis.count)
    twin_snap = solve_static(case)[1]
    envs = {k: envelope(np.asarray(v)[None, :]) for k, v in quantities(twin_snap).items()}
    up, lo = _joint_deg(twin_snap)
    res = CaseResult(task.index, task.case_id, task.label, "ok")
    res.summary = summarise(case, modes.z, envs, up, lo)
    for j, f in enumerate(modes.frequency, start=1):
        res.summary[f"mode_{j}_frequency_Hz"] = float(f)
        res.summary[f"mode_{j}_dominant_pipe"] = modes.dominant_pipe[j - 1]
    res.nodes = node_columns(case, twin_snap.z, envs, task.outputs.quantities)
    for j in range(modes.frequency.size):
        res.nodes[f"riser_mode_{j + 1}_shape"] = np.hypot(modes.riser_shape[j, :, 0],
                                                          modes.riser_shape[j, :, 1])
    return res


RUNNERS = {"static": _static, "simulate": _simulate, "modes": _modes}


def error_text(exc: BaseException) -> str:
    """One line: the exception's type and the first line of its message."""
    text = str(exc).splitlines()[0] if str(exc) else ""
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def execute(task: Task) -> CaseResult:
    """Run one case; a bad value or an engine failure gives a failed result, never raises."""
    start = time.perf_counter()
    try:
        case = validated(task.raw)
        res = RUNNERS[task.analysis.type](case, task)
    except ConfigError as exc:
        res = CaseResult(task.index, task.case_id, task.label, "failed",
                         error=f"invalid case: {exc}")
    except Exception as exc:  # noqa: BLE001 - any engine failure fails this case alone
        res = CaseResult(task.index, task.case_id, task.label, "failed", error=error_text(exc),
                         detail="".join(traceback.format_exception(exc)[-3:]))
    res.wall_time_s = time.perf_counter() - start
    return res
