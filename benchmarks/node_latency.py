"""Live-twin latency: joint-state delivery delay and gaps, calm and across an offset step.

The ``drillriser`` node (paper 2000 m case, drillstring in, wall clock) runs in this process;
a second process runs a live-like rig feed (``drillriser feed``'s synthetic vessel drift and
sea state, 10 Hz offsets, 1 Hz sea state) and a probe subscriber, as a rig display would be.
After ``--calm`` seconds the feed's offset steps by ``--step`` metres (0 -> 150 m by
default; ``--step-speed V`` moves it there at V m/s instead of in one sample).

Printed per window (calm, after the step):

* delivery delay = probe receipt - the node's ``publish()`` call for the same message (both
  on this machine's wall clock), p50 / p99 / max;
* the largest gap between consecutive received messages, in ms and in publish periods;
* the model lag = receipt - header stamp (the stamp is the model time of the state).

Then the engine's figures (steps, real-time factor, step latency, resyncs), the engine
thread's wall and thread-CPU time per step, of ``Twin.step`` and of the rest of its pass
(snapshot, windows, observers, hand-over), and the machine load. Loopback only,
ROS_DOMAIN_ID from the environment.

    python benchmarks/node_latency.py [--duration 60] [--calm 20] [--step 150] [--case FILE]
                                      [--no-watch-circle] [--measured] [--cpu-latency US]

``--measured`` adds the rig's flex-joint inclinometers: the feed publishes
``riser/measured/joint_states`` at 1 Hz (the static angles of a hidden current, 0.9 m/s
towards 45 deg), so the node's current estimator fits in its background worker during the
run (the number of fits and the last estimate are printed).

``--cpu-latency US`` runs the node with ``solver.cpu_latency_us`` = US: the engine's step
after its sleep between steps is what a deep idle state slows (docs/ros_interface.md,
"CPU idle states"); run it once with and once without to see what the machine's idle
policy costs the live engine.

Figures only: nothing here asserts on time.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


# ---------------------------------------------------------------------- the probe process
def probe_main(args: argparse.Namespace) -> int:
    """Feed + probe: publish the rig feed, record every joint state's receipt."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import JointState, PointCloud2
    from visualization_msgs.msg import MarkerArray

    from drillriser_ros.ros.feed import FeedNode, MeasuredAngles
    from drillriser_ros.ros.node import STATE_QOS

    context = Context()
    rclpy.init(context=context, domain_id=int(os.environ.get("ROS_DOMAIN_ID", "42")))
    measured = None
    if args.measured:
        from drillriser_ros.io.case_file import load_case

        r = np.radians(45.0)
        measured = MeasuredAngles(load_case(args.case or None), (0.9 * np.cos(r),
                                                                 0.9 * np.sin(r)))
    feed = FeedNode(context=context, measured=measured)
    base_offset = feed.scenario.offset
    step: dict[str, float | None] = {"t0": None}

    def offset(t: float) -> tuple[float, float]:
        x, y = base_offset(t)
        t_step = step["t0"]
        if t_step is None:
            return x, y
        elapsed = time.time() - t_step
        if elapsed < 0:
            return x, y
        dx = args.step if args.step_speed <= 0 else min(args.step, args.step_speed * elapsed)
        return x + dx, y

    feed.scenario = _OffsetOverride(feed.scenario, offset)
    probe = rclpy.create_node("drillriser_latency_probe", context=context)
    received: list[tuple[int, int]] = []

    def on_joints(msg: JointState) -> None:
        received.append((time.time_ns(), msg.header.stamp.sec * 1_000_000_000
                         + msg.header.stamp.nanosec))

    sub = probe.create_subscription(JointState, "riser/joint_states", on_joints, STATE_QOS)
    # like a rig display: every state topic is read, so the node builds every message
    others = {"riser/profile": PointCloud2, "drillstring/profile": PointCloud2,
              "riser/markers": MarkerArray}
    counts = dict.fromkeys(others, 0)
    for topic, kind in others.items():
        probe.create_subscription(kind, topic, lambda m, t=topic: counts.__setitem__(
            t, counts[t] + 1), STATE_QOS)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(feed)
    executor.add_node(probe)
    deadline = time.monotonic() + 60.0
    while sub.get_publisher_count() == 0 and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    t_start = time.time()
    step["t0"] = t_start + args.calm
    end = time.monotonic() + args.duration
    try:
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
    finally:
        Path(args.out).write_text(json.dumps({"start": t_start, "step": step["t0"],
                                              "received": received, "others": counts}))
        executor.shutdown()
        feed.destroy_node()
        probe.destroy_node()
        rclpy.shutdown(context=context)
    return 0


