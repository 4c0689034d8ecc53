"""Fixtures of the sweep tests: a small coarse sweep file and a loopback Dask cluster."""

from __future__ import annotations

from pathlib import Path

import pytest

#: Three coarse cases that run in well under a second each, and one with a bad value.
SMALL_SWEEP = """\
name: small
base: paper_2000m.yaml
set:
  mesh.element_length: 25.0
mode: zipped
parameters:
  water_depth: [300, 350, 400, 400]
  riser.wall_thickness: [0.0191, 0.0191, 0.0191, -0.01]
analysis:
  type: simulate
  duration_periods: 1.0
  window_periods: 0.5
"""


@pytest.fixture
def small_sweep(tmp_path: Path) -> Path:
    """The small sweep file in a temporary directory."""
    p = tmp_path / "small.yaml"
    p.write_text(SMALL_SWEEP)
    return p


@pytest.fixture(scope="module")
def dask_client():
    """A client on a 2-worker LocalCluster made by the sweep runner (loopback only)."""
    from drillriser_ros.sweep.runner import dask_client as make

    with make(None, 2) as client:
        yield client
