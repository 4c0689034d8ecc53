"""The synthetic rig feed drives the twin: every sample it sends is accepted."""

from __future__ import annotations

import dataclasses
import math
import socket
import time
from pathlib import Path

import numpy as np
import pytest
from rclpy.parameter import Parameter

from drillriser_ros.assessments.limits import STALE
from drillriser_ros.ros.feed import FeedNode, FeedScenario

pytestmark = pytest.mark.ros


def test_scenario_is_smooth_and_plausible():
    sc = FeedScenario(water_depth=2000.0)
    offsets = [sc.offset(0.5 * i) for i in range(1200)]
    r = [math.hypot(*o) for o in offsets]
    assert max(r) < 0.2 * 2000.0  # inside the node's default offset bound
    assert max(r) - min(r) > 5.0  # it drifts
    heights = [sc.wave(10.0 * i)[0] for i in range(100)]
    assert 0 < min(heights) < max(heights) < 30
    dirs = [math.degrees(math.atan2(*reversed(sc.current(10.0 * i)))) for i in range(31)]
    assert max(dirs) - min(dirs) > 30.0  # the current turns
    assert sc.offset(12.3) == FeedScenario(water_depth=2000.0).offset(12.3)  # reproducible


def test_feed_inputs_accepted_by_the_node(harness_factory):
    h = harness_factory()
    feed = FeedNode(FeedScenario(water_depth=500.0), context=h.node.context,
                    parameter_overrides=[Parameter("use_sim_time", value=True),
                                         Parameter("water_depth", value=500.0)])
    h.executor.add_node(feed)
    try:
        def fed() -> bool:
            s = h.node.inputs.slots
            return all(s[n].accepted > 0 for n in ("vessel_offset", "wave", "current", "wind"))

        assert h.advance(20.0, until=fed)
        h.advance(4.0)
        assert sum(s.rejected for s in h.node.inputs.slots.values()) == 0
        assert h.level("inputs") != STALE
        target = h.node.twin.offset_target
        assert 0.0 < math.hypot(*target) < 0.2 * 500.0  # the feed's drift reached the model
        assert feed.published > 0
    finally:
        h.executor.remove_node(feed)
        feed.destroy_node()


# ---------------------------------------------------------------- the rig's formats
CASE = Path(__file__).resolve().parents[2] / "config" / "cases" / \
    "deepwater_2000m_operational.yaml"
WELL = (27.195, -90.027)


def _case(**overrides):
    from drillriser_ros.io.case_file import load_case

    return load_case(CASE, {"well.latitude": WELL[0], "well.longitude": WELL[1], **overrides})


def test_default_scenario_is_unchanged_by_the_new_fields():
    """The rig-format fields default to nothing: the built-in feed is what it was."""
    sc = FeedScenario()
    assert sc.drift_velocity == (0.0, 0.0)
    plain = FeedScenario(water_depth=2000.0)
    x, y = plain.offset(37.0)
    # the formula of the built-in feed, written out
    ph = np.random.default_rng(1).uniform(0.0, 2 * math.pi, 8)
    h, period, direction = plain.wave(37.0)
    surge = 0.8 * (h / 3.0) * math.sin(2 * math.pi * 37.0 / period + ph[1])
    w = 2 * math.pi / 240.0
    assert x == pytest.approx(2000.0 * (0.004 + 0.006 * math.cos(w * 37.0 + ph[0]))
                              + surge * math.cos(math.radians(direction)), abs=1e-12)
    assert y == pytest.approx(2000.0 * 0.6 * 0.006 * math.sin(w * 37.0 + ph[0])
                              + surge * math.sin(math.radians(direction)), abs=1e-12)


def test_case_scenario_drifts_steadily_in_the_case_sea():
    case = _case(**{"vessel.offset_x": -20.0, "vessel.offset_y": 30.0})
    sc = FeedScenario.for_case(case, drift_direction=120.0, drift_speed=0.5)
    x0, y0 = sc.offset(0.0)
    x1, y1 = sc.offset(100.0)
    # 50 m along 120 deg; the wander (1 m) and the surge (0.8 m) on top
    assert (x1 - x0, y1 - y0) == pytest.approx((50 * math.cos(math.radians(120)),
                                                50 * math.sin(math.radians(120))), abs=4.0)
    assert math.hypot(x0 + 20.0, y0 - 30.0) < 2.0
    env = case.environment
    for t in (0.0, 50.0, 200.0):
        h, period, direction = sc.wave(t)
        assert h == pytest.approx(env.wave.height, rel=0.11)
        assert period == pytest.approx(env.wave.period, abs=0.31)
        assert math.hypot(*sc.current(t)) == pytest.approx(env.current.surface_speed, rel=0.06)
    assert sc.true_heading(10.0) == pytest.approx(270.0, abs=2.01)


