"""Rerun sink: .rrd round trip through Rerun's own reader, non-blocking gRPC, bounded queue."""

from __future__ import annotations

import socket
import subprocess
import sys
import textwrap
import threading
import time
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest

from drillriser_ros.case.checks import with_overrides
from drillriser_ros.case.schema import Case
from drillriser_ros.engine.twin import Twin
from drillriser_ros.io.rerun import blueprint as paths
from drillriser_ros.io.rerun.frame import (
    FrameExtras,
    extras_from_twin,
    nice_ceil,
    utilisation_colors,
)
from drillriser_ros.io.rerun.hooks import write_rrd
from drillriser_ros.io.rerun.spec import RerunSettings, RerunUnavailable, SinkSpec
from drillriser_ros.io.rerun.transport import RerunSink

pytestmark = pytest.mark.io

#: Positions are stored as float32 by Rerun: ~1e-7 relative, i.e. < 1e-4 m on 500 m.
POSITION_ATOL = 1e-4
STEPS = 4


@pytest.fixture(scope="module")
def case() -> Case:
    return with_overrides(Case(), {"water_depth": 500, "mesh.element_length": 25})


@pytest.fixture(scope="module")
def run(case):
    """Snapshots and extras of a few steps of the coarse case."""
    twin = Twin(case)
    frames = []
    for i in range(STEPS):
        twin.step()
        alarms = [(1, "lower flex joint above 80 % of limit")] if i == 1 else []
        frames.append((twin.snapshot(), extras_from_twin(twin, rtf=2.0 + i, alarms=alarms,
                                                          notes=[("ERROR", "bad wave")]
                                                          if i == 2 else [])))
    return frames


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def read_rrd(path: Path) -> tuple[dict[str, list[tuple[int, dict]]], dict[str, dict], int]:
    """Rows per entity from Rerun's RrdReader: ({path: [(sim_time ns, row)]}, static, n_bp)."""
    import pyarrow as pa
    from rerun.chunk import RrdReader

    reader = RrdReader(path)
    temporal: dict[str, list[tuple[int, dict]]] = defaultdict(list)
    static: dict[str, dict] = {}
    for chunk in reader.stream():
        rb = chunk.to_record_batch()
        cols = {n: rb.column(n) for n in rb.schema.names if ":" in n}
        if chunk.is_static:
            static[chunk.entity_path] = {n: c.to_pylist()[0] for n, c in cols.items()}
            continue
        if paths.TIMELINE not in rb.schema.names:
            continue
        times = rb.column(paths.TIMELINE).cast(pa.int64()).to_pylist()
        for i, t in enumerate(times):
            temporal[chunk.entity_path].append((t, {n: c[i].as_py() for n, c in cols.items()}))
    for rows in temporal.values():
        rows.sort(key=lambda r: r[0])
    return temporal, static, len(reader.blueprints())


