"""The live drift-off: the watch-circle worker computes a drift-off from the job's offset and
``drillriser: watch_circle`` carries its time to POD and to red (no rclpy: the manager with
its in-process executor)."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from drillriser_ros.assessments import operability as op
from drillriser_ros.assessments import vessel_drift as vd
from drillriser_ros.assessments.limits import Limits
from drillriser_ros.engine.environment import SeaInputs
from drillriser_ros.engine.twin import Twin
from drillriser_ros.io.case_file import load_case
from drillriser_ros.monitors import watch_circle as wc
from drillriser_ros.monitors.diagnostics import Updater
from drillriser_ros.monitors.watch_circle_worker import drive_heading

CASE_FILE = Path(__file__).resolve().parents[2] / "config" / "cases" / \
    "deepwater_2000m_operational.yaml"
OPERATING = {"riser_top_tension_ratio": 2.0, "drillstring_top_tension_ratio": 1.0,
             "weight_on_bit": 0.0}


def test_status_carries_the_drift_off_from_the_present_offset():
    case = load_case(CASE_FILE, {"mesh.element_length": 40.0})
    settings = op.Operability(headings=4)
    m = wc.WatchCircleManager(case, settings, Limits(),
                              executor_factory=wc.InProcessExecutor)
    sea = SeaInputs.from_case(case)
    current = np.array(sea.current_velocity)
    m.observe(0.0, (60.0, 0.0))
    m.poll(0.0, sea, current, OPERATING)
    assert m.poll(1.0, sea, current, OPERATING)
    d = m.drift_off
    assert d is not None and d.heading == 0.0 and d.governing == "stroke"
    # the same drift-off computed directly, from 60 m downstream
    twin = Twin(case)
    ref = vd.drift_now(twin, Limits(), settings, (60.0, 0.0))
    assert math.isclose(d.pod_time, ref.pod_time, rel_tol=1e-3)
    assert d.red_time == d.pod_time - settings.disconnect_time
    # from the well centre the POD is later (the drift starts further from it)
    centre = vd.drift_now(twin, Limits(), settings, (0.0, 0.0), heading=0.0)
    assert centre.pod_time > d.pod_time + 30.0
    up = Updater("riser", "test")
    status = m.circle_status(up.status, 1.0, m.circle_level())
    kv = dict(status.values)
    assert float(kv["drift_off_time_to_pod_s"]) == float(f"{d.pod_time:.6g}")
    assert float(kv["drift_off_time_to_red_s"]) == float(f"{d.red_time:.6g}")
    assert kv["drift_off_governing"] == "stroke" and kv["drift_off_heading_deg"] == "0"


def test_a_failed_drift_off_leaves_the_circle(monkeypatch):
    """The drift-off is an extra of the job: when it fails the circle and advice still come."""
    case = load_case(CASE_FILE, {"mesh.element_length": 40.0})

    def fail(*_args, **_kwargs):
        raise RuntimeError("no drift today")

    monkeypatch.setattr(vd, "drift_now", fail)
    job = wc.CircleJob(1, case, replace(SeaInputs.from_case(case)), 2.0, 1.0, 0.0, (0.0, 0.0),
                       Limits(), op.Operability(headings=4))
    res = wc.Worker()(job)
    assert res.error == "" and res.circle is not None and res.drift is None


def test_status_carries_a_drive_off_sooner_than_the_drift_off():
    """Full thrust along the present offset's direction (the job has no vessel heading)
    reaches the point of disconnect before the drift-off along the same track."""
    case = load_case(CASE_FILE, {"mesh.element_length": 40.0})
    m = wc.WatchCircleManager(case, op.Operability(headings=4), Limits(),
                              executor_factory=wc.InProcessExecutor)
    sea = SeaInputs.from_case(case)
    current = np.array(sea.current_velocity)
    m.observe(0.0, (0.0, 60.0))
    m.poll(0.0, sea, current, OPERATING)
    assert m.poll(1.0, sea, current, OPERATING)
    drift, drive = m.drift_off, m.drive_off
    assert drift is not None and drive is not None and drive.mode == "drive"
    assert drive.heading == drift.heading == math.pi / 2
    assert math.isfinite(drive.pod_time) and drive.pod_time < drift.pod_time
    kv = dict(m.circle_status(Updater("riser", "test").status, 1.0, m.circle_level()).values)
    assert float(kv["drive_off_time_to_pod_s"]) == float(f"{drive.pod_time:.6g}")
    assert float(kv["drive_off_time_to_red_s"]) == float(f"{drive.red_time:.6g}")
    assert float(kv["drive_off_time_to_pod_s"]) < float(kv["drift_off_time_to_pod_s"])
    assert kv["drive_off_governing"] == drive.governing
    assert kv["drive_off_heading_deg"] == "90"
    assert kv["drive_off_note"] == "no vessel heading: along the offset from the well"


def test_the_drive_off_runs_along_the_vessel_heading_when_known():
    case = load_case(CASE_FILE, {"mesh.element_length": 40.0})
    sea = SeaInputs.from_case(case)
    job = wc.CircleJob(1, case, sea, 2.0, 1.0, 0.0, (60.0, 0.0), Limits(),
                       op.Operability(headings=4), circle=False, heading=math.pi)
    assert drive_heading(job) == (math.pi, "along the vessel heading")
    assert drive_heading(replace(job, heading=None))[0] == 0.0
    centre = replace(job, heading=None, offset=(0.0, 0.0))
    assert drive_heading(centre)[0] == math.radians(sea.wave_direction)
    res = wc.Worker()(job)
    assert res.drive is not None and res.drive.heading == math.pi
    assert res.drive_note == "along the vessel heading"


def test_a_failed_drive_off_leaves_the_circle_and_the_drift_off(monkeypatch):
    case = load_case(CASE_FILE, {"mesh.element_length": 40.0})
    real = vd.drift_circle

    def fail_drive(*args, **kwargs):
        if kwargs.get("mode") == "drive":
            raise RuntimeError("no drive today")
        return real(*args, **kwargs)

    monkeypatch.setattr(vd, "drift_circle", fail_drive)
    job = wc.CircleJob(1, case, SeaInputs.from_case(case), 2.0, 1.0, 0.0, (60.0, 0.0),
                       Limits(), op.Operability(headings=4))
    res = wc.Worker()(job)
    assert res.error == "" and res.circle is not None and res.drift is not None
    assert res.drive is None and res.drive_note == ""
