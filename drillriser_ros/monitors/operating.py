"""The operating point from live drilling data: which values are in use and when the twin
takes them (no ROS imports; shared by the node and the replay).

Each drilling input stands in for one operating value while it is fresh or held stale:

========================  =====================================  ==========================
input                     operating value (``Twin.set_operating``)  applied
========================  =====================================  ==========================
``drilling/hook_load``    drillstring top tension: off-bottom       rebuild, state kept
                          hook load = hook load + weight on bit
``drilling/weight_on_bit``  weight on bit                           rebuild, state kept
``drilling/rotary_speed``   ``drillstring.rpm`` (friction surface   rebuild; a resync when
                          speed, bit excitation at rpm / 60)        the bit follows the rpm
``drilling/mud_density``    ``fluids.mud_density`` (internal fluid  rebuild, state kept
                          weight and mass)
``riser/tensioner_load``    riser top tension [N]                    rebuild, state kept
========================  =====================================  ==========================

The rebuild (:meth:`~drillriser_ros.engine.twin.Twin.set_operating`: the structure and its
matrices, about 15 ms for the paper's case) happens at most once per ``interval`` model or
node seconds, with every value that changed since; a rotary speed change of at least
``rpm_step`` also waits ``rpm_interval`` since the last one, because it resynchronises the
twin (the bit excitation's phase would jump: it ramps again from zero instead).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from ..case.schema import Case
from ..engine.plausibility import wellhead_tension_status
from .diagnostics import fmt
from .inputs import OPERATING_INPUTS

#: Status keys of the drilling values in use, in report order.
STATUS_KEYS: dict[str, str] = {"hook_load": "hook_load_N", "weight_on_bit": "weight_on_bit_N",
                               "rotary_speed": "rotary_speed_rpm",
                               "mud_density": "mud_density_kg_m3",
                               "tensioner_load": "tensioner_load_N"}


@dataclass
class OperatingFollower:
    """Which drilling values the twin should run at, and whether a change is due.

    ``base``: :meth:`Twin.set_operating` keyword arguments from the ``operating.*``
    parameters (:func:`~.params.operating_request`); ``live``: the latest accepted drilling
    values by input name (held when stale: the last good value stays in use).
    """

    base: dict[str, float]
    #: Shortest time between two rebuilds [s].
    interval: float = 1.0
    #: Smallest rotary speed change that is applied [rev/min], and the shortest time between
    #: two of them [s] (each is a resync).
    rpm_step: float = 5.0
    rpm_interval: float = 30.0
    live: dict[str, float] = field(default_factory=dict)
    #: The values last handed to the twin (None: the parameters' alone).
    applied: dict[str, float] | None = None
    applied_at: float = -math.inf
    rpm_applied_at: float = -math.inf
    #: Rotary speed in use [rev/min] (the case's until one is applied).
    rpm: float | None = None

    def offer(self, values: Mapping[str, float]) -> None:
        """New accepted drilling values (``InputSet.take_operating``)."""
        for k, v in values.items():
            if k in OPERATING_INPUTS:
                self.live[k] = float(v)

    def set_base(self, base: dict[str, float]) -> None:
        """New ``operating.*`` parameters (they stand in for the values not received)."""
        self.base = dict(base)

    def request(self) -> dict[str, Any]:
        """:meth:`Twin.set_operating` keyword arguments for the values in use (the rotary
        speed only once one was applied)."""
        out = dict(self.base)
        live = self.live
        if "weight_on_bit" in live:
            out["weight_on_bit"] = live["weight_on_bit"]
        if "hook_load" in live:  # the measured hook load is the string's top tension
            out.pop("drillstring_top_tension_ratio", None)
            out["drillstring_top_tension"] = live["hook_load"] + out["weight_on_bit"]
        if "tensioner_load" in live:
            out.pop("riser_top_tension_ratio", None)
            out["riser_top_tension"] = live["tensioner_load"]
        if "mud_density" in live:
            out["mud_density"] = live["mud_density"]
        if self.rpm is not None:
            out["rotary_speed"] = self.rpm
        return out

    def due(self, now: float, case_rpm: float) -> dict[str, Any] | None:
        """The request to hand to the twin at time ``now`` [s], or None (no live value, no
        change, or too soon after the last one). ``case_rpm``: the rotary speed of the case
        [rev/min], in use until a live one is applied. A request returned counts as applied.
        """
        if not self.live or now - self.applied_at < self.interval:
            return None
        rpm = self.rpm if self.rpm is not None else case_rpm
        new = self.live.get("rotary_speed")
        rpm_change = (new is not None and abs(new - rpm) >= self.rpm_step
                      and now - self.rpm_applied_at >= self.rpm_interval)
        if rpm_change:
            self.rpm = float(new)  # type: ignore[arg-type]
        want = self.request()
        if want == self.applied:
            return None
        self.applied = dict(want)
        self.applied_at = now
        if rpm_change:
            self.rpm_applied_at = now
        return want


def operating_status(case: Case, ratios: tuple[float, float, float],
                     values: Mapping[str, float], sources: Mapping[str, str]
                     ) -> tuple[int, str, list[tuple[str, str]]]:
    """(level, message, key/values) of the ``operating`` status, the node's and the replay's.

    ``ratios``: the riser and drillstring top tension ratios and the weight on bit [N] the
    twin runs at, judged by
    :func:`~drillriser_ros.engine.plausibility.wellhead_tension_status` (WARN when the
    setting compresses the riser at the wellhead or the hook would push); ``values``: the
    drilling values in use by input name (SI, rotary speed in rev/min); ``sources``: where
    each comes from (``parameter``, ``topic`` or ``stale``).
    """
    level, message, kv = wellhead_tension_status(case, *ratios)
    have = {k for k, _ in kv}  # weight_on_bit_N is there already
    for n in OPERATING_INPUTS:
        for k, v in ((STATUS_KEYS[n], fmt(values[n])), (f"{n}.source", sources[n])):
            if k not in have:
                kv.append((k, v))
    return level, message, kv
