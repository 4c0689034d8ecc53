"""Worker processes end with the node, whatever ends it and whenever.

``drillriser node`` runs as a user starts it (a subprocess on loopback, its own domain); it
is killed with SIGKILL just after start-up, while its watch-circle worker computes and while
the worker is idle, and stopped with SIGTERM; none of its processes (the worker, the
multiprocessing resource tracker) may be left :data:`DEADLINE_S` later. The lifeline itself
(:mod:`drillriser_ros.monitors.lifeline`) is tested on a plain grandchild process: the
kernel signal ends a worker whose main thread holds the GIL, the watchdog alone ends one
whose main thread computes in Python.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import psutil  # installed with distributed (the sweep extra)
import pytest

ROOT = Path(__file__).resolve().parents[2]
CASE = Path(__file__).resolve().parent / "cases" / "coarse_500m.yaml"
#: A domain of its own (63-69 are the live-twin tests'), so no other test's node is met.
DOMAIN = os.environ.get("DRILLRISER_TEST_WORKERS_DOMAIN_ID", "68")
MAIN = "import sys; from drillriser_ros.cli import main; sys.exit(main(sys.argv[1:]))"
#: The node's processes must be gone this long after its death [s] (the requirement)...
DEADLINE_S = 2.0
#: ... checked by polling up to this long, to tell "late" from "never" in the message [s].
POLL_S = 3.0
#: Wall-clock bound on the node reaching a moment (start-up, a computation) [s].
WAIT_S = 40.0
#: Wall-clock bound on the worker finishing its first circle [s]. The worker runs on the
#: idle scheduling policy and gets a core only while nothing else wants one: with two busy
#: loops on the 2-core VM it used 0.2 s of CPU in 40 s (:data:`WAIT_S`); with a 25 s burst
#: of them the test passes within this bound.
IDLE_WAIT_S = 120.0


def _gone(procs: list, timeout: float) -> tuple[float, list]:
    """(seconds until every process in ``procs`` was gone (or a zombie), the ones left)."""
    t0 = time.monotonic()
    while True:
        left = []
        for p in procs:
            try:
                if p.is_running() and p.status() != psutil.STATUS_ZOMBIE:
                    left.append(p)
            except psutil.NoSuchProcess:
                pass
        waited = time.monotonic() - t0
        if not left or waited > timeout:
            return waited, left
        time.sleep(0.05)


#: A child the node was spawning when it was killed: the stdlib's spawn handshake reads from
#: the dead parent and the child exits (as it must) with this traceback, before any code of
#: the package runs in it.
SPAWN_CUT = re.compile(r"Traceback \(most recent call last\):\n(?:[ \t].*\n)*"
                       r"EOFError: Ran out of input\n?")


def _tracebacks(stderr: str, sig: signal.Signals) -> str:
    """``stderr`` without, after a SIGKILL, the tracebacks of a spawn cut short (any other
    traceback is kept)."""
    if sig != signal.SIGKILL:
        return stderr
    return SPAWN_CUT.sub(lambda m: "" if "spawn_main" in m.group(0) else m.group(0), stderr)


def _describe(procs: list) -> str:
    out = []
    for p in procs:
        try:
            out.append(f"{p.pid} (parent {p.ppid()}): {' '.join(p.cmdline())[:120]}")
        except psutil.Error:
            out.append(str(p.pid))
    return "; ".join(out)


def _cpu(p) -> float:
    t = p.cpu_times()
    return t.user + t.system


def _ignore_sigint() -> None:
    """As a shell's background job starts: SIGINT ignored."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class NodeRun:
    """``drillriser node`` in a subprocess, with its descendants found by psutil."""

    def __init__(self, *ros_args: str, ignore_sigint: bool = False) -> None:
        env = dict(os.environ, ROS_DOMAIN_ID=DOMAIN)  # loopback profile from test/conftest.py
        args = ["node", "--case", str(CASE)]
        if ros_args:
            args += ["--ros-args", *ros_args]
        self.proc = subprocess.Popen([sys.executable, "-c", MAIN, *args], cwd=ROOT, env=env,
                                     stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                     text=True, preexec_fn=_ignore_sigint if ignore_sigint
                                     else None)
        self.node = psutil.Process(self.proc.pid)
        self.seen: dict[int, object] = {}

    def descendants(self) -> list:
        try:
            for p in self.node.children(recursive=True):
                self.seen.setdefault(p.pid, p)
        except psutil.NoSuchProcess:
            pass
        return list(self.seen.values())

    def worker(self, timeout: float = WAIT_S):
        """The watch-circle worker (the spawned pool process), once it exists."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            assert self.proc.poll() is None, self.proc.stderr.read()
            for p in self.descendants():
                try:
                    if "spawn_main" in " ".join(p.cmdline()):
                        return p
                except psutil.Error:
                    pass
            time.sleep(0.02)
        pytest.fail("no watch-circle worker started")

    def stop(self, sig: int) -> tuple[float, list]:
        """Send ``sig`` to the node; (seconds until its processes were gone, those left)."""
        procs = self.descendants()
        assert procs, "the node had no child processes to check"
        self.proc.send_signal(sig)
        self.proc.wait(timeout=30)
        return _gone(procs, POLL_S)

    def kill_all(self) -> None:
        """Clean-up after a failure: end what this run started (by pid)."""
        for p in [self.node, *self.seen.values()]:
            try:
                p.kill()
            except psutil.Error:
                pass
        self.proc.wait(timeout=10)
        self.proc.stderr.close()


def _whereabouts(worker, run: NodeRun) -> str:
    """What became of the worker (its state and CPU time; a zombie has ended), of any other
    worker the node started, and of the node (and what it wrote, if it ended)."""
    try:
        state = f"{worker.status()}, CPU {_cpu(worker):.2f} s"
    except psutil.Error as exc:
        state = type(exc).__name__
    others = []
    for p in run.descendants():
        try:
            if p.pid != worker.pid and "spawn_main" in " ".join(p.cmdline()):
                others.append(f"{p.pid} ({p.status()}, CPU {_cpu(p):.2f} s)")
        except psutil.Error:
            pass
    code = run.proc.poll()
    node = f"running, CPU {_cpu(run.node):.1f} s" if code is None else \
        f"ended with {code}: {run.proc.stderr.read()[-3000:]}"
    return f"worker {state}; other workers: {', '.join(others) or 'none'}; node {node}"


def _computing(worker, at_least: float, run: NodeRun, timeout: float = WAIT_S) -> None:
    """Return when the worker has used ``at_least`` s of CPU and is still using more; on
    failure say what became of it and of the node (:func:`_whereabouts`)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        c0 = _cpu(worker)
        time.sleep(0.2)
        c1 = _cpu(worker)
        if c1 >= at_least and c1 - c0 > 0.05:
            return
    pytest.fail(f"the worker never computed ({_whereabouts(worker, run)})")


