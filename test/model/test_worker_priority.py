"""A worker pool started with a positive ``nice`` (the watch circle's) runs under Linux's
``SCHED_IDLE`` policy: it takes only a core nothing else wants, so the node's engine and
executor threads keep theirs while the circles are computed."""

from __future__ import annotations

import multiprocessing
import os
import sys
from concurrent.futures import ProcessPoolExecutor

import pytest

from drillriser_ros.monitors.lifeline import init_worker


def _policy() -> tuple[int, int]:
    return os.sched_getscheduler(0), os.getpriority(os.PRIO_PROCESS, 0)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="SCHED_IDLE is Linux's")
@pytest.mark.parametrize(("nice", "idle"), [(19, True), (0, False)])
def test_positive_nice_puts_the_worker_on_the_idle_policy(nice: int, idle: bool) -> None:
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=1, mp_context=ctx, initializer=init_worker,
                             initargs=(os.getpid(), nice)) as pool:
        policy, _ = pool.submit(_policy).result(timeout=60)
    assert (policy == os.SCHED_IDLE) is idle
