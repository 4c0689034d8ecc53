"""Speed against accuracy in the slowest real seas: what each step-control setting buys and what
it costs the answer (prints figures; asserts nothing).

The real-sea cells of ``envelope.py`` are slowest where the drillstring rattles against the
riser along its length (0.5 m/s of current) or in an oblique current (1.2 m/s at 30 deg, the
sea of ``replay_speed.py --real-sea``). Their substeps are the error control's. This takes one
or more such cells (the paper 2000 m case unless ``--case``, 300 s from a resync as in
``envelope.py``) through a set of step-control settings, each a twin of its own, and
measures each against a fine reference run of the same cell:

* a setting is ``TOL:MAX[:ROUND]``: ``time.error_tolerance`` TOL [mm], ``time.max_substeps``
  MAX and, if given, ``contact.smoothing`` ROUND [mm]; the case's defaults are ``2:16``
  (2 mm rounding);
* the reference (``--reference``, default ``0.5:64``) is the same kind of setting, finer;
* all the twins, the reference among them, are stepped in alternate chunks of ``--chunk``
  seconds of model time (the order turned every chunk) in one process, and each one's
  ``Twin.step`` thread CPU time is summed, so their speeds (model seconds per CPU second)
  meet the same phases of the machine and can be compared with one another;
* per twin: substeps and Newton iterations a step, the largest upper and lower flex-joint
  angles [deg], the peak step-averaged contact force over all units [kN] (the bores), the
  mean over the surge cycles of each cycle's largest step-averaged force on the units more
  than 10 m from either flex joint ("cycle max", the rattle) [kN], and the time mean of the
  summed contact force [kN]; then each one's difference from the reference;
* the verdict against the honest-step bounds of the real-sea cells: the flex-joint maxima
  within 1 % or 0.01 deg, whichever is larger, and the three contact figures within 5 %.

The last lines name the fastest setting that holds the bounds and the fastest of all. Progress
goes to stderr. Run:

    .venv/bin/python benchmarks/frontier.py                        # both cells, 300 s
    .venv/bin/python benchmarks/frontier.py --cell 0.5:90 --seconds 120
    .venv/bin/python benchmarks/frontier.py --settings 2:16,4:16,2:16:5 --reference 0.5:64
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass, field

import numpy as np
from envelope import JointAngles, RealSea, add_real_sea_arguments, real_sea

from drillriser_ros.engine.twin import Twin, warm_up_kernels
from drillriser_ros.io.case_file import load_case

#: Settings of the default run: the case's own first, then looser error tolerances, fewer
#: substeps at most, and a wider rounding of the contact switch.
DEFAULT_SETTINGS = "2:16,3:16,4:16,8:16,2:8,2:4,2:2,2:16:5"
#: The honest-step bounds: flex-joint maxima [fraction or deg, whichever larger], contact [-].
ANGLE_BOUND, ANGLE_FLOOR_DEG, CONTACT_BOUND = 0.01, 0.01, 0.05
#: Units closer than this to either flex joint are the bores', not the rattle's [m].
SPAN_MARGIN_M = 10.0


@dataclass
class Setting:
    """One step-control setting and what its twin measured."""

    label: str
    overrides: dict
    twin: Twin | None = None
    angles: JointAngles | None = None
    t0: float = 0.0
    steps: int = 0
    cpu_s: float = 0.0
    substeps: int = 0
    iterations: int = 0
    upper_deg: float = 0.0
    lower_deg: float = 0.0
    peak_n: float = 0.0
    total_n: float = 0.0
    cycle_max_n: list[float] = field(default_factory=list)

    @property
    def speed(self) -> float:
        """Model seconds per CPU second of ``Twin.step``."""
        return self.steps * self.twin.case.time.step / self.cpu_s

    @property
    def mean_n(self) -> float:
        """Time mean of the summed step-averaged contact force [N]."""
        return self.total_n / self.steps

    @property
    def cycle_max(self) -> float:
        """Mean over the whole surge cycles of each cycle's largest span force [N]."""
        return float(np.mean(self.cycle_max_n))