def _idle(worker, run: NodeRun, timeout: float = IDLE_WAIT_S) -> None:
    """Return when the worker has finished its first job (no CPU used for 1 s); on failure
    say what became of it and of the node (:func:`_whereabouts`)."""
    deadline = time.monotonic() + timeout
    c0 = _cpu(worker)
    quiet_since = time.monotonic()
    while time.monotonic() < deadline:
        time.sleep(0.1)
        c1 = _cpu(worker)
        if c1 - c0 > 0.005:
            c0, quiet_since = c1, time.monotonic()
        elif c1 > 1.0 and time.monotonic() - quiet_since > 1.0:
            return
    pytest.fail(f"the worker never went idle in {timeout:g} s "
                f"({_whereabouts(worker, run)})")


#: CPU time a worker spends importing the engine before its first job [s] (measured
#: ~0.9 s): past it, a worker still using CPU is computing a circle.
IMPORT_CPU_S = 1.2
#: A circle of this many headings keeps the coarse case's worker busy for about 8 s of CPU,
#: with the riser's top tension raised above API RP 16Q's minimum (the case's own ratio
#: gives 294 kN against 444 kN: the circle then ends at once with "no safe offset", and the
#: worker went idle at about the CPU time of its imports, so the test caught it computing
#: only by chance).
TENSIONED = ("-p", "operating.riser_top_tension_ratio:=2.0")
SLOW_CIRCLE = ("-p", "operability.headings:=1800", *TENSIONED)
#: The idle moment's first circle: long enough that the worker's CPU time clearly passes its
#: imports' before it goes quiet (measured alone: 2.24 s in all when idle, against 1.08 s
#: with the default headings). With the default headings, four clean-clone CI runs saw the
#: worker's whole CPU time at 0.93-0.94 s, below the 1 s mark it had to pass, while the node
#: already had its circle (`drillriser status`: yellow 17.4 m, red 82.7 m).
IDLE_CIRCLE = ("-p", "operability.headings:=360", *TENSIONED)