class _OffsetOverride:
    """A feed scenario whose offset is replaced (everything else delegated)."""

    def __init__(self, scenario: object, offset: object) -> None:
        self._scenario = scenario
        self.offset = offset

    def __getattr__(self, name: str) -> object:
        return getattr(self._scenario, name)


# ---------------------------------------------------------------------- the node process
#: (wall [s], thread CPU [s]) of each ``Twin.step`` and of each whole step of the engine
#: runner (``EngineRunner._step_once``: the step, its snapshot and what follows it).
STEP_TIMES: list[tuple[float, float]] = []
PASS_TIMES: list[tuple[float, float]] = []


def _timed_twin(burn_s: float):
    """A twin factory whose steps are timed (wall and thread CPU, into :data:`STEP_TIMES`)
    and, with ``burn_s`` > 0, spend that many extra wall seconds holding the GIL first."""
    from drillriser_ros.engine.twin import Twin

    class TimedTwin(Twin):
        def step(self, dt=None):
            w, c = time.perf_counter(), time.thread_time()
            if burn_s > 0:  # counted with the step: it stands for a slower engine
                end = time.perf_counter() + burn_s
                x = 0
                while time.perf_counter() < end:
                    x += 1
            info = super().step(dt)
            STEP_TIMES.append((time.perf_counter() - w, time.thread_time() - c))
            return info

    return TimedTwin


def _time_passes(runner) -> None:
    """Time each whole step of ``runner`` (wall and thread CPU, into :data:`PASS_TIMES`)."""
    step_once = runner._step_once

    def timed(now: float) -> None:
        w, c = time.perf_counter(), time.thread_time()
        step_once(now)
        PASS_TIMES.append((time.perf_counter() - w, time.thread_time() - c))

    runner._step_once = timed


def _per_step(skip: int = 50) -> str:
    """Mean wall and thread CPU per step of the step itself and of the rest of the engine's
    pass, leaving out the first ``skip`` steps (start-up)."""
    n = min(len(STEP_TIMES), len(PASS_TIMES))
    if n <= skip:
        return "too few steps"
    step = np.asarray(STEP_TIMES[skip:n]) * 1e3
    whole = np.asarray(PASS_TIMES[skip:n]) * 1e3
    rest = whole - step
    return (f"Twin.step {step[:, 1].mean():.3f} ms CPU / {step[:, 0].mean():.3f} ms wall, the "
            f"rest {rest[:, 1].mean():.3f} / {rest[:, 0].mean():.3f} ms (steps {skip + 1}-{n})")


def _match(published: list[tuple[int, int]], received: list[tuple[int, int]]
           ) -> list[tuple[int, float]]:
    """(receipt [ns], delivery delay [s]): each receipt matched in order to the publish of
    the same stamp (stamps repeat while the engine is slow; order keeps them apart)."""
    delays = []
    j = 0
    for recv_ns, stamp in received:
        k = j
        while k < len(published) and (published[k][1] != stamp or published[k][0] > recv_ns):
            k += 1
        if k == len(published):
            continue
        delays.append((recv_ns, (recv_ns - published[k][0]) * 1e-9))
        j = k + 1
    return delays


