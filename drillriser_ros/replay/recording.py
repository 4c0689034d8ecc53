"""A recording's inputs, read robustly: :func:`load_recording` gives a :class:`Recording`.

Reads the input topics of :data:`drillriser_ros.interface.INPUTS`, the rig's
(``RIG_INPUTS``) and the riser's measurements (``MEASURED_INPUTS``) (under any namespace
or with a leading ``/``) from any ros2-profile MCAP (ours, or one written by ``ros2 bag
record``); a truncated file gives what is there. Each sample is decoded with its schema's own
text (no ROS needed) and converted as the live node converts it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..interface import INPUTS, MEASURED_INPUTS, RIG_INPUTS, input_name, measured_input_name
from ..io.mcap import read as mcap_read
from ..io.mcap import schemas as mcap_schemas


def _value(name: str, msg: Any) -> Any:
    # lazy: the engine process imports this package; the message packages and compiled
    # passes of conversions would add about 0.09 s to its start
    from ..messages import conversions as conv

    if name == "vessel_offset":
        return conv.offset_from_msg(msg)
    if name == "wave":
        return conv.wave_from_msg(msg)
    if name in ("current", "wind"):
        return conv.velocity_from_msg(msg)
    if name == "current_profile":
        return conv.profile_from_msg(msg)
    if name == "vessel_fix":
        return conv.fix_from_msg(msg)
    if name == "vessel_imu":
        return conv.yaw_from_imu_msg(msg)
    if name == "measured_joints":
        return conv.measured_joints_from_msg(msg)
    if name == "measured_inclinations":
        return conv.inclinations_from_msg(msg)
    if name == "vessel_odometry":
        return conv.offset_from_odometry_msg(msg)
    return conv.value_from_msg(msg)  # the drilling values, the tensioner load


def rig_name(topic: str) -> str | None:
    """The rig input (:data:`~drillriser_ros.interface.RIG_INPUTS`) a topic carries, under any
    namespace, or None."""
    t = topic.strip("/")
    for name, info in RIG_INPUTS.items():
        if t == info.name or t.endswith("/" + info.name):
            return name
    return None


@dataclass(frozen=True)
class InputEvent:
    """One recorded input sample."""

    #: Seconds since the first message of the recording [s].
    t: float
    name: str
    #: Decoded value, or None when the message could not be decoded.
    value: Any
    raw: mcap_read.RawMessage


@dataclass
class Recording:
    """The inputs of one recording, in log-time order, and what the file holds besides."""

    path: Path
    #: Log time of the first message of the file [ns] (model time 0).
    t0_ns: int
    #: Log time of the last message of the file [ns].
    end_ns: int
    events: list[InputEvent]
    #: Topics not used, with the reason.
    ignored: dict[str, str]
    #: Case YAML stored in the file (our own recordings), else None.
    case_yaml: str | None
    #: What could not be read ('' for a complete file).
    loss_report: str
    complete: bool
    #: Channel QoS text per input topic.
    qos: dict[str, str] = field(default_factory=dict)
    #: The rig's inputs (GNSS, heading, odometry, drilling values; ``RIG_INPUTS``), in
    #: log-time order, decoded as the live node decodes them.
    rig_events: list[InputEvent] = field(default_factory=list)
    #: The riser's own measurements (``MEASURED_INPUTS``: the measured flex-joint angles),
    #: in log-time order; they never drive the model.
    measured_events: list[InputEvent] = field(default_factory=list)

    @property
    def duration(self) -> float:
        """Span of the recording [s]."""
        return (self.end_ns - self.t0_ns) / 1e9

    def counts(self) -> dict[str, int]:
        """{input name: samples}."""
        out = {n: 0 for n in INPUTS}
        for e in self.events:
            out[e.name] += 1
        return out


def load_recording(path: str | Path) -> Recording:
    """Read the input topics of ``path`` robustly (a truncated file gives what is there).

    Raises
    ------
    mcap_read.McapReadError
        If the file is not MCAP, or holds no message at all.
    """
    s = mcap_read.scan(path, topics=lambda t: input_name(t) is not None
                       or rig_name(t) is not None or measured_input_name(t) is not None)
    msgs = mcap_read.sorted_messages(s)
    if s.first_ns is None or s.last_ns is None:
        raise mcap_read.McapReadError(f"{path}: no readable messages"
                                      + (f" ({s.loss_report()})" if s.loss_report() else ""))
    t0, end = s.first_ns, s.last_ns
    ignored: dict[str, str] = {}
    use: dict[int, str] = {}
    qos: dict[str, str] = {}
    for cid, ch in s.channels.items():
        name = input_name(ch.topic)
        sch = s.schemas.get(ch.schema_id)
        # the rig's inputs (a wrong type: left out silently) and the riser's measurements
        # (a wrong type: reported)
        rig = rig_name(ch.topic) if name is None else None
        meas = measured_input_name(ch.topic) if name is None and rig is None else None
        if rig is not None or meas is not None:
            extra = rig or meas
            want = (RIG_INPUTS[rig] if rig else MEASURED_INPUTS[meas]).type_name
            if sch is not None and ch.message_encoding == "cdr" and sch.name in (
                    want, want.replace("/msg/", "/")):
                use[cid] = extra
            elif meas is not None:
                ignored[ch.topic] = f"type {sch.name if sch else '?'}, expected {want}"
            continue
        if name is None:
            ignored.setdefault(ch.topic, "not an input topic")
            continue
        want = INPUTS[name].type_name
        have = sch.name if sch else ""
        try:
            ok = mcap_schemas.full_name(have) == want
        except mcap_schemas.SchemaError:
            ok = False
        if not ok or ch.message_encoding != "cdr":
            ignored[ch.topic] = f"type {have or '?'} ({ch.message_encoding}), expected {want}"
            continue
        use[cid] = name
        qos[ch.topic] = ch.metadata.get("offered_qos_profiles", "")
    decoders: dict[int, Any] = {}
    events: list[InputEvent] = []
    rig_events: list[InputEvent] = []
    measured_events: list[InputEvent] = []
    for m in msgs:
        name = use.get(m.channel_id)
        if name is None:
            continue
        dec = decoders.get(m.channel_id)
        if dec is None:
            ch = s.channels[m.channel_id]
            dec = decoders[m.channel_id] = mcap_read.decoder_for(s.schemas[ch.schema_id], ch)
        try:
            value = _value(name, dec(m.data))
        except Exception:  # noqa: BLE001 - a malformed sample is rejected like the node does
            value = None
        event = InputEvent((m.log_time - t0) / 1e9, name, value, m)
        (rig_events if name in RIG_INPUTS else measured_events if name in MEASURED_INPUTS
         else events).append(event)
    case_meta = s.metadata_dict("case")
    return Recording(Path(path), t0, end, events, ignored,
                     case_meta.get("yaml") if case_meta else None, s.loss_report(), s.complete,
                     qos, rig_events, measured_events)
