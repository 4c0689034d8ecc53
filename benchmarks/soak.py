"""Soak: the live node on simulated time for many model hours (memory, gaps, files, exit).

``drillriser node`` runs as a child process under ``use_sim_time`` with MCAP recording
(``--mcap``, one file per model hour by ``--mcap-max-duration``, log time = node clock), the
fatigue state file (``fatigue.state_file``) and the live watch circle (its worker process).
This process publishes ``/clock`` in ``--increment`` steps at ``--speed`` times real time,
runs the rig feed of ``drillriser feed --case`` (:class:`~drillriser_ros.ros.feed.FeedNode`
with the case's sea state, on simulated time: its timers follow the same ``/clock``) and
listens to ``riser/joint_states`` with a probe of its own.

Printed per model hour (as it completes):

* wall time of the hour and the achieved speed-up (model seconds per wall second);
* RSS of the node's process tree (the node and every descendant, from ``/proc``) [MB] at the
  end of the hour and the largest sampled in it (every 10 s of wall time), the node alone,
  its workers, and the growth since the end of hour 1;
* the largest gap between consecutive ``riser/joint_states`` header stamps (the model time
  of the states) in model seconds and in publish periods, the largest gap between their
  receipts on the published clock, the messages received and any non-finite value;
* the MCAP files so far, the size of the newest, and the fatigue state file's size.

At the end the node is stopped with SIGINT and the script checks that every rotated file reads
whole (the project's linear reader, the ``mcap`` library's indexed reader and, when installed,
``rosbags``, each reading every message), that no process of the node's tree is left, and
that the node reported no leaked semaphores (``resource_tracker``) and left none of the named
semaphores its tree mapped in ``/dev/shm``; one verdict line per target.

Targets: RSS growth after hour 1 < 2 %, largest stamp gap <= 1.5 publish periods, every file
complete, no leaked semaphores, no process left.

The timed hours start after ``--warmup`` (30 s) of model time run at real time: the node's
first steps after its start run slower (first calls of the compiled passes, the watch
circle's first solves), and at the target speed they would make it skip ahead once (a
10-12 s gap in hour 1 at 20x); the warm-up's largest gap is printed on its own.

Defaults, and why (measured on the 2-core machine with other work running, load 3-15):

* case ``test/ros/cases/coarse_500m.yaml`` (21 node levels, step 0.2 s): the demo's
  ``config/cases/deepwater_2000m_operational.yaml`` (201 levels, step 0.1 s) steps at a
  compute speed of 9-15x here (step p50 4-7 ms), below 20x, so under ``/clock`` at 20x it
  falls behind, skips ahead and resynchronises every few seconds; ``--case`` picks it;
* ``publish_rate`` 0.5 Hz, the feed's ``vessel/offset`` at 1 Hz and ``/clock`` in 0.5 s
  steps: every ``/clock`` message, timer tick and input is a callback of the node's one
  executor thread, and at 20x with the 10 Hz publish rate and 0.1 s steps (200 clock
  messages, 200 publish ticks and 200 offsets per wall second) the node published about one
  tick in ten. At 20x a 2 s publish period is 100 ms of wall time, the period of the node's
  default 10 Hz in real time: a gap counted in these periods means what it means on a rig.
  With a 1 s period (50 ms of wall time) the stamps jitter by the 0.5 s clock step plus a
  0.2 s engine step, and gaps of 1.6 periods come from that granularity alone.

DDS stays on loopback (``config/dds/loopback_only.xml``, ``ROS_AUTOMATIC_DISCOVERY_RANGE=
LOCALHOST``), ``ROS_DOMAIN_ID`` from the environment (default 77); the node gets a numba
kernel cache of its own (``--cache``). Outputs go to ``--out`` (``/tmp/soak``).

    python benchmarks/soak.py [--hours 24] [--speed 20] [--case FILE] [--out /tmp/soak]

Figures only: nothing here asserts on time.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
VENV = ROOT / ".venv"
DEFAULT_CASE = ROOT / "test" / "ros" / "cases" / "coarse_500m.yaml"
PROFILE = ROOT / "config" / "dds" / "loopback_only.xml"
PARAMS = ROOT / "config" / "drillriser.yaml"
#: Domain used when ROS_DOMAIN_ID is not set.
DEFAULT_DOMAIN = "77"
#: Model time of the first /clock message [s].
START_S = 1000.0
#: Longest wait for the node to start, discover and publish [s of wall time].
START_TIMEOUT_S = 300.0
#: Longest wait for a child to exit after SIGINT [s of wall time].
STOP_TIMEOUT_S = 120.0
#: Targets.
RSS_GROWTH_TARGET = 0.02
GAP_TARGET_PERIODS = 1.5
#: Text of multiprocessing's leaked-semaphore warnings.
LEAK_MARKERS = ("resource_tracker", "leaked semaphore")
MB = 1e6
#: Wall seconds between samples of the tree's RSS (the hourly maximum).
RSS_SAMPLE_S = 10.0


# ---------------------------------------------------------------------- environment
def child_environment() -> dict[str, str]:
    """This process's environment with DDS kept on loopback, for every process started."""
    env = dict(os.environ)
    env.pop("ROS_STATIC_PEERS", None)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(PROFILE)
    env["FASTDDS_DEFAULT_PROFILES_FILE"] = str(PROFILE)
    env["ROS_DOMAIN_ID"] = os.environ.get("ROS_DOMAIN_ID", DEFAULT_DOMAIN)
    env["AMENT_PREFIX_PATH"] = str(VENV)
    env["PYTHONUNBUFFERED"] = "1"
    return env


