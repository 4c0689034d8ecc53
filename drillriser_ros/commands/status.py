"""``drillriser status``: the live twin's alarms, flex joints and watch circle in a terminal.

    drillriser status [--once] [--timeout S] [--node NAME] [--ros-args ...]

Subscribes to ``/diagnostics`` and ``riser/joint_states`` and shows, refreshed twice a second,
every status of the node (level and message), the flex-joint angles, the vessel's offset
against the yellow and red circles (from the ``watch_circle`` status) and the time to the
disconnect point when the node gives it. ``--once`` waits for the first ``/diagnostics``
(at most ``--timeout`` s), prints one snapshot and exits (1 when nothing came). The wheel
install has no ``ros2`` CLI; this is the operator's view without it.
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import dataclass, field
from typing import Any

from ..errors import UserError
from .node import init_ros, stop_on_sigterm

NAME = "status"
HELP = "show the live twin's alarms, flex joints and watch circle in a terminal"
ORDER = 42

#: Level names and their colours (diagnostic_msgs/DiagnosticStatus levels 0..3).
LEVELS = {0: ("OK", "green"), 1: ("WARN", "yellow"), 2: ("ERROR", "bold red"),
          3: ("STALE", "magenta")}
#: The flex joints of ``riser/joint_states`` shown (inclination from vertical).
JOINTS = ("upper_flex_joint", "lower_flex_joint")
#: Refresh rate of the live view [Hz].
REFRESH_HZ = 2.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``drillriser status``."""
    parser.add_argument("--once", action="store_true",
                        help="print one snapshot once /diagnostics has arrived, then exit")
    parser.add_argument("--timeout", type=float, default=10.0, metavar="S",
                        help="with --once: seconds to wait for /diagnostics (default 10)")
    parser.add_argument("--node", default="drillriser", metavar="NAME",
                        help="show the statuses of this node ('<NAME>: <check>'; default "
                             "drillriser; '' for every status)")


@dataclass
class StatusView:
    """What the terminal shows: the latest status per name and the latest flex-joint angles
    (pure: fed by the subscriptions, rendered by :func:`render`)."""

    #: Status-name prefix to keep ('' keeps all).
    node: str = "drillriser"
    #: name -> (level, message, {key: value}) of the latest ``/diagnostics``.
    statuses: dict[str, tuple[int, str, dict[str, str]]] = field(default_factory=dict)
    #: Flex-joint inclination per name [rad].
    joints: dict[str, float] = field(default_factory=dict)
    #: Arrays of ``/diagnostics`` and ``riser/joint_states`` received.
    diagnostics_received: int = 0
    joints_received: int = 0

    def on_diagnostics(self, msg: Any) -> None:
        """Keep the statuses of a DiagnosticArray (ours only)."""
        self.diagnostics_received += 1
        prefix = f"{self.node}: " if self.node else ""
        for st in msg.status:
            name = str(st.name)
            if not name.startswith(prefix):
                continue
            level = st.level if isinstance(st.level, int) else int.from_bytes(
                bytes(st.level), "little")
            self.statuses[name] = (level, str(st.message),
                                   {str(kv.key): str(kv.value) for kv in st.values})

    def on_joints(self, msg: Any) -> None:
        """Keep the flex-joint inclinations of a JointState."""
        self.joints_received += 1
        for name, pos in zip(msg.name, msg.position, strict=False):
            if name in JOINTS:
                self.joints[str(name)] = float(pos)

    def circle(self) -> dict[str, str] | None:
        """Key/values of the ``watch_circle`` status (None without one)."""
        for name, (_, _, kv) in self.statuses.items():
            if name.endswith(": watch_circle") or name == "watch_circle":
                return kv
        return None


def _number(kv: dict[str, str], key: str) -> float:
    try:
        return float(kv[key])
    except (KeyError, ValueError):
        return math.nan


def _seconds(v: float) -> str:
    if not math.isfinite(v):
        return "-"
    return f"{v:.0f} s" if v < 600 else f"{v / 60:.0f} min"


def circle_lines(kv: dict[str, str]) -> list[tuple[str, str]]:
    """(label, value) rows of the watch circle from its status key/values; every time to
    the point of disconnect the node reports (``*pod*_s`` keys) included."""
    offset = _number(kv, "offset_m")
    heading = _number(kv, "offset_heading_deg")
    rows = [("offset", f"{offset:.1f} m at {heading:.0f} deg" if math.isfinite(offset)
             else "-")]
    for circle in ("yellow", "red"):
        radius = _number(kv, f"{circle}_radius_m")
        dist = _number(kv, f"distance_to_{circle}_m")
        gov = kv.get(f"{circle}_governing", "")
        if math.isfinite(radius):
            where = f"{dist:.1f} m to go" if dist > 0 else f"{-dist:.1f} m beyond"
            rows.append((f"{circle} circle", f"{radius:.1f} m ({where}"
                         + (f"; {gov}" if gov else "") + ")"))
    ttr = _number(kv, "time_to_red_s")
    if "time_to_red_s" in kv:
        rows.append(("time to red", _seconds(ttr)))
    for key in sorted(k for k in kv if "pod" in k and k.endswith("_s")):
        rows.append((key.removesuffix("_s").replace("_", " "), _seconds(_number(kv, key))))
    return rows