def parse_setting(text: str) -> Setting:
    """``TOL:MAX[:ROUND]`` (mm, count, mm) as a :class:`Setting`."""
    parts = text.split(":")
    if len(parts) not in (2, 3):
        raise SystemExit(f"frontier: setting {text!r} is not TOL_MM:MAX_SUBSTEPS[:ROUND_MM]")
    try:
        tol_mm, n_max = float(parts[0]), int(parts[1])
        round_mm = float(parts[2]) if len(parts) == 3 else None
    except ValueError:
        raise SystemExit(f"frontier: setting {text!r} is not "
                         "TOL_MM:MAX_SUBSTEPS[:ROUND_MM]") from None
    if tol_mm <= 0 or n_max < 1 or (round_mm is not None and round_mm < 0):
        raise SystemExit(f"frontier: setting {text!r} needs TOL_MM > 0, MAX_SUBSTEPS >= 1 and "
                         "ROUND_MM >= 0")
    ov = {"time.error_tolerance": tol_mm * 1e-3, "time.max_substeps": n_max}
    label = f"{tol_mm:g} mm, <= {n_max}"
    if round_mm is not None:
        ov["contact.smoothing"] = round_mm * 1e-3
        label += f", round {round_mm:g} mm"
    return Setting(label, ov)


def parse_cell(text: str) -> tuple[float, float]:
    """``U:ANGLE`` (m/s, deg to the surge)."""
    try:
        u, a = (float(x) for x in text.split(":"))
    except ValueError:
        raise SystemExit(f"frontier: cell {text!r} is not CURRENT_M_S:ANGLE_DEG") from None
    return u, a


def start(s: Setting, case_path: str, sea: RealSea) -> None:
    """Build ``s``'s twin at the cell's resync."""
    case = load_case(case_path, s.overrides)
    twin = Twin(case)
    s.twin, s.t0 = twin, sea.resync(twin)
    twin.prepare_steps()
    s.angles = JointAngles(twin)


def advance(s: Setting, sea: RealSea, steps: int, span: np.ndarray, per_cycle: int) -> None:
    """``steps`` more steps of ``s``'s twin, timing ``Twin.step`` alone."""
    twin = s.twin
    for _ in range(steps):
        twin.set_inputs(vessel_offset=sea.target(twin.time - s.t0))
        c0 = time.thread_time()
        twin.step()
        s.cpu_s += time.thread_time() - c0
        s.substeps += twin.last_substeps
        s.iterations += twin.last_iterations
        up, lo = s.angles.read()
        s.upper_deg = max(s.upper_deg, math.degrees(up))
        s.lower_deg = max(s.lower_deg, math.degrees(lo))
        f = twin.step_contact_force
        s.peak_n = max(s.peak_n, float(f.max()))
        s.total_n += float(f.sum())
        k = s.steps // per_cycle
        if k == len(s.cycle_max_n):
            s.cycle_max_n.append(0.0)
        s.cycle_max_n[k] = max(s.cycle_max_n[k], float(f[span].max()))
        s.steps += 1


def change(got: float, want: float) -> float:
    """``got`` against ``want`` [%]; NaN where ``want`` is zero."""
    return 100.0 * (got / want - 1.0) if want != 0.0 else math.nan


def verdict(s: Setting, ref: Setting) -> tuple[bool, str]:
    """(holds the bounds, the first figure that does not)."""
    for name, got, want in (("upper max", s.upper_deg, ref.upper_deg),
                            ("lower max", s.lower_deg, ref.lower_deg)):
        if abs(got - want) > max(ANGLE_BOUND * abs(want), ANGLE_FLOOR_DEG):
            return False, f"{name} {got - want:+.4f} deg"
    for name, got, want in (("peak", s.peak_n, ref.peak_n), ("cycle max", s.cycle_max,
                                                               ref.cycle_max),
                            ("mean", s.mean_n, ref.mean_n)):
        if want == 0.0:
            if got != 0.0:
                return False, f"{name} {got / 1e3:.2f} kN where the reference has none"
        elif abs(got / want - 1.0) > CONTACT_BOUND:
            return False, f"{name} {100 * (got / want - 1):+.1f} %"
    return True, ""


