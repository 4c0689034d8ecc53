"""Rerun visualisation of the twin, one module per concern.

* :mod:`.spec`: where the stream goes (:class:`SinkSpec`: file, gRPC server, connect, spawn),
  how it is drawn (:class:`RerunSettings`), the lazy import of ``rerun``;
* :mod:`.frame`: what one frame draws (:class:`FrameLogger`, :class:`FrameExtras`);
* :mod:`.transport`: the threaded, never-blocking sink (:class:`RerunSink`);
* :mod:`.hooks`: the sink wired into ``simulate`` and the live node, and :func:`write_rrd`;
* :mod:`.blueprint`: entity paths and the viewer layout that travels with a recording.

The names below are re-exported for convenience; ``rerun`` itself is imported only when a
sink starts (importing this package does not need rerun-sdk).
"""

from .frame import FrameExtras, FrameLogger, extras_from_twin, utilisation_colors
from .hooks import NodeRerunSink, SimulateHook, write_rrd
from .spec import RERUN_VERSION, RerunSettings, RerunUnavailable, SinkSpec, require_rerun
from .transport import RerunSink, SinkStats

__all__ = ["RERUN_VERSION", "FrameExtras", "FrameLogger", "NodeRerunSink", "RerunSettings",
           "RerunSink", "RerunUnavailable", "SimulateHook", "SinkSpec", "SinkStats",
           "extras_from_twin", "require_rerun", "utilisation_colors", "write_rrd"]
