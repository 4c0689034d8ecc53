"""The drillstring-riser physics engine: pure numpy/scipy, no ROS, file or plotting imports."""

from .config import Case, ConfigError, case_from_dict, case_to_dict, with_overrides
from .integrator import StepFailed
from .postpro import PipeResponse, Snapshot
from .twin import Twin

__all__ = ["Case", "ConfigError", "PipeResponse", "Snapshot", "StepFailed", "Twin",
           "case_from_dict", "case_to_dict", "with_overrides"]
