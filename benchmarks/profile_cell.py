"""Where a real-sea cell's time goes, kernel by kernel, sampled in place with ``perf`` (prints
figures; asserts nothing).

Timing a kernel in a loop of its own finds it with warm caches and its inputs fixed; the
engine in a rattling sea calls it between others on other data. This runs one real-sea cell
of ``envelope.py`` (the paper 2000 m case unless ``--case``, from a resync), and while it
steps, ``perf record`` samples this process (``--seconds`` of wall clock, ``--frequency``
samples a second, user space). numba's kernels are machine code with no symbols perf can
see, so the script compiles them afresh into an empty cache directory of its own (a few
minutes on a 2-core VM; the package's own cache is left as it is) and writes
``/tmp/perf-<pid>.map``, perf's map of JIT code: every function of every loaded kernel's
object code, placed by the address numba gives for the kernel itself.

Printed: the share of the samples of each function (the kernels as
``module.function``, the Python interpreter, numpy and libc as perf names them) down to
``--min-share``, then their sums by part of the step: contact and hydrodynamic forces,
numba's reference counting of array views (its runtime's ``NRT_incref`` / ``NRT_decref``,
placed by the addresses the runtime gives), residual and linear increment, solves,
factorisations with the assembly of their bands, the Newton and substep loops' own work, and
the rest (Python, numpy, libc, anything unnamed).
Needs ``perf`` (linux-tools) and permission to sample one's own processes
(``/proc/sys/kernel/perf_event_paranoid`` 2 or lower). Run:

    .venv/bin/python benchmarks/profile_cell.py                     # 0.5 m/s along the surge
    .venv/bin/python benchmarks/profile_cell.py --current 1.2 --angle 30 --seconds 30
"""

from __future__ import annotations

import argparse
import gc
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from collections import defaultdict

#: Parts of the step, by the module and function names perf reports (first match wins).
PARTS = (
    ("forces (contact, Morison)", re.compile(r"^(forces|contact|morison|environment)\.")),
    ("reference counts of array views", re.compile(r"^numba runtime\.")),
    ("factorisations and their bands", re.compile(
        r"^(banded\.band_lu|split\.(split_refactor|_assemble_pipe|_add_blocks|_refactor)|"
        r"integrator\.(_refactor|_assemble)|banded\.band_max)")),
    ("solves", re.compile(r"^(banded\.(twisted_solve|band_solve)|split\.split_solve|"
                          r"split\._twisted_views)")),
    ("residual and linear increment", re.compile(
        r"^(integrator\.(_residual|_linear_increment|_state_and_forces)|banded\.rows_matvec)")),
    ("Newton and substep loops", re.compile(
        r"^(integrator\.|stepper\.|multirate\.|dynamics\.|vessel\.|waves\.)")),
)


def demangle(name: str) -> str:
    """``module.function`` of a numba symbol (``_ZN<len><id>...``), else the name."""
    if not name.startswith("_ZN"):
        return name[:80]
    i, parts = 3, []
    while i < len(name) and name[i].isdigit():
        j = i
        while name[j].isdigit():
            j += 1
        n = int(name[i:j])
        parts.append(name[j:j + n])
        i = j + n
    return ".".join(parts[-2:]) if parts else name[:80]


def write_perf_map() -> int:
    """Write ``/tmp/perf-<pid>.map`` for every loaded numba overload compiled in this
    process; the number of functions placed."""
    from numba.core.registry import CPUDispatcher

    nm = shutil.which("nm")
    if nm is None:
        raise SystemExit("profile_cell: nm (binutils) is needed to read the kernels' symbols")
    entries: dict[int, tuple[int, str]] = {}
    seen: set[int] = set()
    for obj in gc.get_objects():
        if not isinstance(obj, CPUDispatcher):
            continue
        for cres in obj.overloads.values():
            lib = cres.library
            if id(lib) in seen:
                continue
            seen.add(id(lib))
            try:
                blob = lib._get_compiled_object()
            except RuntimeError:  # loaded from a cache: no object code kept
                continue
            with tempfile.NamedTemporaryFile(suffix=".o", delete=False) as f:
                f.write(blob)
            try:
                out = subprocess.run([nm, "-S", "--defined-only", f.name], capture_output=True,
                                     text=True, check=False).stdout
            finally:
                os.unlink(f.name)
            symbols = []
            for line in out.splitlines():
                p = line.split()
                if len(p) == 4 and p[2] in "tTwW":
                    symbols.append((int(p[0], 16), int(p[1], 16), p[3]))
            own = cres.fndesc.llvm_func_name
            base = next((lib.get_pointer_to_function(own) - off
                         for off, _, name in symbols if name == own), None)
            if base is None:
                continue
            for off, size, name in symbols:
                entries[base + off] = (max(size, 1), demangle(name))
    from numba.core.runtime import nrt

    runtime = nrt.rtsys.library  # reference counts: compiled at start-up, no object code kept
    names = ("nrt_atomic_add", "nrt_atomic_sub", "nrt_atomic_cas", "NRT_MemInfo_data_fast",
             "NRT_incref", "NRT_decref")
    placed = sorted((runtime.get_pointer_to_function(n), n) for n in names)
    for i, (address, name) in enumerate(placed):
        if address:
            end = placed[i + 1][0] if i + 1 < len(placed) else address + 0x40
            entries.setdefault(address, (max(end - address, 1), f"numba runtime.{name}"))
    with open(f"/tmp/perf-{os.getpid()}.map", "w") as f:
        for address in sorted(entries):
            size, name = entries[address]
            f.write(f"{address:x} {size:x} {name}\n")
    return len(entries)


