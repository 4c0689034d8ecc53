"""The watch circle in Rerun: the node sink draws a ``riser/watch_circle`` MarkerArray on
the sea surface (true scale) and in the plan-view panel."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest
from test_rerun_sink import read_rrd

from drillriser_ros.assessments import operability as op
from drillriser_ros.assessments.limits import Limits
from drillriser_ros.engine.twin import Twin
from drillriser_ros.io.case_file import load_case
from drillriser_ros.io.rerun.watch_circle import POLAR, SURFACE

pytestmark = pytest.mark.io


def test_node_sink_draws_the_circles(tmp_path):
    from std_msgs.msg import Header

    from drillriser_ros.io.rerun.hooks import NodeRerunSink
    from drillriser_ros.messages.watch_circle import watch_circle_markers

    case = load_case(None, {"water_depth": 500.0, "mesh.element_length": 25.0,
                            "environment.current.surface_speed": 0.3,
                            "riser.top_tension_ratio": 2.5})
    twin = Twin(case)
    circle = op.watch_circle(twin, Limits(), op.Operability(headings=8))
    msg = watch_circle_markers(circle, (2.0, 1.0), [(0.0, 0.0), (2.0, 1.0)],
                               Header(frame_id="well"), case.water_depth)
    node = SimpleNamespace(case=case, twin=twin, snapshot=twin.snapshot())
    out = tmp_path / "wc.rrd"
    sink = NodeRerunSink(node, out)
    sink.on_outputs("riser/watch_circle", msg, 0)
    sink.close()
    temporal, _, _ = read_rrd(out)
    strips = temporal[f"/{SURFACE}/yellow"][-1][1]["LineStrips3D:strips"][0]
    pts = np.asarray(strips, float)
    np.testing.assert_allclose(np.hypot(pts[:-1, 0], pts[:-1, 1]), circle.drilling,
                               rtol=1e-6)  # float32 in Rerun
    np.testing.assert_allclose(pts[:, 2], case.water_depth)
    plan = np.asarray(temporal[f"/{POLAR}/red"][-1][1]["LineStrips2D:strips"][0], float)
    np.testing.assert_allclose(np.hypot(plan[:-1, 0], plan[:-1, 1]), circle.red, rtol=1e-6)
    red3d = np.asarray(temporal[f"/{SURFACE}/red"][-1][1]["LineStrips3D:strips"][0], float)
    np.testing.assert_array_equal(plan[:, 0], red3d[:, 0])
    np.testing.assert_array_equal(plan[:, 1], -red3d[:, 1])  # north up in the panel
    vessel = temporal[f"/{POLAR}/vessel"][-1][1]["Points2D:positions"][0]
    assert vessel == pytest.approx([2.0, -1.0])  # north up: y is -north
    assert f"/{SURFACE}/trail" in temporal


def test_sectors_are_labelled_from_the_markers_and_from_the_circle(tmp_path):
    """The live view (from the markers) and an offline recording (from the circle) label
    each sector of equal governing check with its short name, at the same places."""
    import rerun as rr
    from std_msgs.msg import Header

    from drillriser_ros.io.rerun.watch_circle import (
        SECTOR_LABELS,
        log_watch_circle,
        log_watch_circle_markers,
        sector_labels,
    )
    from drillriser_ros.messages.watch_circle import watch_circle_markers

    case = load_case(None, {"water_depth": 500.0, "mesh.element_length": 25.0,
                            "environment.current.surface_speed": 0.3,
                            "riser.top_tension_ratio": 2.5})
    circle = op.watch_circle(Twin(case), Limits(), op.Operability(headings=8))
    # stroke over half the headings of the red circle: two sectors there
    circle = dataclasses.replace(circle, non_drilling_governing=(
        "stroke",) * 4 + circle.non_drilling_governing[4:])
    expected = sector_labels(circle)
    assert "stroke" in [text for *_, text in expected]
    msg = watch_circle_markers(circle, (2.0, 1.0), [], Header(frame_id="well"),
                               case.water_depth)
    out = {}
    for how in ("markers", "circle"):
        out[how] = tmp_path / f"{how}.rrd"
        rec = rr.RecordingStream("drillriser_test")
        rec.save(out[how])
        if how == "markers":
            log_watch_circle_markers(rec, 0.0, msg)
        else:
            log_watch_circle(rec, 0.0, circle, (2.0, 1.0), case.water_depth)
        rec.flush()
        rec.disconnect()
        temporal, _, _ = read_rrd(out[how])
        plan = temporal[f"/{POLAR}/{SECTOR_LABELS}"][-1][1]
        assert plan["Points2D:labels"] == [text for *_, text in expected]
        np.testing.assert_allclose(np.asarray(plan["Points2D:positions"], float),
                                   [(x, -y) for _, x, y, _ in expected], rtol=1e-6, atol=1e-4)
        surface = temporal[f"/{SURFACE}/{SECTOR_LABELS}"][-1][1]
        assert surface["Points3D:labels"] == plan["Points2D:labels"]


def test_node_sink_draws_measured_angles_beside_the_model(tmp_path):
    """``riser/measured/residuals`` and ``sea_state/current_estimate``: the measured angles
    beside the model's [deg] and the fitted current beside the twin's [m/s]."""
    import math

    from geometry_msgs.msg import Vector3Stamped
    from sensor_msgs.msg import JointState

    from drillriser_ros.assessments.current_estimate import ANGLE_NAMES
    from drillriser_ros.io.rerun.blueprint import CURRENT_ESTIMATE, MEASURED
    from drillriser_ros.io.rerun.hooks import NodeRerunSink
    from drillriser_ros.monitors.assimilation import ModelVsMeasured

    case = load_case(None, {"water_depth": 500.0, "mesh.element_length": 25.0})
    twin = Twin(case)
    window = ModelVsMeasured()
    meas = {"upper_flex_joint_x": math.radians(1.5), "lower_flex_joint_y": math.radians(-2.0)}
    window.observe(12.0, meas, np.radians([1.0, 0.2, 0.5, -1.0]), (0.0, 0.0))
    node = SimpleNamespace(case=case, twin=twin, snapshot=twin.snapshot(),
                           assimilation=SimpleNamespace(residuals=window))
    out = tmp_path / "measured.rrd"
    sink = NodeRerunSink(node, out)
    sink.on_outputs("riser/measured/residuals", JointState(), 0)
    est = Vector3Stamped()
    est.vector.x, est.vector.y = 0.6, 0.8
    sink.on_outputs("sea_state/current_estimate", est, 0)
    sink.close()
    temporal, _, _ = read_rrd(out)

    def last(path: str) -> float:
        comps = temporal[f"/{path}"][-1][1]
        return float(np.asarray(next(v for k, v in comps.items() if "scalars" in k.lower()),
                                float).ravel()[0])

    assert last(f"{MEASURED}/upper_flex_joint_x/measured") == pytest.approx(1.5)
    assert last(f"{MEASURED}/upper_flex_joint_x/model") == pytest.approx(1.0)
    assert last(f"{MEASURED}/lower_flex_joint_y/measured") == pytest.approx(-2.0)
    assert f"/{MEASURED}/{ANGLE_NAMES[1]}/measured" not in temporal  # not measured
    assert last(f"{CURRENT_ESTIMATE}/estimate") == pytest.approx(1.0)
    assert last(f"{CURRENT_ESTIMATE}/model") == pytest.approx(
        math.hypot(*twin.inputs.current_velocity))