def run_cell(case_path: str, sea: RealSea, settings: list[Setting], reference: Setting,
             seconds: float, chunk: float, title: str) -> None:
    """Step every setting's twin through the cell, interleaved, and print the table."""
    everyone = [reference, *settings]
    for s in everyone:
        start(s, case_path, sea)
    twin = reference.twin
    dt = twin.case.time.step
    z = twin.structure.z
    span = (z >= SPAN_MARGIN_M) & (z <= twin.case.water_depth - SPAN_MARGIN_M)
    if twin.structure.pipes < 2 or not span.any():
        raise SystemExit(f"frontier: {twin.case.name} has no contact units along its span "
                         "(a drillstring is needed): the rattle is what this measures")
    per_cycle = max(1, int(round(sea.surge_period / dt)))
    total = int(round(seconds / dt))
    per_chunk = max(1, int(round(chunk / dt)))
    done, turn = 0, 0
    while done < total:
        n = min(per_chunk, total - done)
        order = everyone[turn % len(everyone):] + everyone[:turn % len(everyone)]
        for s in order:
            advance(s, sea, n, span, per_cycle)
        done += n
        turn += 1
        print(f"\r{title}: {done * dt:.0f} of {seconds:.0f} s", end="", file=sys.stderr,
              flush=True)
    print(file=sys.stderr)
    whole = total // per_cycle
    for s in everyone:
        s.cycle_max_n = s.cycle_max_n[:whole] if whole else s.cycle_max_n

    print(f"\n{title}, {seconds:g} s from a resync")
    print(f"  {'setting':<24} {'x/CPU s':>8} {'substeps':>9} {'iter.':>6} {'upper max':>10} "
          f"{'lower max':>10} {'peak':>9} {'cycle max':>10} {'mean':>9}  bounds")
    r = reference
    print(f"  {r.label + ' (ref.)':<24} {r.speed:8.1f} {r.substeps / r.steps:9.2f} "
          f"{r.iterations / r.steps:6.2f} {r.upper_deg:9.4f}d {r.lower_deg:9.4f}d "
          f"{r.peak_n / 1e3:6.2f} kN {r.cycle_max / 1e3:7.2f} kN {r.mean_n / 1e3:6.1f} kN")
    holding = []
    for s in settings:
        ok, why = verdict(s, r)
        if ok:
            holding.append(s)
        print(f"  {s.label:<24} {s.speed:8.1f} {s.substeps / s.steps:9.2f} "
              f"{s.iterations / s.steps:6.2f} {s.upper_deg - r.upper_deg:+9.4f}d "
              f"{s.lower_deg - r.lower_deg:+9.4f}d {change(s.peak_n, r.peak_n):+7.2f} % "
              f"{change(s.cycle_max, r.cycle_max):+8.2f} % "
              f"{change(s.mean_n, r.mean_n):+7.3f} %  {'holds' if ok else 'fails: ' + why}")
    fastest = max(settings, key=lambda s: s.speed)
    if holding:
        best = max(holding, key=lambda s: s.speed)
        print(f"  fastest within the bounds: {best.label}, {best.speed:.1f}x per CPU second")
    else:
        print("  no setting holds the bounds")
    print(f"  fastest of all: {fastest.label}, {fastest.speed:.1f}x per CPU second")
    for s in everyone:
        s.twin = None


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_real_sea_arguments(ap, current=False)
    ap.add_argument("--cell", action="append", metavar="CURRENT_M_S:ANGLE_DEG",
                    help="current speed [m/s] and its angle to the surge [deg]; repeat for "
                         "more cells (default: 0.5:0 and 1.2:30)")
    ap.add_argument("--seconds", type=float, default=300.0, help="model time a cell [s]")
    ap.add_argument("--chunk", type=float, default=2.0,
                    help="model time a twin steps before the next one's turn [s]")
    ap.add_argument("--settings", default=DEFAULT_SETTINGS,
                    help="TOL_MM:MAX_SUBSTEPS[:ROUND_MM], comma-separated")
    ap.add_argument("--reference", default="0.5:64", help="the reference setting, same form")
    args = ap.parse_args()
    if args.seconds <= 0 or args.chunk <= 0:
        raise SystemExit("frontier: --seconds and --chunk must be positive")
    cells = [parse_cell(c) for c in (args.cell or ["0.5:0", "1.2:30"])]
    texts = [x for x in args.settings.split(",") if x]
    if not texts:
        raise SystemExit("frontier: --settings names no setting")
    for x in [*texts, args.reference]:
        parse_setting(x)  # every setting checked before any run
    case = load_case(args.case)
    warm_up_kernels(case)
    for u, angle in cells:
        sea = real_sea(case.water_depth, args.surge, args.period, u, angle)
        settings = [parse_setting(x) for x in texts]
        reference = parse_setting(args.reference)
        title = (f"{case.name}: surge {args.surge:g} m / {args.period:g} s, current {u:g} m/s "
                 f"at {angle:g} deg")
        run_cell(args.case, sea, settings, reference, args.seconds, args.chunk, title)


if __name__ == "__main__":
    main()