def test_rrd_round_trip_matches_engine(tmp_path, case, run):
    out = tmp_path / "run.rrd"
    sink = RerunSink(out, case)
    for snap, extras in run:
        assert sink.submit(snap, extras)
    assert sink.close(timeout_s=30.0)
    assert sink.stats.logged == STEPS and sink.stats.dropped_full == 0

    temporal, static, blueprints = read_rrd(out)
    assert blueprints == 1  # the layout travels with the recording
    for p in (paths.RISER, paths.DRILLSTRING, paths.TRUE_RISER, paths.TRUE_DRILLSTRING,
              paths.CONTACT, paths.VESSEL, paths.CURRENT, paths.WAVE,
              paths.profile_path("deflection", "riser"), paths.profile_path("moment", "riser"),
              paths.profile_path("von_mises", "drillstring"),
              f"{paths.FLEX_JOINT}/upper", f"{paths.FLEX_JOINT}/lower",
              f"{paths.UTILISATION}/riser", f"{paths.TENSION}/riser",
              f"{paths.CONTACT_MAX}/drillstring_riser", f"{paths.PERFORMANCE}/rtf"):
        assert len(temporal[f"/{p}"]) == STEPS, p
    for p in (paths.WELL, paths.SEA_SURFACE, paths.MUDLINE, paths.BOP,
              f"{paths.FLEX_JOINT}/max_limit"):
        assert f"/{p}" in static, p

    times = [t for t, _ in temporal[f"/{paths.TRUE_RISER}"]]
    assert times == [round(s.t * 1e9) for s, _ in run]
    ex = sink.frame_logger.E  # fixed by the first frame: <= 10 and keeps the view readable
    d0 = run[0][0].riser.deflection.max()
    assert ex in (10.0, 5.0, 2.0, 1.0) and ex * d0 <= 0.5 * case.water_depth
    bigger = {5.0: 10.0, 2.0: 5.0, 1.0: 2.0}
    assert ex == 10.0 or bigger[ex] * d0 > 0.5 * case.water_depth  # the largest that fits
    for (_, row), (_, seg_row), (snap, _) in zip(temporal[f"/{paths.TRUE_RISER}"],
                                                 temporal[f"/{paths.RISER}"], run,
                                                 strict=True):
        strip = np.array(row["LineStrips3D:strips"][0])
        np.testing.assert_allclose(strip[:, :2], snap.riser.position, atol=POSITION_ATOL)
        np.testing.assert_allclose(strip[:, 2], snap.z, atol=POSITION_ATOL)
        segs = np.array(seg_row["LineStrips3D:strips"])  # [n-1, 2, 3], exaggerated
        assert segs.shape == (snap.z.size - 1, 2, 3)
        np.testing.assert_allclose(segs[:, 0, :2], ex * snap.riser.position[:-1],
                                   atol=ex * POSITION_ATOL)
    rtf = [row["Scalars:scalars"][0] for _, row in temporal[f"/{paths.PERFORMANCE}/rtf"]]
    np.testing.assert_allclose(rtf, [2.0, 3.0, 4.0, 5.0])
    upper = [row["Scalars:scalars"][0] for _, row in temporal[f"/{paths.FLEX_JOINT}/upper"]]
    np.testing.assert_allclose(upper, [np.degrees(s.upper_joint_angle) for s, _ in run],
                               rtol=1e-12)
    alarms = temporal[f"/{paths.ALARMS}"]
    assert [r["TextLog:level"][0] for _, r in alarms] == ["WARN"]
    assert alarms[0][0] == round(run[1][0].t * 1e9)
    assert [r["TextLog:level"][0] for _, r in temporal[f"/{paths.INPUTS}"]] == ["ERROR"]


def test_rrd_verifies_with_rerun_cli(tmp_path, case, run):
    """The independent reader: ``rerun rrd verify`` (the CLI shipped with the wheel)."""
    out = write_rrd([s for s, _ in run], tmp_path / "w.rrd", case=case)
    cli = Path(sys.executable).with_name("rerun")
    proc = subprocess.run([str(cli), "rrd", "verify", str(out)], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    temporal, _, blueprints = read_rrd(out)
    assert blueprints == 1 and len(temporal[f"/{paths.RISER}"]) == STEPS


def test_dead_grpc_url_neither_blocks_nor_crashes(case, run, caplog):
    url = f"rerun+http://127.0.0.1:{free_port()}/proxy"
    sink = RerunSink(url, case, RerunSettings(probe_interval_s=0.2))
    for _ in range(10):
        for snap, extras in run:
            sink.submit(snap, extras)
    assert sink.close(timeout_s=5.0)
    assert not sink.connected and sink.stats.logged == 0
    warnings = [r for r in caplog.records if "no viewer listening" in r.getMessage()]
    assert len(warnings) == 1  # logged once, not per frame


def test_process_with_dead_viewer_exits(tmp_path):
    """The REFERENCE pitfall: a gRPC sink with no viewer must not hang interpreter exit."""
    script = textwrap.dedent(f"""
        import time
        from drillriser_ros.io.rerun.spec import RerunSettings
        from drillriser_ros.io.rerun.transport import RerunSink
        from drillriser_ros.case import Case, with_overrides
        from drillriser_ros.engine.twin import Twin
        case = with_overrides(Case(), {{"water_depth": 500, "mesh.element_length": 25}})
        twin = Twin(case)
        sink = RerunSink("rerun+http://127.0.0.1:{free_port()}/proxy", case)
        for _ in range(20):
            twin.step()
            sink.submit_twin(twin)
        t0 = time.perf_counter()
        ok = sink.close(timeout_s=3.0)
        print("closed", ok, f"{{time.perf_counter() - t0:.3f}} s")
    """)
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=120)  # a guard against a hang, not a performance check
    print(proc.stdout.strip(), f"; process {time.perf_counter() - t0:.2f} s")
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "closed True" in proc.stdout


