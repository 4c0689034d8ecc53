"""The one-worker process pool behind the node's background computations (the watch circle,
the current estimate), and its in-process stand-in for replay and tests. No rclpy import.

:func:`spawn_pool` starts one *spawn* worker tied to this process by
:func:`.lifeline.init_worker` (spawn: the worker's parent is this process, which its
lifeline watches); :func:`stop_pool` shuts it down without waiting and ends its process;
:func:`wait_done` blocks on a pending job (tests and tools, never the node);
:class:`InProcessExecutor` runs each job at once in the calling process.
"""

from __future__ import annotations

import multiprocessing
import os
import time
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor
from typing import Any

from .lifeline import init_worker


def spawn_pool(nice: int) -> ProcessPoolExecutor:
    """One spawned worker process, ``nice`` added to its niceness (on the idle policy)."""
    ctx = multiprocessing.get_context("spawn")
    return ProcessPoolExecutor(max_workers=1, mp_context=ctx, initializer=init_worker,
                               initargs=(os.getpid(), nice))


def stop_pool(pool: Any, terminate: bool = False) -> None:
    """Shut ``pool`` down without waiting (pending jobs cancelled); with ``terminate`` end its
    worker processes too (a running job is abandoned)."""
    if pool is None:
        return
    pool.shutdown(wait=False, cancel_futures=True)
    if terminate:
        for p in list((getattr(pool, "_processes", None) or {}).values()):
            p.terminate()
            p.join(timeout=2.0)


def wait_done(pending: Callable[[], Future | None], timeout: float) -> bool:
    """Block until ``pending()`` is None or done; False after ``timeout`` [s]."""
    deadline = time.monotonic() + timeout
    while (fut := pending()) is not None and not fut.done():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.02)
    return True


class InProcessExecutor:
    """Runs each job at once in the calling process: ``entry`` (a worker process's entry
    point) on ``worker``, any other function as it is (deterministic: the results depend
    only on the jobs given; for replay and tests)."""

    def __init__(self, worker: Callable[..., Any], entry: Callable[..., Any]) -> None:
        self.worker = worker
        self._entry = entry

    def submit(self, fn: Callable, *args: Any) -> Future:
        f: Future = Future()
        f.set_result(self.worker(*args) if fn is self._entry else fn(*args))
        return f

    def shutdown(self, wait: bool = True, cancel_futures: bool = False) -> None:
        """Nothing to stop."""
