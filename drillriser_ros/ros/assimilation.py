"""The measured angles inside :class:`~drillriser_ros.ros.node.TwinNode`: the
``model_vs_measured`` and ``current_estimate`` statuses, ``riser/measured/residuals``,
``sea_state/current_estimate`` and ``sea_state/current_profile_estimate``, and, with
``assimilation.use_estimate``, the twin run on the estimated current.

The monitors are :mod:`drillriser_ros.monitors.assimilation` (no ROS); this is the glue: a
1 Hz timer takes the latest accepted ``riser/measured/joint_states`` sample (once, at its
stamp), sets it beside the latest completed state's angles and vessel offset, polls the
background fit and publishes (a replay does the same at model time:
:class:`drillriser_ros.replay.hooks.ReplayAssimilation`). docs/assimilation.md describes
the method and its limits.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from geometry_msgs.msg import Vector3Stamped
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from ..interface import OUTPUTS
from ..messages import conversions as conv
from ..monitors.assimilation import PARAMETERS, Assimilation, profile_rows, residual_fields
from ..monitors.diagnostics import Status
from .hooks import operating_parameters
from .qos import STATE_QOS

RESIDUAL_TOPIC = OUTPUTS["measured_residuals"].name
ESTIMATE_TOPIC = OUTPUTS["current_estimate"].name
PROFILE_ESTIMATE_TOPIC = OUTPUTS["current_profile_estimate"].name


def _descriptor(text: str, bounds: tuple[float, float] | None) -> ParameterDescriptor:
    d = ParameterDescriptor(description=f"{text} (read at start; docs/assimilation.md)",
                            read_only=True)
    if bounds is not None:
        d.floating_point_range = [FloatingPointRange(from_value=float(bounds[0]),
                                                     to_value=float(bounds[1]), step=0.0)]
    return d


class NodeAssimilation:
    """Model against measurement and the current estimate of a running node."""

    def __init__(self, node: Any) -> None:
        self.node = node
        for name, (default, text, bounds) in PARAMETERS.items():
            if not node.has_parameter(name):
                node.declare_parameter(name, default, _descriptor(text, bounds))
        values = {name: node.get_parameter(name).value for name in PARAMETERS}
        timeout = float(node.inputs.slots["measured_joints"].timeout)
        self.shared = Assimilation(node.case, values, timeout)
        self.residuals = self.shared.residuals
        self.estimator = self.shared.estimator
        self.pub_residual = node.create_publisher(JointState, RESIDUAL_TOPIC, STATE_QOS)
        self.pub_estimate = node.create_publisher(Vector3Stamped, ESTIMATE_TOPIC, STATE_QOS)
        self.pub_profile = node.create_publisher(Float64MultiArray, PROFILE_ESTIMATE_TOPIC,
                                                 STATE_QOS)
        node.updater.add(self.statuses)
        self.timer = node.create_timer(1.0, self.tick)

    @property
    def use_estimate(self) -> bool:
        """``assimilation.use_estimate``."""
        return self.shared.use_estimate

    @property
    def applied(self) -> tuple[float, float] | None:
        """The surface velocity last handed to the twin (east, north) [m/s], or None."""
        return self.shared.applied

    def _publish(self, pub: Any, topic: str, msg: Any) -> None:
        self.node._publish(pub, topic, msg, self.node.get_clock().now().nanoseconds)

    def _operating(self) -> dict[str, float]:
        return operating_parameters(self.node)

    def tick(self) -> None:
        """Once a second: take a new measured sample in, poll the fit, publish."""
        node = self.node
        now = node.now()
        if now <= 0.0:
            return
        snap = node.snapshot
        with node.engine.inputs_lock:
            joint, prior_rows, measured_current = self.shared.take(node.inputs, now, snap)
        if joint is not None:
            sample, residual = joint
            stamp = node.get_clock().now().to_msg()
            msg = JointState(header=conv.header(stamp, node.frame_id),
                             **residual_fields(residual, sample))
            self._publish(self.pub_residual, RESIDUAL_TOPIC, msg)
        got, apply = self.shared.poll(now, self._operating(), node.twin.inputs.wind_velocity,
                                      prior_rows, measured_current)
        if got:
            self._publish_estimate()
        if apply is not None:
            node.engine.call(lambda v=apply: node.twin.set_inputs(current_velocity=v,
                                                                  current_profile=()))

    def _publish_estimate(self) -> None:
        e = self.estimator.estimate
        if e is None:
            return
        node = self.node
        hdr = conv.header(node.get_clock().now().to_msg(), node.frame_id)
        self._publish(self.pub_estimate, ESTIMATE_TOPIC, conv.velocity_to_msg(hdr, *e.velocity))
        self._publish(self.pub_profile, PROFILE_ESTIMATE_TOPIC,
                      conv.profile_to_msg(self.profile_rows()))

    def profile_rows(self) -> np.ndarray:
        """The estimated profile as ``sea_state/current_profile`` rows (depth below the
        surface [m], east, north [m/s])."""
        return profile_rows(self.node.case, self.estimator.estimate,
                            self.node.twin.inputs.wind_velocity)

    def statuses(self) -> list[Status]:
        """The ``model_vs_measured`` and ``current_estimate`` statuses."""
        return self.shared.statuses(self.node.updater.status, self.node.now())

    def close(self) -> None:
        """Stop the worker process."""
        self.shared.close()