def _in_venv() -> None:
    """Run again under the project's virtual environment when rclpy is not importable."""
    try:
        import rclpy  # noqa: F401
    except ImportError:
        python = VENV / "bin" / "python"
        if Path(sys.executable).resolve() == python.resolve() or not python.exists():
            raise
        os.execv(str(python), [str(python), str(Path(__file__).resolve()), *sys.argv[1:]])


# ---------------------------------------------------------------------- process tree
def _stat(pid: int) -> tuple[int, int] | None:
    """(parent pid, start time [clock ticks]) of ``pid``, None if it is gone."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = text.rsplit(")", 1)[1].split()
    return int(fields[1]), int(fields[19])


def descendants(root: int) -> list[int]:
    """``root`` and every process below it."""
    parent: dict[int, int] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            st = _stat(int(entry.name))
            if st is not None:
                parent[int(entry.name)] = st[0]
    out, todo = [], [root]
    while todo:
        pid = todo.pop()
        if pid in parent or pid == root:
            out.append(pid)
            todo.extend(p for p, pp in parent.items() if pp == pid)
    return out


def rss_bytes(pid: int) -> int:
    """VmRSS of ``pid`` [bytes] (0 if it is gone)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 0


def semaphores(pid: int) -> set[str]:
    """Names of the POSIX named semaphores (``/dev/shm/sem.*``) ``pid`` maps."""
    try:
        text = Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return set()
    return {line.split("/dev/shm/", 1)[1].split()[0] for line in text.splitlines()
            if "/dev/shm/sem." in line}


def _note(pids: list[int], seen: dict[int, tuple[int, str]], sems: set[str]) -> None:
    """Remember every process of the tree (start time, command) and its semaphores."""
    for pid in pids:
        st = _stat(pid)
        if st is not None and pid not in seen:
            seen[pid] = (st[1], _cmdline(pid))
        sems.update(semaphores(pid))


def _cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()[:120]
    except OSError:
        return "?"


# ---------------------------------------------------------------------- the probe
@dataclass
class HourStats:
    """What the probe saw of ``riser/joint_states`` in one model hour."""

    received: int = 0
    nonfinite: int = 0
    max_stamp_gap_ns: int = 0
    max_stamp_gap_at_ns: int = 0
    max_recv_gap_ns: int = 0
    repeated: int = 0
    #: Gaps above the target (1.5 publish periods).
    late: int = 0
    backwards: int = 0


@dataclass
class Probe:
    """Joint-state statistics per model hour (bounded memory: running figures only)."""

    clock_ns: int = 0
    late_ns: int = 150_000_000
    last_stamp_ns: int | None = None
    last_recv_ns: int | None = None
    hour: HourStats = field(default_factory=HourStats)

    def on_joints(self, msg: Any) -> None:
        h = self.hour
        h.received += 1
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        if not all(math.isfinite(v) for v in (*msg.position, *msg.velocity, *msg.effort)):
            h.nonfinite += 1
        if self.last_stamp_ns is not None:
            gap = stamp - self.last_stamp_ns
            if gap == 0:
                h.repeated += 1
            elif gap < 0:
                h.backwards += 1
            if gap > self.late_ns:
                h.late += 1
            if gap > h.max_stamp_gap_ns:
                h.max_stamp_gap_ns = gap
                h.max_stamp_gap_at_ns = self.last_stamp_ns
        if self.last_recv_ns is not None:
            h.max_recv_gap_ns = max(h.max_recv_gap_ns, self.clock_ns - self.last_recv_ns)
        self.last_stamp_ns = stamp
        self.last_recv_ns = self.clock_ns

    def take_hour(self) -> HourStats:
        h, self.hour = self.hour, HourStats()
        return h


