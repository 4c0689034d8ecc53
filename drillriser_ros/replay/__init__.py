"""Replay: a recording's inputs drive the twin at their recorded times, offline or onto live topics.

    rec = load_recording("rig.mcap")            # any ros2-profile MCAP with the input topics
    result = replay(rec, case, "out.mcap", ReplaySettings(rate=0.0))

Inputs (topic, type, meaning; topics may carry a namespace or a leading ``/``):

* ``vessel/offset`` geometry_msgs/PointStamped: riser top offset (x east, y north) [m]
* ``sea_state/wave`` Vector3Stamped: (x height H [m], y period [s], z direction [deg])
* ``sea_state/current`` Vector3Stamped: surface current (east, north) [m/s]
* ``sea_state/current_profile`` std_msgs/Float64MultiArray: rows (depth [m], east, north)
* ``sea_state/wind`` Vector3Stamped: wind at 10 m (east, north) [m/s]

Timing: model time 0 is the log time of the first message of the recording; each input is
validated (as the live node does, :class:`~drillriser_ros.monitors.inputs.InputSet`) and applied at
the first step boundary at or after its log time; the engine advances in fixed steps of
``case.time.step``. Outputs are the live node's topics (``riser/joint_states``,
``riser/profile``, ``drillstring/profile``, ``riser/markers``, ``/diagnostics``), built with the
node's conversion functions (:mod:`drillriser_ros.messages.conversions`) at its publish rate and
stamped with model time (first log time + model seconds), so the same recording, case and
settings give byte-identical payloads. The inputs are copied into the output file unchanged.

Modules: :mod:`.recording` (reading a recording's inputs), :mod:`.run` (the offline replay),
:mod:`.hooks` (the monitors in a replay), :mod:`.synthetic` (a rig feed written by another
writer, for tests and benchmarks). Playback onto live ROS topics (like ``ros2 bag play``) is
:mod:`drillriser_ros.ros.playback`.
"""

from .recording import InputEvent, Recording, load_recording
from .run import DEFAULT_PUBLISH_RATE, ReplayResult, ReplaySettings, payloads, replay
from .synthetic import write_synthetic_recording

__all__ = ["DEFAULT_PUBLISH_RATE", "InputEvent", "Recording", "ReplayResult", "ReplaySettings",
           "load_recording", "payloads", "replay", "write_synthetic_recording"]