@pytest.mark.ros
@pytest.mark.parametrize("moment,sig", [
    ("start-up", signal.SIGKILL),
    ("computing", signal.SIGKILL),
    ("idle", signal.SIGKILL),
    ("computing", signal.SIGTERM),
])
def test_the_node_s_processes_end_with_it(moment, sig):
    # idle: after a first circle that really computes (past the imports' CPU time)
    run = NodeRun(*{"computing": SLOW_CIRCLE, "idle": IDLE_CIRCLE}.get(moment, ()))
    try:
        worker = run.worker()
        if moment == "computing":
            _computing(worker, IMPORT_CPU_S, run)
        elif moment == "idle":
            _idle(worker, run)
        waited, left = run.stop(sig)
        assert not left, f"left {waited:.1f} s after {sig.name}: {_describe(left)}"
        assert waited <= DEADLINE_S, f"processes took {waited:.2f} s to end"
        stderr = run.proc.stderr.read()
        assert "Traceback" not in _tracebacks(stderr, sig), stderr
        if sig == signal.SIGTERM:  # a clean exit: the worker's queues are released
            assert run.proc.returncode == 0, stderr
            assert "leaked semaphore" not in stderr, stderr
    finally:
        run.kill_all()


@pytest.mark.ros
def test_ctrl_c_ends_a_node_started_with_sigint_ignored():
    """A node started as a background job (SIGINT ignored at exec) still ends cleanly on
    SIGINT, its worker with it (it used to keep running until a SIGTERM)."""
    run = NodeRun(ignore_sigint=True)
    try:
        run.worker()
        waited, left = run.stop(signal.SIGINT)
        assert not left, f"left {waited:.1f} s after SIGINT: {_describe(left)}"
        assert run.proc.returncode == 0, run.proc.stderr.read()
    finally:
        run.kill_all()


# ---------------------------------------------------------------- the lifeline alone
#: A parent that starts one worker (bound by the lifeline, then busy) and prints its pid.
PARENT = textwrap.dedent("""
    import subprocess, sys, time
    worker = subprocess.Popen([sys.executable, "-c", sys.argv[1], sys.argv[2]])
    print(worker.pid, flush=True)
    time.sleep(600)
""")
WORKER = textwrap.dedent("""
    import os, sys
    from drillriser_ros.monitors import lifeline
    lifeline.bind_to_parent(os.getppid(), death_signal=sys.argv[1] == "signal")
    if sys.argv[1] == "signal":
        sum(range(10 ** 12))  # one C call that holds the GIL: no thread of ours runs
    else:
        while True:  # Python bytecode: the watchdog thread gets its turns
            sum(range(10 ** 4))
""")


@pytest.mark.parametrize("mode", ["signal", "watchdog"])
def test_a_bound_worker_ends_with_its_parent(mode):
    parent = subprocess.Popen([sys.executable, "-c", PARENT, WORKER, mode], cwd=ROOT,
                              stdout=subprocess.PIPE, text=True)
    worker = None
    try:
        worker = psutil.Process(int(parent.stdout.readline()))
        deadline = time.monotonic() + WAIT_S
        while _cpu(worker) < 0.5 and time.monotonic() < deadline:  # bound and computing
            time.sleep(0.05)
        parent.kill()
        parent.wait()
        waited, left = _gone([worker], POLL_S)
        assert not left and waited <= DEADLINE_S, f"{mode}: worker left after {waited:.2f} s"
    finally:
        if worker is not None:
            try:
                worker.kill()
            except psutil.Error:
                pass
        parent.kill()
        parent.wait()
        parent.stdout.close()


def test_a_worker_whose_parent_is_already_gone_exits_at_once():
    code = ("import os; from drillriser_ros.monitors import lifeline; "
            "lifeline.bind_to_parent(os.getppid() + 1); print('still here')")
    res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                         text=True, timeout=60)
    from drillriser_ros.monitors.lifeline import ORPHAN_EXIT_STATUS

    assert res.returncode == ORPHAN_EXIT_STATUS and "still here" not in res.stdout