# ---------------------------------------------------------------------- file checks
def check_mcap(path: Path) -> tuple[bool, str, int]:
    """Read every message of one MCAP file with the project's linear reader and with the
    ``mcap`` library's indexed reader; (complete, text, messages)."""
    from mcap.reader import make_reader

    from drillriser_ros.io.mcap.read import scan

    s = scan(path, keep_messages=False)
    linear = s.messages_read
    problems = []
    if not s.complete:
        problems.append(f"linear reader: incomplete ({s.loss_report()})")
    indexed = 0
    try:
        with path.open("rb") as f:
            reader = make_reader(f)
            summary = reader.get_summary()
            if summary is None:
                problems.append("no summary")
            for _schema, _channel, message in reader.iter_messages():
                indexed += len(message.data) >= 0
            stats = None if summary is None else summary.statistics
            if stats is not None and stats.message_count != indexed:
                problems.append(f"statistics say {stats.message_count} messages, "
                                f"{indexed} read")
    except Exception as exc:  # noqa: BLE001 - any reader failure is a finding
        problems.append(f"mcap reader: {type(exc).__name__}: {exc}")
    if indexed != linear:
        problems.append(f"linear {linear} vs indexed {indexed} messages")
    text = f"{linear} messages" + ("" if not problems else "; " + "; ".join(problems))
    return not problems, text, linear


def check_rosbags(path: Path) -> tuple[bool | None, str]:
    """Read and deserialise every message with ``rosbags`` (None: not installed)."""
    try:
        from rosbags.highlevel import AnyReader
    except ImportError:
        return None, "rosbags is not installed in the environment: not checked"
    n = 0
    try:
        with AnyReader([path]) as reader:
            for conn, _t, raw in reader.messages():
                reader.deserialize(raw, conn.msgtype)
                n += 1
    except Exception as exc:  # noqa: BLE001 - any reader failure is a finding
        return False, f"rosbags: {type(exc).__name__}: {exc} after {n} messages"
    return True, f"rosbags read and deserialised {n} messages"


def mcap_files(out: Path) -> list[Path]:
    return sorted(out.glob("soak_*.mcap"))


# ---------------------------------------------------------------------- main
def _start(cmd: list[str], out: Path, name: str, env: dict[str, str]) -> subprocess.Popen:
    stdout = (out / f"{name}.stdout").open("w")
    stderr = (out / f"{name}.stderr").open("w")
    return subprocess.Popen(cmd, stdout=stdout, stderr=stderr, env=env, cwd=str(ROOT),
                            start_new_session=True)


def _stop(proc: subprocess.Popen, timeout: float) -> int | None:
    """SIGINT to ``proc`` (by its pid), then wait; SIGKILL only if it does not exit."""
    if proc.poll() is not None:
        return proc.returncode
    os.kill(proc.pid, signal.SIGINT)
    try:
        return proc.wait(timeout)
    except subprocess.TimeoutExpired:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10)
        return None