def _pct(v: np.ndarray, unit: float = 1e3, label: str = "ms") -> str:
    if v.size == 0:
        return "n/a"
    p = np.percentile(v, [50, 99]) * unit
    return f"p50 {p[0]:.2f} / p99 {p[1]:.2f} / max {v.max() * unit:.2f} {label} (n = {v.size})"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=60.0, help="measured wall seconds")
    parser.add_argument("--calm", type=float, default=20.0,
                        help="seconds of calm input before the offset step")
    parser.add_argument("--step", type=float, default=150.0, help="offset step [m]")
    parser.add_argument("--step-speed", type=float, default=0.0,
                        help="move the offset at this speed [m/s] instead of one jump")
    parser.add_argument("--case", default="", help="case file (default: paper 2000 m)")
    parser.add_argument("--warmup", type=float, default=3.0,
                        help="seconds after the start left out of the calm window (node "
                             "start, first-sample resync)")
    parser.add_argument("--engine-burn", type=float, default=0.0, metavar="S",
                        help="make every engine step S wall seconds slower with pure-Python "
                             "work that holds the GIL (a slow engine, worst case for the "
                             "executor)")
    parser.add_argument("--probe", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--out", default="", help=argparse.SUPPRESS)
    parser.add_argument("--no-watch-circle", action="store_true",
                        help="run with operability.enabled false (no background circles)")
    parser.add_argument("--cpu-latency", type=int, default=-1, metavar="US",
                        help="the node's solver.cpu_latency_us: hold a CPU wake-up latency "
                             "request of US microseconds while it runs (-1, the default: "
                             "leave the machine's idle states alone; needs write access to "
                             "/dev/cpu_dma_latency)")
    parser.add_argument("--measured", action="store_true",
                        help="the feed publishes measured flex-joint angles: the current "
                             "estimator fits in the background")
    args = parser.parse_args(argv)
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    if args.probe:
        return probe_main(args)

    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from drillriser_ros.ros.node import TwinNode

    load0 = os.getloadavg()
    context = Context()
    rclpy.init(context=context, domain_id=int(os.environ.get("ROS_DOMAIN_ID", "42")))
    node = TwinNode(context=context, twin_factory=_timed_twin(args.engine_burn),
                    parameter_overrides=[Parameter("case_file", value=args.case),
                                         Parameter("operability.enabled",
                                                   value=not args.no_watch_circle),
                                         Parameter("solver.cpu_latency_us",
                                                   value=args.cpu_latency)])
    _time_passes(node.engine)
    rate = float(node.get_parameter("publish_rate").value)
    published: list[tuple[int, int]] = []
    pub = node._pub_joint
    real_publish = pub.publish

    def publish(msg: object) -> None:
        t = time.time_ns()
        real_publish(msg)
        published.append((t, msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec))

    pub.publish = publish
    print(f"node_latency: case '{node.case.name}', {node.twin.structure.nodes} node levels, "
          f"step {node.dt:g} s, publish rate {rate:g} Hz; {args.duration:g} s wall, offset "
          f"step {args.step:g} m at {args.calm:g} s"
          + (f" at {args.step_speed:g} m/s" if args.step_speed > 0 else " (one sample)")
          + (f", engine burn {args.engine_burn:g} s per step" if args.engine_burn > 0 else "")
          + f"; load average {load0[0]:.2f} on {os.cpu_count()} cores; CPU latency "
          f"request {node.cpu_latency.describe()}", flush=True)
    tmp = tempfile.TemporaryDirectory(prefix="drillriser_latency_")
    out = Path(tmp.name) / "probe.json"
    child = subprocess.Popen([sys.executable, __file__, "--probe", "--out", str(out),
                              "--duration", str(args.duration), "--calm", str(args.calm),
                              "--step", str(args.step), "--step-speed", str(args.step_speed),
                              "--case", args.case, *(["--measured"] if args.measured else [])],
                             env=dict(os.environ))
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    last_print = time.monotonic()
    try:
        while child.poll() is None:
            executor.spin_once(timeout_sec=0.05)
            if time.monotonic() - last_print > 10.0:
                last_print = time.monotonic()
                lag = node.engine.lag(node.now())
                print(f"  ... model t {node.engine.latest.snapshot.t:.1f} s, lag {lag:.2f} s, "
                      f"{len(published)} joint states published", flush=True)
        s = node.summary()
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=context)
    load1 = os.getloadavg()
    data = json.loads(out.read_text())
    tmp.cleanup()
    received = [tuple(r) for r in data["received"]]
    period = 1.0 / rate
    step_ns = int(data["step"] * 1e9)
    warm_ns = int((data["start"] + args.warmup) * 1e9)
    matched = _match(published, received)
    print(f"  publish() calls {len(published)}, received {len(received)}, matched "
          f"{len(matched)}; also received {data['others']}")
    for label, sel in (("calm", lambda t: warm_ns <= t < step_ns),
                       ("after the step", lambda t: t >= step_ns)):
        rec = [r for r in received if sel(r[0])]
        delays = np.asarray([d for t, d in matched if sel(t)])
        t = np.asarray([r[0] for r in rec], float) * 1e-9
        gaps = np.diff(t) if t.size > 1 else np.zeros(0)
        lag = np.asarray([(r[0] - r[1]) * 1e-9 for r in rec])
        gap = gaps.max() if gaps.size else float("nan")
        at = (t[int(np.argmax(gaps))] - data["start"]) if gaps.size else float("nan")
        print(f"  [{label}] joint_states delivery delay {_pct(delays)}")
        span = t[-1] - t[0] if t.size else 0.0
        print(f"  [{label}] max gap between messages {gap * 1e3:.1f} ms = {gap / period:.2f} "
              f"publish periods, after t = {at:.1f} s ({len(rec)} messages in {span:.1f} s; "
              f"gaps > 1.5 periods: {int(np.sum(gaps > 1.5 * period))})")
        print(f"  [{label}] model lag (receipt - stamp) {_pct(lag, 1.0, 's')}")
        last = received[-1][0] if received else 0  # the probe stops before the node
        tp = np.asarray([p[0] for p in published if sel(p[0]) and p[0] <= last], float) * 1e-9
        if tp.size > 1:
            k = int(np.argmax(np.diff(tp)))
            print(f"  [{label}] node side: largest interval between publish() calls "
                  f"{np.diff(tp).max() * 1e3:.1f} ms, after t = {tp[k] - data['start']:.1f} s")
    print(f"  engine: model time {s['model_time_s']:.1f} s in {s['steps']} steps, real-time "
          f"factor {s['real_time_factor']:.3f}, compute speed {s['compute_speed']:.1f} x, step "
          f"p50 {s['step_latency_p50_ms']:.1f} / p99 {s['step_latency_p99_ms']:.1f} ms, "
          f"publish tick p99 {s['publish_latency_p99_ms']:.2f} ms")
    print(f"  engine thread per step: {_per_step()}")
    wc = getattr(node, "watch_circle", None)
    circles = wc.manager.circles if wc is not None else 0
    print(f"  watch circles computed in the background during the run: {circles}")
    est = node.assimilation.estimator
    e = est.estimate
    print(f"  current fits in the background during the run: {est.fits}"
          + (f", last {e.speed:.3f} m/s towards {e.direction_deg:.1f} deg (fit RMS "
             f"{e.fit_rms_deg:.3g} deg{', poor fit' if e.poor_fit else ''})" if e else ""))
    print(f"  engine: resyncs {s['resyncs']}, jumps {s['jumps']}, failures {s['failures']}, "
          f"dropped model time {s['dropped_model_time_s']:.1f} s, final lag {s['lag_s']:.2f} s")
    print(f"  machine load average {load0[0]:.2f} -> {load1[0]:.2f} (1 min) on "
          f"{os.cpu_count()} cores")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