def part_of(symbol: str) -> str:
    """The part of the step ``symbol`` belongs to (:data:`PARTS`), else "the rest"."""
    for label, pattern in PARTS:
        if pattern.search(symbol):
            return label
    return "the rest (Python, numpy, libc, unnamed)"


def main() -> None:
    # numba binds each kernel's cache directory when the package is imported, and the
    # cell's options come from envelope.py, which imports it: the fresh directory first
    cache = tempfile.mkdtemp(prefix="drillriser_profile_numba_")
    os.environ["NUMBA_CACHE_DIR"] = cache
    try:
        sample(cache)
    finally:
        shutil.rmtree(cache, ignore_errors=True)


def sample(cache: str) -> None:
    """Parse the options, run the cell under perf and print the shares (``cache``: the
    fresh numba cache directory in use)."""
    from envelope import add_real_sea_arguments, real_sea

    from drillriser_ros.engine.twin import Twin, warm_up_kernels
    from drillriser_ros.io.case_file import load_case

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_real_sea_arguments(ap)
    ap.add_argument("--settle", type=float, default=30.0,
                    help="model time stepped after the resync before sampling [s]")
    ap.add_argument("--seconds", type=float, default=20.0, help="wall-clock sampling time [s]")
    ap.add_argument("--frequency", type=int, default=2000, help="samples a second [Hz]")
    ap.add_argument("--min-share", type=float, default=0.5,
                    help="smallest share of the samples printed per function [%%]")
    args = ap.parse_args()
    perf = shutil.which("perf")
    if perf is None:  # not an error of the engine: say so and leave `make bench` going
        print("profile_cell: skipped, perf (linux-tools) is not installed", file=sys.stderr)
        return
    if args.seconds <= 0 or args.frequency <= 0 or args.settle < 0:
        raise SystemExit("profile_cell: --seconds and --frequency must be positive, "
                         "--settle not negative")
    if os.environ.get("NUMBA_CACHE_DIR") != cache:
        raise SystemExit("profile_cell: numba's cache directory was not the fresh one")

    try:
        case = load_case(args.case)
        print("compiling the kernels afresh (perf needs their object code) ...",
              file=sys.stderr, flush=True)
        t0 = time.perf_counter()
        warm_up_kernels(case)
        sea = real_sea(case.water_depth, args.surge, args.period, args.current, args.angle)
        twin = Twin(case)
        start = sea.resync(twin)

        def step() -> None:
            twin.set_inputs(vessel_offset=sea.target(twin.time - start))
            twin.step()

        for _ in range(int(round(args.settle / case.time.step))):
            step()
        print(f"compiled and settled in {time.perf_counter() - t0:.0f} s; "
              f"{write_perf_map()} functions mapped", file=sys.stderr, flush=True)
        with tempfile.TemporaryDirectory() as tmp:
            data = os.path.join(tmp, "perf.data")
            rec = subprocess.Popen([perf, "record", "-q", "-F", str(args.frequency), "-e",
                                    "cpu-clock:u", "-p", str(os.getpid()), "-o", data, "--",
                                    "sleep", str(args.seconds)],
                                   stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
            time.sleep(0.3)
            t_model, substeps, iterations, steps = twin.time, 0, 0, 0
            while rec.poll() is None:
                step()
                substeps += twin.last_substeps
                iterations += twin.last_iterations
                steps += 1
            if rec.returncode != 0:
                raise SystemExit(f"profile_cell: perf record failed: "
                                 f"{rec.stderr.read().decode(errors='replace').strip()}")
            report = subprocess.run([perf, "report", "-i", data, "--no-children", "--stdio",
                                     "--sort", "sym"], capture_output=True, text=True,
                                    check=False).stdout
    finally:
        map_file = f"/tmp/perf-{os.getpid()}.map"
        if os.path.exists(map_file):
            os.unlink(map_file)
    shares: dict[str, float] = defaultdict(float)
    for line in report.splitlines():
        m = re.match(r"\s*([\d.]+)%\s+\[[.k]\]\s+(.*\S)", line)
        if m:
            shares[m.group(2)] += float(m.group(1))
    print(f"{case.name}: surge {args.surge:g} m / {args.period:g} s, current {args.current:g} "
          f"m/s at {args.angle:g} deg; sampled over {twin.time - t_model:.1f} s of model time "
          f"from {t_model - start:.0f} s after the resync, {steps} steps "
          f"({substeps / max(steps, 1):.2f} substeps, {iterations / max(steps, 1):.2f} Newton "
          f"iterations a step)")
    by_part: dict[str, float] = defaultdict(float)
    for symbol, share in shares.items():
        by_part[part_of(symbol)] += share
    for symbol, share in sorted(shares.items(), key=lambda kv: -kv[1]):
        if share >= args.min_share:
            print(f"  {share:5.1f} %  {symbol}")
    print("by part of the step:")
    for label, share in sorted(by_part.items(), key=lambda kv: -kv[1]):
        print(f"  {share:5.1f} %  {label}")


if __name__ == "__main__":
    main()
