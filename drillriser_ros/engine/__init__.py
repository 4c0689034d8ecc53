"""The drillstring-riser physics engine: numpy/scipy and numba kernels, no ROS, file or
plotting imports. The case it runs is :mod:`drillriser_ros.case`."""

from .integrator import StepFailed
from .postpro import PipeResponse, Snapshot
from .twin import Twin

__all__ = ["PipeResponse", "Snapshot", "StepFailed", "Twin"]
