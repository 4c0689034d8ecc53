"""The figures draw the limits they are read against: the flex joints' API RP 16Q 2 deg mean
and 4 deg maximum, the allowable von Mises stresses, and the watch-circle figure's rings
labelled off its curves, with a legend that says what the circles are."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from drillriser_ros.assessments import operability as op  # noqa: E402
from drillriser_ros.io import figures  # noqa: E402
from drillriser_ros.io.case_file import load_case  # noqa: E402
from drillriser_ros.io.watch_circle_figure import (  # noqa: E402
    RING_LABEL_CLEARANCE,
    ring_ticks,
    watch_circle_figure,
)


def test_flex_joint_panel_draws_the_api_limits():
    t = np.linspace(0.0, 10.0, 101)
    result = SimpleNamespace(time=t, window_start=0.0,
                             series={"lower_flex_joint_deg": 3.1 + 0.01 * np.sin(t)})
    fig, ax = figures.new_figure()
    figures._joint_drawer(result, "lower")(ax[0, 0])
    lines = {ln.get_label(): ln for ln in ax[0, 0].get_lines()}
    assert lines["mean limit 2° (API RP 16Q, drilling)"].get_ydata()[0] == 2.0
    assert lines["maximum limit 4° (API RP 16Q, drilling)"].get_ydata()[0] == 4.0
    assert ax[0, 0].get_ylim()[1] > 4.0  # both limits in view


def test_allowables_are_the_drilling_alarms():
    case = load_case(None, {})
    a = figures.allowables(case)
    assert a["riser"] == pytest.approx(0.4 * case.riser.yield_strength)
    assert a["drillstring"] == pytest.approx(0.9 * case.drillstring.yield_strength)


def test_ring_labels_leave_out_the_radii_of_the_circles():
    ticks = ring_ticks(200.0, [78.0, 151.0])
    assert ticks and all(abs(t - r) > RING_LABEL_CLEARANCE * 200.0
                         for t in ticks for r in (78.0, 151.0))
    assert 80.0 not in ticks and 40.0 in ticks


def test_watch_circle_figure_writes_a_png_with_several_sectors(tmp_path):
    n = 8
    h = np.arange(n) * (2 * math.pi / n)
    gov = ("lower_flex_joint_mean_angle",) * 4 + ("upper_flex_joint_mean_angle",) * 4
    circle = op.WatchCircle(h, np.full(n, 50.0), gov, np.full(n, 150.0), ("stroke",) * n,
                            np.full(n, 105.0), 1.0, 45.0, (0.5, 0.0), 3.0, {}, 1, 1, 0, 0.0,
                            10, 1e6)
    out = watch_circle_figure(tmp_path / "wc.png", circle, "test")
    assert out.stat().st_size > 10_000
