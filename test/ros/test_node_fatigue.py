"""The live node counts fatigue, publishes riser/fatigue, reports `fatigue` and `viv`, and a
restarted node continues from the saved state (real rclpy pub/sub on loopback, /clock)."""

from __future__ import annotations

import time

import pytest

from drillriser_ros.io.fatigue_state import load_state

pytestmark = pytest.mark.ros

WAIT = 20.0


def _node_params(state):
    from rclpy.parameter import Parameter

    return [Parameter("fatigue.state_file", value=str(state)),
            Parameter("case_overrides", value=["fatigue.block_length=2.0",
                                               "fatigue.rate_window=4.0",
                                               "environment.wave.height=4.0",
                                               "environment.wave.ramp_time=2.0"])]


def test_node_counts_fatigue_persists_it_and_continues_after_a_restart(harness_factory,
                                                                        tmp_path):
    from sensor_msgs.msg import PointCloud2

    from drillriser_ros.messages.conversions import cloud_to_arrays
    from drillriser_ros.ros.qos import STATE_QOS

    state = tmp_path / "fatigue.json"
    h = harness_factory(overrides=_node_params(state))
    clouds: list = []
    h.probe.create_subscription(PointCloud2, "riser/fatigue", clouds.append, STATE_QOS)
    assert h.node.fatigue.viv.wait(60.0)  # the background modal analysis finished
    h.advance(7.0, until=lambda: h.node.fatigue.fatigue.blocks >= 3 and bool(clouds))
    mon = h.node.fatigue.fatigue
    assert mon.blocks >= 3 and mon.counter.damage.max() > 0
    assert clouds, "no riser/fatigue received"
    cols = cloud_to_arrays(clouds[-1])
    assert set(cols) == {"z", "pipe", "damage_rate", "damage", "life", "viv_damage_rate"}
    assert cols["damage_rate"].max() > 0  # three 2 s blocks cover the 4 s window
    st = h.status("fatigue")
    assert st is not None and st.name == "drillriser: fatigue"
    assert "not yet established" not in st.message
    assert dict((kv.key, kv.value) for kv in st.values)["state"] == "new"
    viv = h.status("viv")
    assert viv is not None and viv.message  # a light current: screened, OK or WARN
    # an operator's top tension change recomputes the VIV modes for the new tension
    from rclpy.parameter import Parameter

    old_viv = h.node.fatigue.viv
    assert h.node.set_parameters([Parameter("operating.riser_top_tension_ratio",
                                            value=1.6)])[0].successful
    h.advance(1.2, until=lambda: h.node.fatigue.viv is not old_viv)
    assert h.node.fatigue.viv is not old_viv
    assert h.node.fatigue.viv.case.riser.top_tension_ratio == 1.6
    assert h.node.fatigue.viv.wait(60.0)
    counted = mon.counter.duration
    damage = mon.counter.damage.copy()
    h.close()  # destroy_node saves the state (part block included)
    saved = load_state(state)
    assert saved is not None and saved["counter"]["duration_s"] >= counted

    h2 = harness_factory(overrides=_node_params(state))
    mon2 = h2.node.fatigue.fatigue
    assert mon2.state_event == "loaded"
    assert mon2.counter.duration == pytest.approx(saved["counter"]["duration_s"])
    assert (mon2.counter.damage >= damage).all()  # history kept, never zeroed
    deadline = time.monotonic() + WAIT
    h2.advance(3.0, until=lambda: mon2.blocks > saved["blocks"] or time.monotonic() > deadline)
    assert mon2.counter.duration > saved["counter"]["duration_s"]