def test_serve_then_connect(case, run):
    """A served recording (127.0.0.1) accepts a connecting SDK/viewer; both close cleanly."""
    port = free_port()
    server = RerunSink(f"serve:127.0.0.1:{port}", case)
    assert server.connected and server.uri == f"rerun+http://127.0.0.1:{port}/proxy"
    client = RerunSink(server.uri, case, RerunSettings(probe_interval_s=0.1))
    deadline = time.monotonic() + 30.0
    while not client.connected and time.monotonic() < deadline:
        client.submit(*run[0])
        time.sleep(0.05)
    assert client.connected
    for snap, extras in run:
        server.submit(snap, extras)
    assert client.close(timeout_s=10.0)
    assert server.close(timeout_s=10.0)
    assert server.stats.logged >= 1


def test_queue_drops_oldest_instead_of_growing(tmp_path, case, run):
    gate = threading.Event()
    sink = RerunSink(tmp_path / "q.rrd", case,
                     RerunSettings(queue_size=3, latest_only=False, rate_hz=0.0))
    logged: list[float] = []
    real = sink.frame_logger.log_frame

    def slow(snap, extras=None, rtf=None):
        gate.wait(timeout=30.0)
        logged.append(snap.t)
        real(snap, extras, rtf)

    sink.frame_logger.log_frame = slow  # type: ignore[method-assign]
    snap = run[0][0]
    from dataclasses import replace
    for i in range(50):
        sink.submit(replace(snap, t=float(i)))
        assert len(sink._queue) <= 3
    gate.set()
    assert sink.close(timeout_s=30.0)
    st = sink.stats
    assert st.submitted == 50 and st.dropped_full >= 50 - 3 - 1
    assert st.logged + st.dropped_full == 50
    assert logged[-3:] == [47.0, 48.0, 49.0]  # the newest survive


def test_latest_only_skips_stale_frames(tmp_path, case, run):
    gate = threading.Event()
    sink = RerunSink(tmp_path / "s.rrd", case,
                     RerunSettings(queue_size=8, latest_only=True, rate_hz=0.0))
    logged: list[float] = []
    real = sink.frame_logger.log_frame

    def slow(snap, extras=None, rtf=None):
        gate.wait(timeout=30.0)
        logged.append(snap.t)
        real(snap, extras, rtf)

    sink.frame_logger.log_frame = slow  # type: ignore[method-assign]
    from dataclasses import replace
    for i in range(20):
        sink.submit(replace(run[0][0], t=float(i)))
    gate.set()
    assert sink.close(timeout_s=30.0)
    assert logged[-1] == 19.0 and len(logged) < 20
    assert sink.stats.dropped_stale + sink.stats.dropped_full + len(logged) == 20


def test_every_s_decimates_by_model_time(tmp_path, case, run):
    sink = RerunSink(tmp_path / "e.rrd", case, RerunSettings.for_spec(
        SinkSpec("file", path=tmp_path / "e.rrd"), every_s=1.0))
    from dataclasses import replace
    accepted = [sink.submit(replace(run[0][0], t=0.25 * i)) for i in range(9)]
    assert sink.close(timeout_s=30.0)
    assert accepted == [True, False, False, False, True, False, False, False, True]


def test_serve_on_busy_port_fails_clearly(case):
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        with pytest.raises(RerunUnavailable, match="in use"):
            RerunSink(f"serve:127.0.0.1:{busy.getsockname()[1]}", case)


