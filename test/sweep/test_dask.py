"""Sweeps on Dask distributed: same numbers as in-process, resume, failures, loopback only."""

from __future__ import annotations

import io
import os
import time
from pathlib import Path

import numpy as np
import pandas as pd
import psutil

from drillriser_ros.cli import main
from drillriser_ros.sweep.execute import execute
from drillriser_ros.sweep.plan import plan_sweep
from drillriser_ros.sweep.runner import LOOPBACK, dask_client, run_plan

#: Same code on the same inputs: only BLAS threading (workers run single-threaded) could
#: change the rounding, so the numbers agree to far better than this.
RTOL = 1e-10


def _host(address: str) -> str:
    return address.split("://", 1)[1].rsplit(":", 1)[0]


def _listening(pid: int) -> list[str]:
    return [c.laddr.ip for c in psutil.Process(pid).net_connections(kind="inet")
            if c.status == psutil.CONN_LISTEN]


def test_cluster_binds_to_loopback_only(dask_client):
    info = dask_client.scheduler_info()
    assert _host(info["address"]) == LOOPBACK
    assert len(info["workers"]) == 2
    for addr, w in info["workers"].items():
        assert _host(addr) == LOOPBACK
        assert _host(w["nanny"]) == LOOPBACK
        assert w["nthreads"] == 1
    # every listening socket of the scheduler and nannies (this process) and of the worker
    # processes is on loopback, the scheduler's HTTP endpoint included
    worker_pids = list(dask_client.run(os.getpid).values())
    sockets = [ip for pid in [os.getpid(), *worker_pids] for ip in _listening(pid)]
    assert len(sockets) >= 1 + 2 + 2 * 2  # scheduler + its HTTP, 2 nannies, 2 workers
    assert set(sockets) == {LOOPBACK}


def test_distributed_sweep_matches_in_process_and_fails_the_bad_case_alone(
        dask_client, small_sweep: Path, tmp_path: Path):
    plan = plan_sweep(small_sweep)
    out = tmp_path / "out"
    stream = io.StringIO()
    run = run_plan(plan, out, scheduler=dask_client.scheduler.address, stream=stream)
    assert (run.total, run.computed, run.failed, run.skipped) == (4, 4, 1, 0)

    summary = pd.read_parquet(out / "summary.parquet")
    assert summary["case_index"].tolist() == [0, 1, 2, 3]
    assert summary["status"].tolist() == ["ok", "ok", "ok", "failed"]
    assert "riser.wall_thickness = -0.01 is out of range" in summary["error"][3]
    # the failure is reported with its parameters, one line per finished case off a terminal
    log = stream.getvalue()
    assert log.count(" ok in ") == 3
    assert "riser.wall_thickness=-0.01" in log and "FAILED" in log

    results = pd.read_parquet(out / "results.parquet")
    series = pd.read_parquet(out / "series.parquet")
    assert results["case_index"].unique().tolist() == [0, 1, 2]
    assert {"case_id", "label", "water_depth", "riser.wall_thickness", "z_m", "depth_m",
            "riser_moment_Nm_max", "ds_von_mises_Pa_mean"} <= set(results.columns)
    for task in plan.tasks:
        res = execute(task)  # the same case, in this process
        row = summary[summary["case_id"] == task.case_id].iloc[0]
        assert res.status == row["status"]
        if res.status != "ok":
            continue
        nodes = results[results["case_id"] == task.case_id]
        for col, values in res.nodes.items():
            np.testing.assert_allclose(nodes[col].to_numpy(), values, rtol=RTOL, atol=0)
        np.testing.assert_allclose(row["riser_deflection_max_m"],
                                   res.summary["riser_deflection_max_m"], rtol=RTOL)
        s = series[series["case_id"] == task.case_id]
        np.testing.assert_allclose(s["lower_flex_joint_deg"].to_numpy(),
                                   res.series["lower_flex_joint_deg"], rtol=RTOL, atol=0)

    # --resume skips the three finished cases and reruns only the failed one
    again = run_plan(plan, out, scheduler=dask_client.scheduler.address, resume=True,
                     stream=io.StringIO())
    assert (again.skipped, again.computed, again.failed) == (3, 1, 1)
    # a case whose result file is gone is computed again
    (out / "cases" / f"{plan.tasks[1].case_id}.json").unlink()
    again = run_plan(plan, out, scheduler=dask_client.scheduler.address, resume=True,
                     stream=io.StringIO())
    assert (again.skipped, again.computed, again.failed) == (2, 2, 1)
    after = pd.read_parquet(out / "results.parquet")
    pd.testing.assert_frame_equal(after, results)


def test_command_line_sweep_and_report(dask_client, small_sweep: Path, tmp_path: Path,
                                       capsys):
    out = tmp_path / "cli"
    address = dask_client.scheduler.address
    assert main(["sweep", str(small_sweep), "--out", str(out), "--scheduler", address]) == 1
    text = capsys.readouterr().out
    assert "4 cases, 3 computed ok, 1 failed, 0 skipped" in text
    assert main(["sweep", str(small_sweep), "--out", str(out), "--scheduler", address,
                 "--resume"]) == 1
    assert "3 skipped" in capsys.readouterr().out
    assert main(["report", str(out)]) == 0
    report = (out / "report.md").read_text()
    assert report.count("| ok |") == 3 and "| failed |" in report
    assert "riser.wall_thickness = -0.01 is out of range" in report
    figures = sorted((out / "figures").glob("*.png"))
    assert len(figures) == 10  # the 3x3 comparison and its nine panels
    assert all(0 < f.stat().st_size < 300_000 for f in figures)


def test_local_cluster_leaves_no_worker_process_behind():
    with dask_client(None, 1) as client:
        pids = list(client.run(os.getpid).values())
        assert len(pids) == 1 and pids[0] != os.getpid()
    deadline = time.monotonic() + 20.0
    while time.monotonic() < deadline:
        alive = [p for p in pids if psutil.pid_exists(p) and
                 psutil.Process(p).status() != psutil.STATUS_ZOMBIE]
        if not alive:
            break
        time.sleep(0.2)
    assert not alive
