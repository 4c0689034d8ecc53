"""Live fatigue agrees with the offline analysis: one sea (vessel surge, waves, current) through
``drillriser replay`` (the live monitor, counted block by block with its rate window) and
through :func:`~drillriser_ros.assessments.fatigue_run.fatigue_analysis` over the same counted
interval gives the same damage rates; until the window is covered the ``fatigue`` status gives
no rate and no life.

The coarse 500 m test case (0.1 s steps), without and with its drill pipe, with a 4 m, 9 s
sea, a 1 m surge and a 5 m mean offset: 245 s of model time, 30 s blocks, a 180 s rate window.
Offline the surge is the case's ``vessel.wave_motion_amplitude`` (a ramped sine in phase with
the waves); in the replay it is in the recorded offset samples (10 Hz, one per step), followed
by the vessel follower.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from drillriser_ros.assessments.fatigue_run import fatigue_analysis
from drillriser_ros.case.checks import with_overrides
from drillriser_ros.engine.twin import Twin
from drillriser_ros.io.case_file import load_case
from drillriser_ros.io.mcap import read as mcap_read
from drillriser_ros.io.mcap import schemas as mcap_schemas
from drillriser_ros.replay import ReplaySettings, load_recording, replay

pytestmark = pytest.mark.io

CASE = Path(__file__).resolve().parents[1] / "ros" / "cases" / "coarse_500m.yaml"
SETTINGS = {"environment.wave.height": 4.0, "environment.wave.period": 9.0,
            "environment.wave.ramp_time": 10.0, "fatigue.block_length": 30.0,
            "fatigue.rate_window": 180.0, "vessel.offset_x": 5.0,
            "time.step": 0.1}
SURGE = 1.0  # [m]
WINDOW = 180.0  # [s]
COUNTED_UNTIL = 240.0  # the last full block ends here [s]
RECORDED = 245.0  # [s]: the last clouds come after that block
START_NS = 1_700_000_000_000_000_000


def write_feed(path: Path, case, duration: float) -> None:
    """The case's sea as a rig feed: the twin's own inputs (wave, current, wind) at the start,
    and the vessel offset every step: mean offset + the ramped surge A r(t) sin(omega t) along
    the wave direction, as the offline twin moves the riser top."""
    from mcap_ros2.writer import Writer

    inputs = Twin(case).inputs
    wave = case.environment.wave
    omega = 2 * math.pi / wave.period
    heading = math.radians(wave.direction)
    types = ("geometry_msgs/msg/PointStamped", "geometry_msgs/msg/Vector3Stamped")
    dt = case.time.step
    with open(path, "wb") as f:
        w = Writer(f)
        sch = {t: w.register_msgdef(t, mcap_schemas.definition_text(t)) for t in types}

        def header(t_ns: int) -> dict:
            return {"stamp": {"sec": t_ns // 1_000_000_000, "nanosec": t_ns % 1_000_000_000},
                    "frame_id": "well"}

        def vec(topic: str, x: float, y: float, z: float) -> None:
            w.write_message(topic, sch[types[1]], {"header": header(START_NS),
                                                   "vector": {"x": x, "y": y, "z": z}},
                            log_time=START_NS, publish_time=START_NS)

        vec("/sea_state/wave", inputs.wave_height, inputs.wave_period, inputs.wave_direction)
        vec("/sea_state/current", *inputs.current_velocity, 0.0)
        vec("/sea_state/wind", *inputs.wind_velocity, 0.0)
        for k in range(int(round(duration / dt)) + 1):
            t = k * dt
            ramp = 0.5 * (1 - math.cos(math.pi * min(t, wave.ramp_time) / wave.ramp_time))
            s = SURGE * ramp * math.sin(omega * t)
            t_ns = START_NS + int(round(t * 1e9))
            w.write_message("/vessel/offset", sch[types[0]],
                            {"header": header(t_ns),
                             "point": {"x": case.vessel.offset_x + s * math.cos(heading),
                                       "y": case.vessel.offset_y + s * math.sin(heading),
                                       "z": 0.0}}, log_time=t_ns, publish_time=t_ns)
        w.finish()


#: Largest relative difference of the worst level's rate per hot-spot group, without and with
#: the drill pipe. Without it the replay and the offline analysis differ by what the vessel
#: follower makes of the sampled surge (measured +0.03 % at the riser top, +0.06 % at the
#: wellhead). With the drill pipe in contact with the riser and the housing bores, a
#: difference of that size in the top motion moves the 180 s rates by up to 15 % (measured
#: with multi-rate steps: riser +6.4 %, wellhead -10.3 %, drill pipe at the diverter housing
#: +3.8 %; with the whole structure's substeps -9.5 %, -0.2 %, -0.2 %): the contact makes
#: them sensitive, not the counting. Rounding alone moves them that much: the interface
#: node's history rows summed in another order (dense blocks instead of the sparse rows)
#: gave a live riser rate of 2.15 per year instead of 2.37 against 2.53 offline, and on
#: another machine with the same pinned packages the drill pipe's worst rate
#: read 0.0177 live against 0.0219 offline (-19 %). Over the equally valid runs measured
#: (whole structure and multi-rate, 2 and 0.5 mm, both summation orders, live and offline)
#: the drill pipe's worst rate spread from 0.0170 to 0.0219 per year and the riser's from
#: 2.15 to 2.64: hence 25 %. The offline rates themselves spread as much with the
#: error tolerance: the riser's 2.49 / 2.16 / 2.40 per year at 2 / 0.5 / 0.25 mm (whole
#: structure), 15 % apart; the multi-rate steps at 0.5 mm give the whole structure's 0.5 mm
#: rates to 0.02 %.
TOLERANCE = {False: {"riser": 0.01, "wellhead": 0.01},
             True: {"riser": 0.25, "wellhead": 0.25, "drillstring": 0.25}}


@pytest.fixture(scope="module", params=[False, True], ids=["no_drill_pipe", "drill_pipe"])
def runs(request, tmp_path_factory):
    d = tmp_path_factory.mktemp("live_offline")
    case = load_case(CASE, {**SETTINGS, "drillstring.enabled": request.param})
    feed = d / "feed.mcap"
    write_feed(feed, case, RECORDED)
    out = d / "replay.mcap"
    replay(load_recording(feed), case, out, ReplaySettings(markers=False))
    # counted from the first step, as the replay counts: the same blocks, the same window
    offline = fatigue_analysis(with_overrides(case, {"vessel.wave_motion_amplitude": SURGE}),
                               COUNTED_UNTIL, 0.0)
    return case, out, offline, TOLERANCE[request.param]


def _messages(path: Path, topic: str) -> list:
    return list(mcap_read.scan(path, topics=[topic]).messages)


def test_replay_damage_rates_agree_with_the_offline_analysis(runs) -> None:
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import PointCloud2

    from drillriser_ros.messages.conversions import cloud_to_arrays

    case, out, offline, tolerance = runs
    last = cloud_to_arrays(deserialize_message(_messages(out, "/riser/fatigue")[-1].data,
                                               PointCloud2))
    assert offline.window_s == pytest.approx(WINDOW)
    lv = offline.window_levels
    codes = {"riser": 0.0, "wellhead": 1.0, "drillstring": 2.0}
    for pipe, rel in tolerance.items():
        code = codes[pipe]
        live = last["damage_rate"][last["pipe"] == code]
        ref = lv.damage_per_year[lv.pipe == pipe]
        assert np.all(np.isfinite(live)) and ref.max() > 0
        # the same counting over the same blocks: what differs is the path of the surge
        # (recorded samples through the vessel follower against the case's analytic surge)
        assert live.max() == pytest.approx(ref.max(), rel=rel), pipe


def test_status_gives_no_life_until_the_window_is_covered(runs) -> None:
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from rclpy.serialization import deserialize_message

    case, out, _, _ = runs
    seen = []
    for m in _messages(out, "/diagnostics"):
        t = (m.log_time - START_NS) / 1e9
        for st in deserialize_message(m.data, DiagnosticArray).status:
            if st.name == "drillriser: fatigue":
                values = {kv.key: kv.value for kv in st.values}
                seen.append((t, bytes(st.level), st.message, values))
    early = [s for s in seen if s[0] < WINDOW - 1e-6]
    late = [s for s in seen if s[0] > WINDOW + 1e-6]
    assert early and late
    for _, level, message, values in early:
        assert level == DiagnosticStatus.OK
        assert message.startswith("damage rate not yet established: ")
        assert message.endswith(f"of the {WINDOW:g} s window counted")
        assert "value" not in values and "life" not in message
    _, level, message, values = late[-1]
    assert "value" in values and float(values["rate_window_s"]) == pytest.approx(WINDOW)
    assert "life" in message
    # the clouds before the window is covered give no rate and no life
    from sensor_msgs.msg import PointCloud2

    from drillriser_ros.messages.conversions import cloud_to_arrays

    for m in _messages(out, "/riser/fatigue"):
        if (m.log_time - START_NS) / 1e9 < WINDOW - 1e-6:
            cols = cloud_to_arrays(deserialize_message(m.data, PointCloud2))
            assert np.all(np.isnan(cols["damage_rate"])) and np.all(np.isnan(cols["life"]))