def render(view: StatusView, now: str | None = None) -> Any:
    """The view as a rich renderable: statuses, flex joints, watch circle."""
    # rich only when drawing: every CLI start imports this module
    from rich.console import Group
    from rich.table import Table
    from rich.text import Text

    alarms = Table(title="/diagnostics", title_justify="left", expand=True)
    alarms.add_column("status", no_wrap=True)
    alarms.add_column("level", no_wrap=True)
    alarms.add_column("message", ratio=1)
    for name, (level, message, _) in sorted(view.statuses.items(),
                                            key=lambda kv: (-kv[1][0], kv[0])):
        label, style = LEVELS.get(level, (str(level), "white"))
        alarms.add_row(name.split(": ", 1)[-1], Text(label, style=style), message)
    if not view.statuses:
        alarms.add_row("-", Text("no /diagnostics yet", style="magenta"), "")
    joints = Table(title="flex joints (riser/joint_states)", title_justify="left")
    joints.add_column("joint")
    joints.add_column("angle", justify="right")
    for name in JOINTS:
        a = view.joints.get(name)
        joints.add_row(name.replace("_", " "), "-" if a is None else f"{math.degrees(a):.2f} deg")
    circle = Table(title="watch circle", title_justify="left", show_header=False)
    circle.add_column("")
    circle.add_column("")
    kv = view.circle()
    for label, value in (circle_lines(kv) if kv is not None else [("-", "no watch_circle "
                                                                         "status")]):
        circle.add_row(label, value)
    head = Text(f"drillriser status{f' - {now}' if now else ''}: "
                f"{view.diagnostics_received} diagnostics, {view.joints_received} joint "
                "states received", style="bold")
    return Group(head, alarms, joints, circle)


def _check(args: argparse.Namespace) -> None:
    if not (args.timeout > 0 and math.isfinite(args.timeout)):
        raise UserError(f"--timeout must be a positive number of seconds, got {args.timeout}")


def run(args: argparse.Namespace) -> int:
    """Show the view until Ctrl-C, or one snapshot with ``--once``."""
    _check(args)
    context = init_ros(list(args.ros_args or []))
    stop_on_sigterm()
    # rclpy and the message types: ~0.15 s to import, so only when the view runs
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rich.console import Console
    from rich.live import Live

    # ROS message packages and rclpy's QoS only when the command runs (CLI start-up)
    from sensor_msgs.msg import JointState

    from ..interface import DIAG_TOPIC, JOINT_TOPIC
    from ..ros.qos import STATE_QOS

    view = StatusView(node=args.node)
    console = Console()
    node = rclpy.create_node("drillriser_status", context=context)
    executor = SingleThreadedExecutor(context=context)
    try:
        node.create_subscription(DiagnosticArray, DIAG_TOPIC, view.on_diagnostics, STATE_QOS)
        node.create_subscription(JointState, JOINT_TOPIC, view.on_joints, STATE_QOS)
        executor.add_node(node)
        try:
            if args.once:
                return _once(executor, view, console, args.timeout)
            with Live(render(view), console=console, refresh_per_second=REFRESH_HZ) as live:
                while context.ok():
                    _spin_for(executor, 1.0 / REFRESH_HZ)
                    live.update(render(view, time.strftime("%H:%M:%S")))
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        return 0
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def _spin_for(executor: Any, seconds: float) -> None:
    end = time.monotonic() + seconds
    while (left := end - time.monotonic()) > 0:
        executor.spin_once(timeout_sec=min(left, 0.1))


def _once(executor: Any, view: StatusView, console: Any, timeout: float) -> int:
    """Spin until the first ``/diagnostics`` (and, briefly, a joint state), print, return."""
    end = time.monotonic() + timeout
    while view.diagnostics_received == 0 and time.monotonic() < end:
        executor.spin_once(timeout_sec=0.1)
    if view.diagnostics_received == 0:
        console.print(f"drillriser status: no /diagnostics within {timeout:g} s (is "
                      "`drillriser node` running on this ROS_DOMAIN_ID?)")
        return 1
    # the joint states come at the publish rate: give them a moment after the diagnostics
    settle = time.monotonic() + min(2.0, max(0.0, end - time.monotonic()))
    while view.joints_received == 0 and time.monotonic() < settle:
        executor.spin_once(timeout_sec=0.1)
    console.print(render(view, time.strftime("%H:%M:%S")))
    return 0
