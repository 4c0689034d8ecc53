"""Worker processes that end with the process that started them.

A ``multiprocessing`` child outlives a parent that is killed (SIGKILL, the OOM killer, a
crash): nothing tells it the parent is gone. :func:`bind_to_parent`, called first in a
worker's initializer, ties the worker to its parent twice:

- on Linux, ``prctl(PR_SET_PDEATHSIG, SIGTERM)`` (through ctypes on libc): the kernel sends
  the worker SIGTERM, at its default disposition (end at once, whatever the worker's main
  thread is doing), when the parent exits. The parent may have died before ``prctl`` ran,
  so the parent's pid is checked right after;
- everywhere, a daemon thread compares ``os.getppid()`` with the parent's pid every
  :data:`PARENT_POLL_PERIOD` s and ends the worker when they differ (an orphan is adopted
  by init or a subreaper, so its parent pid changes and never comes back). It runs while
  the main thread computes, as long as that computation lets go of the GIL now and then.

"Parent" means the process that called ``Process.start()``, which is the node with the
*spawn* start method (with *forkserver* it would be the server: the watch circle uses
*spawn*). The kernel sends the signal when the parent *thread* that started the worker
exits: the node starts its workers from its executor's thread, the main thread, which lives
as long as the process.

:func:`init_worker` is the initializer of every worker pool (``ProcessPoolExecutor(...,
initializer=init_worker, initargs=(os.getpid(), nice))``): it lives in this small module,
standard library only, so a spawned worker is tied to its parent a tenth of a second after
it starts, before the first job imports the engine.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import threading
import time

#: How often the watchdog thread compares the parent's pid [s] (a worker outlives its
#: parent by at most this much where the kernel signal is not available).
PARENT_POLL_PERIOD = 0.5
#: The signal the kernel sends the worker when its parent exits.
DEATH_SIGNAL = signal.SIGTERM
#: ``PR_SET_PDEATHSIG`` from <linux/prctl.h>.
PR_SET_PDEATHSIG = 1
#: Exit status of a worker that found its parent gone (128 + SIGTERM, as if signalled).
ORPHAN_EXIT_STATUS = 128 + int(signal.SIGTERM)


def set_parent_death_signal(sig: int = DEATH_SIGNAL) -> bool:
    """Ask the kernel to send ``sig`` to this process when its parent exits (Linux only).

    Returns True when the request was accepted, False where it is not available.
    """
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(PR_SET_PDEATHSIG, int(sig), 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def parent_gone(parent_pid: int) -> bool:
    """True when this process's parent is no longer ``parent_pid`` (it died)."""
    return os.getppid() != parent_pid


def _watch(parent_pid: int, period: float) -> None:
    while not parent_gone(parent_pid):
        time.sleep(period)
    os._exit(ORPHAN_EXIT_STATUS)  # no clean-up: the queues to the parent are dead


def bind_to_parent(parent_pid: int | None = None, *, death_signal: bool = True,
                   period: float = PARENT_POLL_PERIOD) -> threading.Thread:
    """Make this (worker) process end within ``period`` s of its parent's death.

    Call it from the worker's main thread, first in its initializer. ``parent_pid`` is the
    pid of the process that started the worker (default: the present parent); if it is
    already gone the worker exits at once. ``death_signal=False`` leaves out the kernel
    signal (the watchdog alone, as on a system without ``prctl``). Returns the watchdog
    thread.
    """
    expected = os.getppid() if parent_pid is None else int(parent_pid)
    if death_signal:
        if threading.current_thread() is threading.main_thread():
            signal.signal(DEATH_SIGNAL, signal.SIG_DFL)  # end at once, not via a handler
        set_parent_death_signal(DEATH_SIGNAL)
    if parent_gone(expected):  # died before the signal was asked for, or a wrong pid
        os._exit(ORPHAN_EXIT_STATUS)
    watchdog = threading.Thread(target=_watch, args=(expected, float(period)),
                                name="drillriser-lifeline", daemon=True)
    watchdog.start()
    return watchdog


def init_worker(parent_pid: int, nice: int = 0) -> None:
    """Initializer of a worker pool: tie the worker to ``parent_pid`` (:func:`bind_to_parent`),
    then, when ``nice`` > 0, step it out of the node's way: on Linux the ``SCHED_IDLE``
    policy (the worker runs only on a core no other task wants, and a node thread that wakes
    takes the core at once, where a nice of 19 still lets the worker finish its slice), else
    ``nice`` added to its niceness."""
    bind_to_parent(parent_pid)
    if nice <= 0:
        return
    if hasattr(os, "sched_setscheduler") and hasattr(os, "SCHED_IDLE"):
        try:
            os.sched_setscheduler(0, os.SCHED_IDLE, os.sched_param(0))
            return
        except OSError:
            pass
    if hasattr(os, "nice"):
        try:
            os.nice(nice)
        except OSError:
            pass