def test_spawn_without_display_fails_clearly(case, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(RerunUnavailable, match="no display"):
        RerunSink("spawn", case)


@pytest.mark.parametrize("text, kind, attrs", [
    ("out/run.rrd", "file", {"path": Path("out/run.rrd")}),
    ("file:x.bin", "file", {"path": Path("x.bin")}),
    ("serve", "serve", {"host": "127.0.0.1", "port": 9876}),
    ("serve:9000", "serve", {"host": "127.0.0.1", "port": 9000}),
    ("serve:0.0.0.0:9001", "serve", {"host": "0.0.0.0", "port": 9001}),
    ("rerun+http://10.0.0.5:9876/proxy", "connect",
     {"url": "rerun+http://10.0.0.5:9876/proxy"}),
    ("spawn", "spawn", {}),
])
def test_sink_spec_parse(text, kind, attrs):
    spec = SinkSpec.parse(text)
    assert spec.kind == kind
    for k, v in attrs.items():
        assert getattr(spec, k) == v


@pytest.mark.parametrize("bad", ["viewer", "serve:x", "serve:1:2:3", "serve:70000"])
def test_sink_spec_rejects(bad):
    with pytest.raises(ValueError):
        SinkSpec.parse(bad)


def test_utilisation_colors_limit_is_red():
    c = utilisation_colors(np.array([0.0, 0.5, 1.0, 1.7, np.nan]))
    assert tuple(c[2]) == tuple(c[3]) == (215, 25, 28)  # limit and beyond: red
    assert tuple(c[0]) == tuple(c[4]) == (49, 130, 189)  # zero (and NaN): blue
    blue = utilisation_colors(np.linspace(0, 1, 50))[:, 2].astype(int)
    assert np.all(np.diff(blue) <= 0)  # cold to warm as utilisation grows


def test_nice_ceil():
    assert [nice_ceil(x) for x in (0.7, 1.0, 1.3, 2.2, 3.0, 7.0, 420.0)] == \
        [1.0, 1.0, 2.0, 2.5, 5.0, 10.0, 500.0]


def test_frame_extras_from_mapping():
    ex = FrameExtras.coerce({"rtf": 1.5, "alarms": [(2, "x")]})
    assert ex.rtf == 1.5 and ex.alarms == ((2, "x"),)
    with pytest.raises(ValueError, match="unknown"):
        FrameExtras.coerce({"rft": 1.0})


def test_node_adapter_frames_and_diagnostics(tmp_path, case, run):
    """The live node's sink protocol, with stand-ins for the node and its messages."""
    from types import SimpleNamespace

    from drillriser_ros.io.rerun.hooks import NodeRerunSink

    twin = Twin(case)
    twin.step()
    node = SimpleNamespace(case=case, twin=twin, snapshot=twin.snapshot(),
                           real_time_factor=lambda: 1.25)

    class JointState:  # matched by type name, as rclpy's message classes are
        pass

    class DiagnosticArray:
        def __init__(self, *statuses):
            self.status = [SimpleNamespace(level=bytes([lv]), name=n, message=m)
                           for lv, n, m in statuses]

    out = tmp_path / "node.rrd"
    adapter = NodeRerunSink(node, out)
    adapter.on_inputs("vessel_offset", object(), 0)
    adapter.on_outputs("riser/joint_states", JointState(), 0)
    adapter.on_outputs("/diagnostics", DiagnosticArray(
        (0, "twin: flex joints", "ok"), (1, "twin: inputs", "wave rejected")), 0)
    adapter.on_outputs("/diagnostics", DiagnosticArray(
        (2, "twin: flex joints", "lower 4.2 deg > 4 deg"), (1, "twin: inputs", "wave rejected")),
        0)
    adapter.close()
    temporal, _, _ = read_rrd(out)
    assert len(temporal[f"/{paths.RISER}"]) == 1
    rtf = temporal[f"/{paths.PERFORMANCE}/rtf"][0][1]["Scalars:scalars"][0]
    assert rtf == 1.25
    alarms = [r["TextLog:text"][0] for _, r in temporal[f"/{paths.ALARMS}"]]
    assert alarms == ["twin: flex joints: lower 4.2 deg > 4 deg"]  # only level changes
    notes = [r["TextLog:level"][0] for _, r in temporal[f"/{paths.INPUTS}"]]
    assert notes == ["WARN"]