def _files_text(out: Path) -> str:
    files = mcap_files(out)
    if not files:
        return "0 files"
    total = sum(f.stat().st_size for f in files)
    return (f"{len(files)} files {total / MB:.1f} MB (newest {files[-1].name} "
            f"{files[-1].stat().st_size / MB:.1f} MB)")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hours", type=float, default=24.0, help="model hours to run")
    parser.add_argument("--speed", type=float, default=20.0,
                        help="target model seconds per wall second")
    parser.add_argument("--case", default=str(DEFAULT_CASE), help="case file")
    parser.add_argument("--out", default="/tmp/soak", help="output directory")
    parser.add_argument("--time-step", type=float, default=0.0,
                        help="the node's time_step parameter [s] (0: the case's)")
    parser.add_argument("--publish-rate", type=float, default=0.5,
                        help="the node's publish_rate parameter [Hz] (0: the params file's)")
    parser.add_argument("--mcap-profile", default="compact", choices=("inputs", "compact", "full"),
                        help="what the node records of its state outputs")
    parser.add_argument("--cache", default="/tmp/soak/cache",
                        help="XDG_CACHE_HOME of the node (its numba kernel cache)")
    parser.add_argument("--feed-rate", type=float, default=1.0,
                        help="vessel/offset rate of the feed [Hz of model time]")
    parser.add_argument("--increment", type=float, default=0.5,
                        help="model seconds per /clock message")
    parser.add_argument("--warmup", type=float, default=30.0,
                        help="model seconds run at real time before the timed hours (not "
                             "counted)")
    parser.add_argument("--file-hours", type=float, default=1.0,
                        help="model hours per MCAP file (--mcap-max-duration)")
    args = parser.parse_args(argv)

    def _interrupt(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt(signal.Signals(signum).name)

    # Ctrl-C and SIGTERM stop the run and then the node (a shell's background job starts
    # with SIGINT ignored)
    signal.signal(signal.SIGINT, _interrupt)
    signal.signal(signal.SIGTERM, _interrupt)
    env = child_environment()
    os.environ.update(env)
    _in_venv()

    import rclpy
    import yaml
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState

    from drillriser_ros.io.case_file import load_case
    from drillriser_ros.ros.feed import FeedNode, FeedScenario
    from drillriser_ros.ros.qos import STATE_QOS

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for old in [*mcap_files(out), out / "fatigue.json", out / "summary.json"]:
        old.unlink(missing_ok=True)
    env["ROS_LOG_DIR"] = str(out / "ros_log")
    # a kernel cache of its own: another process writing the shared one cannot break a load
    env["XDG_CACHE_HOME"] = args.cache
    case = str(Path(args.case).resolve())
    bin_ = str(VENV / "bin" / "drillriser")
    node_cmd = [bin_, "node", "--case", case, "--mcap", str(out / "soak.mcap"),
                "--mcap-profile", args.mcap_profile,
                "--mcap-max-duration", f"{args.file_hours * 3600:g}",
                "--summary", str(out / "summary.json"), "--ros-args",
                "--params-file", str(PARAMS), "-p", "use_sim_time:=true",
                "-p", f"fatigue.state_file:={out / 'fatigue.json'}",
                "-p", "operability.enabled:=true", "-p", f"time_step:={float(args.time_step)!r}"]
    if args.publish_rate > 0:
        node_cmd += ["-p", f"publish_rate:={float(args.publish_rate)!r}"]
    load0 = os.getloadavg()
    print(f"soak: case {Path(case).name}, {args.hours:g} model h at {args.speed:g}x target, "
          f"/clock every {args.increment:g} s of model time, MCAP file every "
          f"{args.file_hours:g} model h; domain {env['ROS_DOMAIN_ID']}, loopback only; load "
          f"average {load0[0]:.2f} on {os.cpu_count()} cores; outputs in {out}", flush=True)
    print(f"  node: {' '.join(node_cmd)}", flush=True)
    print(f"  feed: FeedNode(FeedScenario.for_case(case)) in this process, use_sim_time, "
          f"vessel/offset at {args.feed_rate:g} Hz, sea state at 1 Hz", flush=True)

    context = Context()
    rclpy.init(context=context, domain_id=int(env["ROS_DOMAIN_ID"]))
    probe_node = rclpy.create_node("drillriser_soak_probe", context=context)
    probe = Probe()
    sub = probe_node.create_subscription(JointState, "riser/joint_states", probe.on_joints,
                                         STATE_QOS)
    clock_pub = probe_node.create_publisher(
        Clock, "/clock", QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE))
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(probe_node)
    feed = FeedNode(FeedScenario.for_case(load_case(case)), context=context,
                    parameter_overrides=[Parameter("use_sim_time", value=True),
                                         Parameter("rate", value=float(args.feed_rate))])
    executor.add_node(feed)

    def publish_clock(ns: int) -> None:
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = divmod(ns, 1_000_000_000)
        clock_pub.publish(msg)
        probe.clock_ns = ns

    node = _start(node_cmd, out, "node", env)
    seen: dict[int, tuple[int, str]] = {}  # every pid of the node's tree: (start, command)
    sems: set[str] = set()  # named semaphores mapped by the node's tree
    rows: list[dict[str, Any]] = []
    period_s = 0.1
    code = 0
    try:
        t_launch = time.monotonic()
        while time.monotonic() - t_launch < START_TIMEOUT_S:
            if node.poll() is not None:
                raise RuntimeError(f"the node exited during start-up; see node.stderr in "
                                   f"{out}")
            if sub.get_publisher_count() > 0 and clock_pub.get_subscription_count() >= 2:
                break
            executor.spin_once(timeout_sec=0.1)
        else:
            raise RuntimeError("the node was not discovered in time")
        clock_ns = int(START_S * 1e9)
        publish_clock(clock_ns)
        while probe.hour.received == 0 and time.monotonic() - t_launch < START_TIMEOUT_S:
            executor.spin_once(timeout_sec=0.05)
            publish_clock(clock_ns)
        if probe.hour.received == 0:
            raise RuntimeError("no riser/joint_states after the first /clock")
        inc_ns = int(round(args.increment * 1e9))
        rate = yaml.safe_load(PARAMS.read_text())["drillriser"]["ros__parameters"]
        period_s = 1.0 / (args.publish_rate or float(rate.get("publish_rate", 10.0)))
        print(f"  started in {time.monotonic() - t_launch:.1f} s wall (node pid {node.pid}); "
              f"publish period {period_s:g} s", flush=True)
        probe.late_ns = int(round(GAP_TARGET_PERIODS * period_s * 1e9)) + 1000
        # warm-up at real time: the node's first steps after start-up run slower (the
        # first calls of each compiled pass, the watch circle's first solves): at the
        # target speed they make it skip ahead once (a gap of 10-12 model seconds at 20x)
        warm_end = clock_ns + int(round(args.warmup * 1e9))
        warm0 = time.monotonic()
        while clock_ns < warm_end:
            due_ns = int(START_S * 1e9) + int((time.monotonic() - warm0) * 1e9)
            if clock_ns + inc_ns <= due_ns:
                clock_ns += inc_ns
                publish_clock(clock_ns)
            executor.spin_once(timeout_sec=0.01)
        warm = probe.take_hour()
        print(f"  warm-up: {args.warmup:g} model s at real time, {warm.received} joint states, "
              f"largest stamp gap {warm.max_stamp_gap_ns * 1e-9:.2f} s (not counted below)",
              flush=True)
        print(f"  {'hour':>4} {'wall':>7} {'speed':>6} {'tree RSS':>9} {'max':>7} {'node':>7} "
              f"{'workers':>8} {'growth':>7} {'stamp gap':>15} {'recv gap':>9} {'msgs':>6} "
              f"{'late':>5} {'rep':>4} {'nonfin':>6}  files", flush=True)
        probe.take_hour()
        start_ns = clock_ns
        end_ns = start_ns + int(round(args.hours * 3600e9))
        hour_ns = 3600 * 1_000_000_000
        next_hour = start_ns + hour_ns
        wall0 = run0 = time.monotonic()
        wall_hour = wall0
        rss_hour1: int | None = None
        rss_max = 0  # largest tree RSS sampled in the model hour
        last_sample = wall0
        while clock_ns < end_ns:
            due_ns = start_ns + int((time.monotonic() - wall0) * args.speed * 1e9)
            if clock_ns + inc_ns <= due_ns:
                clock_ns += inc_ns
                publish_clock(clock_ns)
                executor.spin_once(timeout_sec=0.0)
            else:
                wait = (clock_ns + inc_ns - due_ns) * 1e-9 / args.speed
                executor.spin_once(timeout_sec=max(wait, 0.0))
            if node.poll() is not None:
                raise RuntimeError(f"the node exited (code {node.returncode}) at model hour "
                                   f"{(clock_ns - start_ns) / hour_ns:.2f}")
            if time.monotonic() - last_sample >= RSS_SAMPLE_S:
                last_sample = time.monotonic()
                rss_max = max(rss_max, sum(rss_bytes(p) for p in descendants(node.pid)))
            if clock_ns < next_hour and clock_ns < end_ns:
                continue
            # one model hour done (let the last messages of the hour arrive first); the
            # clock stands still meanwhile and the schedule resumes where it stopped: a
            # catch-up burst of /clock afterwards would jump the node's time by 2 s (the
            # 0.1 s of wall time at 20x), which it would count as a lag and the probe as a gap
            t_pause = time.monotonic()
            for _ in range(20):
                executor.spin_once(timeout_sec=0.005)
            now = time.monotonic()
            pids = descendants(node.pid)
            _note(pids, seen, sems)
            rss = {pid: rss_bytes(pid) for pid in pids}
            total = sum(rss.values())
            rss_max, hour_max = 0, max(rss_max, total)
            hour = (clock_ns - start_ns) / hour_ns
            if rss_hour1 is None and hour >= 1.0 - 1e-9:
                rss_hour1 = total
            h = probe.take_hour()
            wall = now - wall_hour
            wall_hour = now
            row = {"hour": hour, "wall_s": wall,
                   "speed": (min(clock_ns, next_hour) - (next_hour - hour_ns)) * 1e-9 / wall,
                   "rss": total, "rss_max": hour_max, "rss_node": rss.get(node.pid, 0),
                   "rss_workers": total - rss.get(node.pid, 0), "workers": len(pids) - 1,
                   "stamp_gap": h.max_stamp_gap_ns * 1e-9,
                   "stamp_gap_at": (h.max_stamp_gap_at_ns - start_ns) * 1e-9,
                   "recv_gap": h.max_recv_gap_ns * 1e-9, "received": h.received,
                   "repeated": h.repeated, "nonfinite": h.nonfinite, "late": h.late,
                   "backwards": h.backwards}
            rows.append(row)
            growth = ("" if rss_hour1 is None or hour < 1.0 + 1e-9
                      else f"{100 * (total / rss_hour1 - 1):+.1f}%")
            fat = out / "fatigue.json"
            fat_text = f"; fatigue.json {fat.stat().st_size / 1e3:.0f} kB" if fat.exists() else ""
            print(f"  {hour:4.1f} {wall:6.0f}s {row['speed']:5.1f}x "
                  f"{total / MB:7.0f}MB {hour_max / MB:5.0f}MB {row['rss_node'] / MB:5.0f}MB "
                  f"{row['rss_workers'] / MB:4.0f}MB/{row['workers']} {growth:>7} "
                  f"{row['stamp_gap']:5.2f}s={row['stamp_gap'] / period_s:4.1f}p "
                  f"{row['recv_gap']:7.2f}s {h.received:6d} {h.late:5d} {h.repeated:4d} "
                  f"{h.nonfinite:6d}  {_files_text(out)}{fat_text}", flush=True)
            next_hour += hour_ns
            wall0 += time.monotonic() - t_pause
        run_wall = time.monotonic() - run0
        print(f"  model time {(clock_ns - start_ns) / 3600e9:.2f} h in {run_wall:.0f} s wall: "
              f"{(clock_ns - start_ns) * 1e-9 / run_wall:.1f}x overall", flush=True)
    except (RuntimeError, KeyboardInterrupt) as exc:
        print(f"soak: stopped early: {exc!r}", flush=True)
        code = 1
    finally:
        if node.poll() is None:
            _note(descendants(node.pid), seen, sems)
        t_stop = time.monotonic()
        node_rc = _stop(node, STOP_TIMEOUT_S)
        node_stop_s = time.monotonic() - t_stop
        executor.shutdown()
        feed.destroy_node()
        probe_node.destroy_node()
        rclpy.try_shutdown(context=context)
    time.sleep(2.0)  # the workers' lifelines check their parent every 0.5 s
    load1 = os.getloadavg()
    print(f"  node stopped with SIGINT: exit code {node_rc} after {node_stop_s:.1f} s; feed "
          f"published {feed.published} samples; load average {load0[0]:.2f} -> "
          f"{load1[0]:.2f} (1 min)", flush=True)
    summary_path = out / "summary.json"
    if summary_path.exists():
        s = json.loads(summary_path.read_text())
        print(f"  node summary: model time {s['model_time_s']:.0f} s in {s['steps']} steps, "
              f"compute speed {s['compute_speed']:.1f}x, step p50 "
              f"{s['step_latency_p50_ms']:.1f} / p99 {s['step_latency_p99_ms']:.1f} ms, "
              f"resyncs {s.get('resyncs')}, dropped model time "
              f"{s.get('dropped_model_time_s', 0.0):.1f} s, failures {s.get('failures')}",
              flush=True)
    # ---- files
    files_ok = True
    files = mcap_files(out)
    if not files:
        files_ok = False
        print("  no MCAP file written")
    for f in files:
        ok, text, _n = check_mcap(f)
        rb_ok, rb_text = check_rosbags(f)
        files_ok = files_ok and ok and rb_ok is not False
        print(f"  {f.name} {f.stat().st_size / MB:7.1f} MB: "
              f"{'complete' if ok else 'INCOMPLETE'}, {text}; {rb_text}", flush=True)
    fat = out / "fatigue.json"
    if fat.exists():
        from drillriser_ros.io.fatigue_state import CorruptStateFile, load_state

        try:
            state = load_state(fat) or {}
            counter = state.get("counter", {})
            residue = counter.get("residue_values")
            print(f"  fatigue.json: {fat.stat().st_size / 1e3:.0f} kB, checksum ok, "
                  f"{state.get('blocks')} blocks, {counter.get('duration_s', math.nan):.0f} s "
                  f"counted, residue {0 if residue is None else len(residue)} values")
        except CorruptStateFile as exc:
            files_ok = False
            print(f"  fatigue.json unreadable: {exc}")
    else:
        print("  fatigue.json: not written")
    # ---- leftovers
    left = [(pid, cmd) for pid, (start, cmd) in seen.items()
            if (st := _stat(pid)) is not None and st[1] == start]
    for pid, cmd in left:
        print(f"  left running: pid {pid} {cmd}")
    logs = {name: (out / f"{name}.stderr").read_text(errors="replace")
            + (out / f"{name}.stdout").read_text(errors="replace") for name in ("node",)}
    leaks = [f"{name}: {line.strip()}" for name, text in logs.items()
             for line in text.splitlines() if any(m in line.lower() for m in LEAK_MARKERS)]
    for line in leaks:
        print(f"  {line}")
    shm_left = sorted(n for n in sems if (Path("/dev/shm") / n).exists())
    print(f"  named semaphores of the node's tree: {len(sems)} seen, {len(shm_left)} left in "
          f"/dev/shm{': ' + ', '.join(shm_left) if shm_left else ''}")
    # ---- verdicts
    after = [r for r in rows if r["hour"] > 1.0 + 1e-9]
    first = next((r for r in rows if abs(r["hour"] - 1.0) < 1e-9), None)
    gap = max((r["stamp_gap"] for r in rows), default=math.nan)
    recv = max((r["recv_gap"] for r in rows), default=math.nan)
    nonfinite = sum(r["nonfinite"] for r in rows)
    print("soak verdicts:")
    if first is not None and after:
        g = after[-1]["rss"] / first["rss"] - 1
        gmax = after[-1]["rss_max"] / first["rss_max"] - 1
        print(f"  {'PASS' if g < RSS_GROWTH_TARGET else 'MISS'} RSS growth after hour 1: "
              f"{first['rss'] / MB:.0f} MB -> {after[-1]['rss'] / MB:.0f} MB = {100 * g:+.2f} % "
              f"over {after[-1]['hour'] - 1:.0f} h (target < {100 * RSS_GROWTH_TARGET:g} %); "
              f"hourly maximum {first['rss_max'] / MB:.0f} -> {after[-1]['rss_max'] / MB:.0f} MB "
              f"= {100 * gmax:+.2f} %")
    else:
        print("  n/a  RSS growth after hour 1: fewer than two model hours run")
    print(f"  {'PASS' if gap <= GAP_TARGET_PERIODS * period_s + 1e-6 else 'MISS'} largest "
          f"joint_states stamp gap {gap:.3f} s = {gap / period_s:.2f} publish periods (target "
          f"<= {GAP_TARGET_PERIODS:g}); largest receipt gap on the published clock {recv:.3f} s "
          f"= {recv / period_s:.2f} periods")
    print(f"  {'PASS' if nonfinite == 0 else 'MISS'} non-finite joint states: {nonfinite}")
    print(f"  {'PASS' if files_ok else 'MISS'} files complete: {len(files)} MCAP files"
          f"{'' if fat.exists() else ', no fatigue state file'}")
    print(f"  {'PASS' if not leaks and not shm_left else 'MISS'} leaked semaphores: "
          f"{len(leaks)} warnings, {len(shm_left)} left in /dev/shm")
    print(f"  {'PASS' if not left else 'MISS'} processes left: {len(left)} of {len(seen)} in "
          f"the node's tree")
    print(f"  {'PASS' if node_rc == 0 else 'MISS'} node exit code {node_rc}", flush=True)
    return code


if __name__ == "__main__":
    raise SystemExit(main())