@pytest.mark.parametrize("heading", [0.0, 90.0, 200.0, 300.0])
def test_nmea_epoch_puts_the_riser_top_at_the_scenario_offset(heading):
    """The sentences, read back as the bridge reads them and turned into the riser top's
    offset as the node does (pymap3d, lever arm by the heading), land on the scenario's
    offset within the sentences' resolution (1e-5 arc minutes: 1.9 cm)."""
    from drillriser_ros.io.nmea import Fix, Heading, NmeaReader
    from drillriser_ros.monitors.position import riser_offset
    from drillriser_ros.ros.feed import RigSetting, nmea_epoch

    arm = (35.0, -12.0, -20.0)
    case = _case(**{"vessel.antenna_to_riser.x": arm[0], "vessel.antenna_to_riser.y": arm[1],
                    "vessel.antenna_to_riser.z": arm[2], "vessel.offset_x": 400.0,
                    "vessel.offset_y": -700.0})
    rig = RigSetting.for_case(case)
    assert rig.antenna_to_riser == arm
    sc = dataclasses.replace(FeedScenario.for_case(case, heading=heading), surge_amplitude=0.0,
                             heading=(heading, 0.0))
    utc = 43200.0
    reader = NmeaReader()
    recs = [reader.parse(line, utc) for line in nmea_epoch(sc, rig, 5.0, utc).splitlines()]
    fix = next(r for r in recs if isinstance(r, Fix))
    hdg = next(r for r in recs if isinstance(r, Heading))
    assert hdg.heading_deg == pytest.approx(heading % 360.0, abs=0.006)
    e, n = riser_offset(fix.latitude, fix.longitude, fix.altitude, hdg.yaw, *WELL, arm)
    assert (e, n) == pytest.approx(sc.offset(5.0), abs=0.03)
    assert fix.quality == 2


def test_wits_server_serves_the_case_values_to_every_client():
    from drillriser_ros.engine.tension import drillstring_tension, riser_tension
    from drillriser_ros.io.rig_feed import wits_frame_si
    from drillriser_ros.io.wits import WitsReader
    from drillriser_ros.ros.feed import RigSetting, WitsTcpServer

    case = _case()
    rig = RigSetting.for_case(case)
    assert rig.hook_load == pytest.approx(drillstring_tension(case).top_tension)
    assert rig.tensioner_load == pytest.approx(riser_tension(case).top_tension)
    server = WitsTcpServer("127.0.0.1", 0)
    clients = [socket.create_connection(server.address, timeout=5.0) for _ in range(2)]
    try:
        deadline = time.monotonic() + 5.0
        while server.connects < 2 and time.monotonic() < deadline:
            server.send(wits_frame_si(rig.drilling_values()))
            time.sleep(0.05)
        server.send(wits_frame_si(rig.drilling_values()))
        for c in clients:
            reader = WitsReader()
            got: dict[str, float] = {}
            buf = b""
            while not got:
                buf += c.recv(4096)
                *lines, buf = buf.split(b"\r\n")
                for line in lines:
                    values = reader.parse(line, 0.0)
                    if values:
                        got = values
            # 6 significant digits in the rig's units (kdaN, rpm, kg/m3)
            assert got == pytest.approx(rig.drilling_values(), rel=1e-5)
        clients[0].close()  # a client that leaves is dropped, the others still served
        for _ in range(20):
            server.send(wits_frame_si(rig.drilling_values()))
            time.sleep(0.01)
        assert server.drops >= 1 and len(server.clients) == 1
    finally:
        for c in clients:
            c.close()
        server.close()


@pytest.mark.parametrize("argv, text", [
    (["--nmea-udp", "127.0.0.1:10110"], "--nmea-udp needs --case"),
    (["--wits-serve", "127.0.0.1:4000"], "--wits-serve needs --case"),
    (["--case", str(CASE), "--nmea-udp", "127.0.0.1:10110"], "no well position"),
    (["--case", str(CASE), "--nmea-rate", "20"], "--nmea-rate must be 1-10 Hz"),
    (["--case", str(CASE), "--water-depth", "500"], "the case gives the water depth"),
    (["--case", str(CASE), "--set", f"well.latitude={WELL[0]}", "--set",
      f"well.longitude={WELL[1]}", "--nmea-udp", "127.0.0.1:99999"], "port must be"),
    (["--true-current", "0.9,45"], "--true-current needs --case"),
    (["--case", str(CASE), "--true-current", "0.9"], "expected SPEED,DIR"),
    (["--case", str(CASE), "--true-current", "9,45"], "the speed must be 0-5 m/s"),
    (["--case", str(CASE), "--measured-noise", "-1"], "--measured-noise must be 0-5 deg"),
])
def test_feed_refuses_what_it_cannot_send(argv, text, capsys):
    from drillriser_ros.cli import main

    assert main(["feed", *argv]) == 2
    assert text in capsys.readouterr().err


def test_measured_angles_are_the_static_angles_of_the_hidden_current():
    """``drillriser feed --true-current``: the engine's static angles at the hidden current
    (the estimator's own forward model, so a twin experiment), plus the noise asked for."""
    from drillriser_ros.assessments.current_estimate import StaticAngles
    from drillriser_ros.commands.feed import true_current
    from drillriser_ros.ros.feed import MeasuredAngles

    case = _case(**{"mesh.element_length": 100.0})
    truth = true_current("0.9,45")
    assert truth == pytest.approx((0.9 / math.sqrt(2), 0.9 / math.sqrt(2)), rel=1e-12)
    exact = MeasuredAngles(case, truth)
    ref = StaticAngles(case)
    ref.set_wind((3.0, 1.0))
    want = ref(truth, (12.0, -4.0))
    assert exact((12.0, -4.0), (3.0, 1.0)) == pytest.approx(list(want), abs=1e-12)
    noisy = MeasuredAngles(case, truth, noise_deg=0.05, seed=3)
    d = np.array([np.array(noisy((12.0, -4.0), (3.0, 1.0))) - want for _ in range(200)])
    assert math.degrees(float(d.std())) == pytest.approx(0.05, rel=0.15)
    assert abs(math.degrees(float(d.mean()))) < 0.01
